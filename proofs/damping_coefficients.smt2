; Lemma: damping_coefficients -- the dashpot coefficients are non-negative:
;   paper mode gamma_n = -sqrt(5) beta >= 0 for beta <= 0 (damping_beta_range.smt2);
;   any gamma_n >= 0 (paper, or exact mode: damping_exact_bisection.smt2) gives
;   gamma_t = gamma_n sqrt(2/3) >= 0, c_n = gamma_n sqrt(k_n m*) >= 0 and
;   c_t = gamma_t sqrt(k_t m*) >= 0 for k_n, k_t, m* > 0.
; Justifies: granula_kernels::damping::damping_coefficients, gamma_t_from_gamma_n, and
;   `c_n`, `c_t` in granula_kernels::hertz_mindlin::hertz_mindlin.
; Assumes: exact real arithmetic; the square roots are the non-negative roots.
; Kind: real arithmetic (QF_NRA), scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const beta Real)
(declare-const sqrt5 Real)
(declare-const sqrt23 Real)
(declare-const gamma_exact Real)
(declare-const kn Real)
(declare-const kt Real)
(declare-const m Real)
(declare-const wn Real)
(declare-const wt Real)
(assert (<= beta 0.0))
(assert (and (>= sqrt5 0.0) (= (* sqrt5 sqrt5) 5.0)))
(assert (and (>= sqrt23 0.0) (= (* sqrt23 sqrt23) (/ 2.0 3.0))))
(assert (>= gamma_exact 0.0))
(assert (and (> kn 0.0) (> kt 0.0) (> m 0.0)))
(assert (and (>= wn 0.0) (= (* wn wn) (* kn m))))
(assert (and (>= wt 0.0) (= (* wt wt) (* kt m))))
(define-fun gamma_paper () Real (* (- sqrt5) beta))
(define-fun nonneg_dashpots ((gn Real)) Bool
  (and (>= gn 0.0) (>= (* gn sqrt23) 0.0) (>= (* gn wn) 0.0) (>= (* (* gn sqrt23) wt) 0.0)))
(assert (not (and (nonneg_dashpots gamma_paper) (nonneg_dashpots gamma_exact))))
(check-sat)
