; Lemma: lanes_spring_keep -- the rejection pass zeroes the spring of a lane that cannot
;   touch and keeps the others, bit for bit: with bit = mask >> l & 1 (a u32 mask of
;   N <= 8 lanes, lane l < N) and keep = 0u64.wrapping_sub(bit as u64),
;   (1) bit is 0 or 1, and 1 exactly when bit l of the mask is set;
;   (2) bit = 0: x & keep = 0, the bits of +0.0, for every spring component x;
;   (3) bit = 1: x & keep = x (the spring of a candidate that may touch is unchanged).
;   A chunk whose mask is 0 is written with [0.0; 3] (+0.0) unless its springs are zero
;   already (in order: all_zero, lanes_all_zero; kept in a list's table: each spring
;   compared with [0.0; 3], which IEEE equality makes the same test, x == 0.0 iff x is +-0);
;   a chunk whose mask is all ones is not written.
; Justifies: granula_kernels::simd kernel.rs `reject` (`let bit = mask >> l & 1;`,
;   `let keep = 0u64.wrapping_sub(u64::from(bit));`,
;   `springs.set(kl as usize, s.map(|x| f64::from_bits(x.to_bits() & keep)));`, the spring
;   read with `springs.get(kl as usize)`): a masked-out lane leaves its spring zero.
; Assumes: nothing beyond the bit-vector semantics of u32/u64 and that f64::from_bits(0)
;   is +0.0 (checked below in QF_FP terms).
; Kind: bit vectors and floating point (QF_BVFP), one lane.
; Code: reject 1cc2bbb335876762
; Expect: unsat (proved)
(set-logic QF_BVFP)
(declare-const mask (_ BitVec 32))
(declare-const l (_ BitVec 32))
(declare-const x (_ BitVec 64))
(assert (bvult l (_ bv8 32)))
(define-fun bit () (_ BitVec 32) (bvand (bvlshr mask l) (_ bv1 32)))
(define-fun keep () (_ BitVec 64) (bvsub (_ bv0 64) ((_ zero_extend 32) bit)))
(define-fun set_l () Bool (not (= (bvand mask (bvshl (_ bv1 32) l)) (_ bv0 32))))
(assert (not (and (or (= bit (_ bv0 32)) (= bit (_ bv1 32)))
                  (= (= bit (_ bv1 32)) set_l)
                  (=> (= bit (_ bv0 32)) (and (= (bvand x keep) (_ bv0 64))
                                              (= ((_ to_fp 11 53) (bvand x keep)) (_ +zero 11 53))))
                  (=> (= bit (_ bv1 32)) (= (bvand x keep) x)))))
(check-sat)
