; Lemma: damping_tangential_power -- the tangential dashpot force -c_t v_t does power
;   -c_t |v_t|^2 <= 0 for c_t >= 0, so its loss c_t |v_t|^2 dt is never negative.
; Justifies: `c_t` in granula_kernels::hertz_mindlin::hertz_mindlin
;   (`f_t = -k_t xi - c_t v_t`) and ContactForce::tangential_damping_loss.
; Assumes: exact real arithmetic; c_t >= 0 (damping_coefficients.smt2).
; Kind: real arithmetic (QF_NRA), 3-D.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const ct Real)
(declare-const vx Real)
(declare-const vy Real)
(declare-const vz Real)
(assert (>= ct 0.0))
(define-fun power () Real
  (+ (* (- (* ct vx)) vx) (* (- (* ct vy)) vy) (* (- (* ct vz)) vz)))
(assert (not (<= power 0.0)))
(check-sat)
