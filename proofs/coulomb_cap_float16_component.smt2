; Lemma: coulomb_cap_float16_component -- bit-precise: for a finite component f and a
;   scale 0 <= sc <= 1 (coulomb_cap_float16_scale.smt2), g = fl(f * sc) is finite (no NaN)
;   and |g| <= |f|. With the scale lemma: the cap of a finite F_t with finite computed
;   len2 yields a finite F_t, no NaN, no component larger than before.
; Justifies: granula_kernels::hertz_mindlin::hertz_mindlin, step 3
;   (`scale(f_t, limit / f_t_len2.sqrt())`, one lemma per component).
; Assumes: IEEE 754 round-to-nearest-even in Float16 as a PROXY for the f64 code (the f32
;   and f64 versions time out in z3; cvc5 needs 39 s for f32); subnormals included.
; Kind: floating point (QF_FP), Float16, bit-precise.
; Expect: unsat (proved)
(set-logic QF_FP)
(define-sort H () (_ FloatingPoint 5 11))
(declare-const f H)
(declare-const sc H)
(define-fun finite ((x H)) Bool (not (or (fp.isNaN x) (fp.isInfinite x))))
(assert (finite f))
(assert (fp.geq sc (_ +zero 5 11)))
(assert (fp.leq sc ((_ to_fp 5 11) RNE 1.0)))
(define-fun g () H (fp.mul RNE f sc))
(assert (not (and (finite g) (fp.leq (fp.abs g) (fp.abs f)))))
(check-sat)
