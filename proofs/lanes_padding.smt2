; Lemma: lanes_padding -- the padding lanes of a partial chunk are harmless:
;   (1) rejection tail: with len >= 1 candidates, N in {4, 8} lanes, full = len - len % N
;       and lane l < N, the lane's candidate min(full + l, len - 1) is in bounds (< len),
;       and is full + l itself for the real lanes l < len - full (padding lanes repeat the
;       last candidate, so their gathers read valid records);
;   (2) contact pass: a chunk of `valid` candidates (1 <= valid <= N) from position `first`
;       of the scheduled ones (first + valid <= their number, as valid = min(N, end - first))
;       takes lane l from position first + min(l, valid - 1), below first + valid, and its
;       lane mask splat(valid as f64) > (l as f64) is true
;       exactly for l < valid (the integer-to-f64 conversions are exact), so the tallies
;       count real lanes only (lanes_select: a false lane adds +0).
;   That padding lanes are never *stored* is code structure, not proved here: reject's
;   tail loop runs over `full..len` only, and the contact pass stores `take(c.valid)` lanes
;   (a contiguous run is stored only when valid == N).
; Justifies: granula_kernels::simd kernel.rs `reject` (the tail: `(full + l).min(len - 1)`)
;   and `contacts` (`first + l.min(valid - 1)`, the `lanes` closure
;   `V::splat(c.valid as f64).gt(lane_index)`).
; Assumes: indices as 32-bit unsigned (the kernel asserts len <= u32::MAX - N, so none
;   of these usize values exceeds 2^32 or wraps); `as f64` of an integer below 2^53 is
;   exact (to_fp_unsigned with RNE models it).
; Kind: bit vectors and floating point (QF_BVFP).
; Code: reject 1cc2bbb335876762
; Code: chunk_lanes 900a9f68294271c4
; Expect: unsat (proved)
(set-logic QF_BVFP)
(declare-const len (_ BitVec 32))
(declare-const n (_ BitVec 32))
(declare-const l (_ BitVec 32))
(declare-const valid (_ BitVec 32))
(define-fun umin ((a (_ BitVec 32)) (b (_ BitVec 32))) (_ BitVec 32) (ite (bvule a b) a b))
(define-fun f64 ((a (_ BitVec 32))) (_ FloatingPoint 11 53) ((_ to_fp_unsigned 11 53) RNE a))
(assert (or (= n (_ bv4 32)) (= n (_ bv8 32))))
(assert (bvult l n))
(assert (and (bvuge len (_ bv1 32)) (bvult len #xfffffff0)))
(assert (and (bvuge valid (_ bv1 32)) (bvule valid n)))
(define-fun full () (_ BitVec 32) (bvsub len (bvurem len n)))
(define-fun tail_lane () (_ BitVec 32) (umin (bvadd full l) (bvsub len (_ bv1 32))))
(define-fun chunk_lane () (_ BitVec 32) (umin l (bvsub valid (_ bv1 32))))
(assert (not (and (bvult tail_lane len)
                  (=> (bvult l (bvsub len full)) (= tail_lane (bvadd full l)))
                  (bvult chunk_lane valid)
                  (=> (bvult l valid) (= chunk_lane l))
                  (= (fp.gt (f64 valid) (f64 l)) (bvult l valid)))))
(check-sat)
