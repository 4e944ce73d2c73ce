; Lemma: lanes_all_zero_ordered_refuted -- REFUTED AS INTENDED: with an *ordered* != (vcmppd NEQ_OQ,
;   false when either operand is a NaN) the all_zero test would be wrong: the OR of the bit
;   patterns of finite, nonzero spring components can be a NaN pattern (for example
;   1.0 | 2.0000000000000004 = 0x7ff0000000000001), which compares "not unequal" to 0.0, so
;   a chunk with nonzero springs would be taken for zero and its springs kept. z3 finds
;   such finite values. This is why lanes_all_zero depends on simd_ne being unordered.
; Justifies: the choice of simd_ne (NotEqualUnordered) in granula_kernels::simd kernel.rs
;   `all_zero`.
; Assumes: the spring components are finite (they are: no NaN reaches a spring).
; Kind: bit vectors and floating point (QF_BVFP), one lane of six values.
; Expect: sat (refuted as intended)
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
; NEQ_OQ: ordered and not equal
(define-fun ne ((x (_ FloatingPoint 11 53))) Bool (and (not (fp.isNaN x)) (not (fp.eq x (_ +zero 11 53)))))
(assert (not (or (fp.isNaN (fp64 b1)) (fp.isInfinite (fp64 b1)))))
(assert (not (or (fp.isNaN (fp64 b2)) (fp.isInfinite (fp64 b2)))))
(assert (not (or (fp.isNaN (fp64 b3)) (fp.isInfinite (fp64 b3)))))
(assert (not (or (fp.isNaN (fp64 b4)) (fp.isInfinite (fp64 b4)))))
(assert (not (or (fp.isNaN (fp64 b5)) (fp.isInfinite (fp64 b5)))))
(assert (not (or (fp.isNaN (fp64 b6)) (fp.isInfinite (fp64 b6)))))
(assert (not (ne (fp64 lane))))
(assert (not (and (zero_bits b1) (zero_bits b2) (zero_bits b3) (zero_bits b4) (zero_bits b5) (zero_bits b6))))
(check-sat)
(get-model)
