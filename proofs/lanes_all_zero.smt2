; Lemma: lanes_all_zero -- the test that spares rewriting zero springs is exact: in
;   `all_zero`, each of the four lanes ORs the bit patterns of up to six spring components
;   (3 N values in vectors of four: 3 per lane for N = 4, 6 for N = 8) and the chunk counts
;   as zero iff no lane compares != 0.0. With wide's simd_ne = vcmppd NEQ_UQ (true when
;   unordered, i.e. for a NaN), a lane compares equal to 0.0 exactly when each of its
;   values is +0.0 or -0.0: an OR of bit patterns is +-0 iff every pattern is, and any other
;   OR, including the NaN or infinity patterns that ORing finite values can produce
;   (1.0 | 2.0000000000000004 has exponent 0x7ff), compares != 0.0. So a chunk is skipped
;   only if its springs are all zero (of either sign: a -0 spring rotates to +0, see
;   lanes_zero_sum and the trial_phase `|p|^2 > 0` select).
; Justifies: granula_kernels::simd kernel.rs `all_zero` and its use in `reject` (a chunk
;   with mask 0 keeps springs that are already zero, and zeroes all others).
; Assumes: wide 1.7.1's f64x4::simd_ne is NotEqualUnordered (src/f64x4_.rs; its portable
;   fallback is `!=`, also true for NaN); lanes_all_zero_ordered_refuted shows that an
;   ordered compare would be wrong.
; Kind: bit vectors and floating point (QF_BVFP), one lane of six values.
; Code: all_zero c14af3b8519e9d2f
; Expect: unsat (proved)
(set-logic QF_BVFP)
(declare-const b1 (_ BitVec 64))
(declare-const b2 (_ BitVec 64))
(declare-const b3 (_ BitVec 64))
(declare-const b4 (_ BitVec 64))
(declare-const b5 (_ BitVec 64))
(declare-const b6 (_ BitVec 64))
(define-fun fp64 ((b (_ BitVec 64))) (_ FloatingPoint 11 53) ((_ to_fp 11 53) b))
(define-fun lane () (_ BitVec 64) (bvor (bvor (bvor (bvor (bvor b1 b2) b3) b4) b5) b6))
(define-fun zero_bits ((b (_ BitVec 64))) Bool (= ((_ extract 62 0) b) (_ bv0 63)))
; NEQ_UQ: unordered or not equal
(define-fun ne ((x (_ FloatingPoint 11 53))) Bool (not (fp.eq x (_ +zero 11 53))))
(assert (not (and (= (not (ne (fp64 lane))) (and (zero_bits b1) (zero_bits b2) (zero_bits b3) (zero_bits b4) (zero_bits b5) (zero_bits b6)))
                  (= (zero_bits b1) (fp.isZero (fp64 b1))))))
(check-sat)
