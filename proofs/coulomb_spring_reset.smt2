; Lemma: coulomb_spring_reset -- the reset spring reproduces the capped force: with
;   xi = (F_t + c_t v_t) * (-1 / k_t) componentwise and k_t > 0,
;   -k_t xi - c_t v_t = F_t in every component, so the next step starts from a spring
;   that is consistent with the force that was applied (the spring slipped).
; Justifies: granula_kernels::hertz_mindlin::hertz_mindlin, step 3
;   (`xi = scale(add(f_t, scale(v_t, c_t)), -1.0 / k_t)`; the force law is
;   `f_t = sub(scale(trial, -k_t), scale(v_t, c_t))`).
; Assumes: exact real arithmetic; k_t > 0 (the function returns early otherwise).
; Kind: real arithmetic (QF_NRA), 3-D (componentwise).
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const fx Real)
(declare-const fy Real)
(declare-const fz Real)
(declare-const vx Real)
(declare-const vy Real)
(declare-const vz Real)
(declare-const kt Real)
(declare-const ct Real)
(assert (> kt 0.0))
(define-fun reset ((f Real) (v Real)) Real (* (+ f (* v ct)) (/ (- 1.0) kt)))
(define-fun force ((xi Real) (v Real)) Real (- (* xi (- kt)) (* v ct)))
(assert (not (and (= (force (reset fx vx) vx) fx)
                  (= (force (reset fy vy) vy) fy)
                  (= (force (reset fz vz) vz) fz))))
(check-sat)
