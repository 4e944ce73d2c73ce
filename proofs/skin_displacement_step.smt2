; Lemma: skin_displacement_step -- induction step of "each particle has moved at most the
;   accumulated sum of v_max dt since the last build": if |X|^2 <= S^2 (displacement X so
;   far, S = accumulated sum) and the drift w = v dt of this step has |w|^2 <= (v_max dt)^2,
;   then |X + w|^2 <= (S + v_max dt)^2. Base: X = 0, S = 0 right after a build.
;   Stated over scalars: A = |X|^2, B = |w|^2, c = X.w with c^2 <= A B
;   (skin_cauchy_schwarz.smt2) and |X + w|^2 = A + 2c + B (skin_expansion.smt2).
; Justifies: World::step in src/world.rs: `stats.displacement += sqrt(max_k |v_k|^2) * dt`
;   after the drift `x += v dt` (the walls' criterion), and the same in the list's frame,
;   `stats.frame_displacement += sqrt(max_k |v_k - V|^2) * dt` with X the displacement less
;   V t and w = (v - V) dt (the pairs' criterion); the Euclidean speed, not a per-axis one
;   (see skin_per_axis_refuted.smt2); both reset to 0 at every rebuild.
; Assumes: real arithmetic for the drift and the sum (their rounding is not modelled).
; Kind: real arithmetic (QF_NRA), scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const A Real)
(declare-const B Real)
(declare-const c Real)
(declare-const S Real)
(declare-const m Real)
(assert (>= S 0.0))
(assert (>= m 0.0))
(assert (>= A 0.0))
(assert (>= B 0.0))
(assert (<= (* c c) (* A B)))
(assert (<= A (* S S)))
(assert (<= B (* m m)))
(assert (not (<= (+ A (* 2.0 c) B) (* (+ S m) (+ S m)))))
(check-sat)
