; Lemma: coulomb_cap_rounding_scale -- rounding of the scale factor: with
;   len2 >= (1-u)^3 F (coulomb_cap_rounding_len2.smt2, F = exact |F_t|^2),
;   r = fl(sqrt(len2)) and sc = fl(limit / r):  sc^2 F (1-u)^5 <= limit^2 (1+u)^2.
; Justifies: granula_kernels::hertz_mindlin::hertz_mindlin, `limit / f_t_len2.sqrt()`; one
;   step of coulomb_cap_rounding.smt2.
; Assumes: the standard model (|delta| <= u <= 2^-10, no underflow/overflow); sqrt and
;   division correctly rounded (IEEE 754); limit >= 0; len2 > 0 (the cap is applied only
;   when len2 > limit^2 >= 0).
; Kind: real arithmetic (QF_NRA) about floating point, scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const F Real)
(declare-const len2 Real)
(declare-const rho Real)
(declare-const r Real)
(declare-const limit Real)
(declare-const sc Real)
(declare-const u Real)
(declare-const d6 Real)
(declare-const d7 Real)
(define-fun within ((x Real) (b Real)) Bool (<= (- b) x b))
(assert (and (>= u 0.0) (<= u (/ 1.0 1024.0)) (within d6 u) (within d7 u)))
(assert (>= F 0.0))
(assert (>= limit 0.0))
(assert (>= len2 (* (- 1.0 u) (- 1.0 u) (- 1.0 u) F)))
(assert (> len2 0.0))
(assert (>= rho 0.0))
(assert (= (* rho rho) len2))
(assert (= r (* rho (+ 1.0 d6))))
(assert (= sc (* (/ limit r) (+ 1.0 d7))))
(assert (not (<= (* sc sc F (- 1.0 u) (- 1.0 u) (- 1.0 u) (- 1.0 u) (- 1.0 u))
                 (* limit limit (+ 1.0 u) (+ 1.0 u)))))
(check-sat)
