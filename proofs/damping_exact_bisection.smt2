; Lemma: damping_exact_bisection -- exact mode never returns a negative gamma_n: the
;   invariant 0 <= lo <= hi of exact_gamma holds initially (lo = 0, hi = 1), is kept by
;   the bracket growth (lo <- hi, hi <- 2 hi) and by either bisection update
;   (mid = 0.5 (lo + hi); lo <- mid or hi <- mid), and implies 0.5 (lo + hi) >= 0; the
;   early return for e >= 1 is 0. (Inductive invariant: every loop iteration is one of
;   the transitions, whatever restitution_of_gamma returns.)
; Justifies: granula_kernels::damping::exact_gamma.
; Assumes: exact real arithmetic (in f64 the same holds: sums and halvings of
;   non-negative numbers are non-negative).
; Kind: real arithmetic (QF_LRA), inductive invariant.
; Expect: unsat (proved)
(set-logic QF_LRA)
(declare-const lo Real)
(declare-const hi Real)
(define-fun inv ((a Real) (b Real)) Bool (and (<= 0.0 a) (<= a b)))
(define-fun mid () Real (* 0.5 (+ lo hi)))
(assert (inv lo hi))
(assert (not (and (inv 0.0 1.0)
                  (inv hi (* 2.0 hi))
                  (inv mid hi)
                  (inv lo mid)
                  (>= mid 0.0))))
(check-sat)
