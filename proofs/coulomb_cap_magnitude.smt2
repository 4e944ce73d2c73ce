; Lemma: coulomb_cap_magnitude -- after the Coulomb cap of hertz_mindlin, |F_t| <= mu F_n,
;   with equality when the cap was applied: with limit = mu F_n >= 0 and
;   len2 = |F_t|^2, if len2 > limit^2 then F_t <- F_t * (limit / sqrt(len2)) and
;   |F_t|^2 = limit^2; otherwise F_t is unchanged and |F_t|^2 <= limit^2.
; Justifies: granula_kernels::hertz_mindlin::hertz_mindlin, step 3 (`sliding`,
;   `f_t = scale(f_t, limit / f_t_len2.sqrt())`).
; Assumes: exact real arithmetic (the rounded version is coulomb_cap_rounding*.smt2 and
;   coulomb_cap_float16_*.smt2); limit = mu F_n >= 0 (mu >= 0, F_n = max(.., 0) >= 0).
; Kind: real arithmetic (QF_NRA), 3-D.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const fx Real)
(declare-const fy Real)
(declare-const fz Real)
(declare-const limit Real)
(declare-const r Real)
(define-fun len2 () Real (+ (* fx fx) (* fy fy) (* fz fz)))
(assert (>= limit 0.0))
(assert (>= r 0.0))
(assert (= (* r r) len2))
(define-fun sliding () Bool (> len2 (* limit limit)))
(define-fun sc () Real (/ limit r))
(define-fun gx () Real (ite sliding (* fx sc) fx))
(define-fun gy () Real (ite sliding (* fy sc) fy))
(define-fun gz () Real (ite sliding (* fz sc) fz))
(define-fun g2 () Real (+ (* gx gx) (* gy gy) (* gz gz)))
(assert (not (and (<= g2 (* limit limit)) (=> sliding (= g2 (* limit limit))))))
(check-sat)
