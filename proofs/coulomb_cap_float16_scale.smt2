; Lemma: coulomb_cap_float16_scale -- bit-precise: for every finite len2 and finite
;   limit >= 0 (either zero) with len2 > fl(limit * limit), the scale factor
;   sc = fl(limit / fl(sqrt(len2))) is finite (no NaN: len2 > 0 so no 0/0) and
;   0 <= sc <= 1, so the cap never enlarges or reverses a component. The scale depends on
;   len2 and limit only, so this covers every F_t whose computed len2 is finite.
; Justifies: granula_kernels::hertz_mindlin::hertz_mindlin, step 3
;   (`sliding = f_t_len2 > limit * limit`, `limit / f_t_len2.sqrt()`).
; Assumes: IEEE 754 round-to-nearest-even in Float16 (5-bit exponent, 11-bit
;   significand) as a PROXY for the f64 code: the f32 and f64 versions time out in z3
;   (over 100 s: bit-blasted division and square root); subnormals included.
; Kind: floating point (QF_FP), Float16, bit-precise.
; Expect: unsat (proved)
(set-logic QF_FP)
(define-sort H () (_ FloatingPoint 5 11))
(declare-const len2 H)
(declare-const limit H)
(define-fun finite ((x H)) Bool (not (or (fp.isNaN x) (fp.isInfinite x))))
(define-fun lim2 () H (fp.mul RNE limit limit))
(assert (and (finite len2) (finite limit)))
(assert (fp.geq limit (_ +zero 5 11)))
(assert (fp.gt len2 lim2))
(define-fun sc () H (fp.div RNE limit (fp.sqrt RNE len2)))
(assert (not (and (finite sc)
                  (fp.geq sc (_ +zero 5 11))
                  (fp.leq sc ((_ to_fp 5 11) RNE 1.0)))))
(check-sat)
