; Lemma: horizon_frame_rounding -- the computed frame speed of a candidate is at least the
;   exact |f_i - f_j|: W = fl(fl(sqrt(Qc)) (1 + eps)) with eps = TRAVEL_ROUNDING = 2^-48 and
;   Qc the computed fl(fl(fl(dx^2) + fl(dy^2)) + fl(dz^2)) of the computed differences
;   dx = fl(f_ix - f_jx), ... Every operation of that chain is rounded in the standard model
;   (u = 2^-53) and its operands are non-negative from the squares on, so
;   Qc >= (1 - u)^5 Q with Q = |f_i - f_j|^2 (a difference's square loses at most (1 - u)^2,
;   its rounding (1 - u), the two additions (1 - u)^2); here the root is modelled by its square
;   (r >= 0, r^2 = Qc) and z3 checks that the root, its rounding, the factor (1 + eps) and the
;   product's rounding leave W >= |f_i - f_j| = w (w >= 0, w^2 = Q).
; Justifies: granula_kernels::horizon::frame_speed (the factor 1 + TRAVEL_ROUNDING);
;   horizon_safety's |y| <= W (t - t0).
; Assumes: the standard model (no underflow, no overflow, no FMA); the bound on Qc composed by
;   hand as above.
; Kind: real arithmetic (QF_NRA), scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(define-fun u () Real (/ 1.0 9007199254740992.0))
(define-fun eps () Real (/ 1.0 281474976710656.0))
(declare-const Q Real)
(declare-const Qc Real)
(declare-const w Real)
(declare-const r Real)
(declare-const d1 Real)
(declare-const d2 Real)
(define-fun within ((x Real) (b Real)) Bool (<= (- b) x b))
(assert (and (within d1 u) (within d2 u)))
(assert (and (>= Q 0.0) (>= w 0.0) (= (* w w) Q)))
(define-fun lo () Real (- 1.0 u))
(assert (>= Qc (* lo lo lo lo lo Q)))
(assert (and (>= r 0.0) (= (* r r) Qc)))
(define-fun W0 () Real (* r (+ 1.0 d1)))
(define-fun W () Real (* W0 (+ 1.0 eps) (+ 1.0 d2)))
(assert (not (>= W w)))
(check-sat)
