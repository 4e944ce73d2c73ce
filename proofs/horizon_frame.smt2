; Lemma: horizon_frame -- the frames of the travels, componentwise (so in 3-D): with
;   a_k = x_k - x0_k - f_k t (particle k's displacement since the horizon was set at position
;   x0_k, relative to its own frame moving at the fixed velocity f_k, after time t),
;   (1) a drift x_k <- x_k + v_k dt over t <- t + dt gives a_k' = a_k + (v_k - f_k) dt: the
;       frame step the travel bound adds (horizon_travel_step);
;   (2) the change of the separation r = x_i - x_j is r - r0 = (a_i - a_j) + (f_i - f_j) t:
;       the two frame displacements (horizon_relative_displacement) plus the drift of the
;       two frames against each other, which the candidate's frame speed W >= |f_i - f_j|
;       bounds by W t (horizon_frame_rounding, horizon_safety).
; Justifies: granula_kernels::horizon::advance_travel and advanced_travel (|v_k - f_k| with
;   the frame velocity of each particle, src/world.rs `frames`: its velocity at the last
;   build), reach (the term W t); a step of horizon_safety.
; Assumes: real arithmetic (drift rounding: horizon_travel_rounding; the rounding of W and t:
;   horizon_frame_rounding, horizon_rounding); f_k constant between list builds (World::rebuild
;   sets the frames, and the time restarts there).
; Kind: real arithmetic (QF_NRA), polynomial identities per component.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const xi Real)
(declare-const x0i Real)
(declare-const xj Real)
(declare-const x0j Real)
(declare-const vi Real)
(declare-const fi Real)
(declare-const fj Real)
(declare-const t Real)
(declare-const dt Real)
(define-fun ai () Real (- xi x0i (* fi t)))
(define-fun aj () Real (- xj x0j (* fj t)))
(define-fun ai_next () Real (- (+ xi (* vi dt)) x0i (* fi (+ t dt))))
(assert (not (and (= ai_next (+ ai (* (- vi fi) dt)))
                  (= (- (- xi xj) (- x0i x0j)) (+ (- ai aj) (* (- fi fj) t))))))
(check-sat)
