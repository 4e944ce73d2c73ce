; Lemma: horizon_frame -- the moving frame of the travels, componentwise (so in 3-D):
;   with a_k = x_k - x0_k - V t (particle k's displacement since the horizon was set at
;   position x0_k, relative to a frame moving at the fixed velocity V, after time t),
;   (1) a drift x_k <- x_k + v_k dt over t <- t + dt gives a_k' = a_k + (v_k - V) dt: the
;       frame step the travel bound adds (horizon_travel_step);
;   (2) the frame displacement cancels in r = x_i - x_j: r - r0 = a_i - a_j, so the
;       change of the separation is bounded by the two frame displacements
;       (horizon_relative_displacement), whatever V is.
; Justifies: granula_kernels::horizon::advance_travel (|v_k - V| with the world's fixed
;   frame velocity, src/world.rs `frame`: the initial mean velocity); a step of
;   horizon_safety.
; Assumes: real arithmetic (drift rounding: horizon_travel_rounding); V constant between
;   list builds (World::frame is set once).
; Kind: real arithmetic (QF_NRA), polynomial identities per component.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const xi Real)
(declare-const x0i Real)
(declare-const xj Real)
(declare-const x0j Real)
(declare-const vi Real)
(declare-const V Real)
(declare-const t Real)
(declare-const dt Real)
(define-fun ai () Real (- xi x0i (* V t)))
(define-fun aj () Real (- xj x0j (* V t)))
(define-fun ai_next () Real (- (+ xi (* vi dt)) x0i (* V (+ t dt))))
(assert (not (and (= ai_next (+ ai (* (- vi V) dt)))
                  (= (- (- xi xj) (- x0i x0j)) (- ai aj)))))
(check-sat)
