; Lemma: horizon_core -- the scalar core of horizon safety: if a >= S + g (distance when
;   the horizon was set, gap g), 0 <= b < g (the relative displacement since then is below
;   the gap) and p >= -a b (skin_norm_product), then a^2 + 2p + b^2 > S^2, i.e. the new
;   squared distance |r0 + e|^2 = |r0|^2 + 2 r0.e + |e|^2 exceeds (R_i + R_j)^2: the
;   pair is not in contact. The skin core (skin_core.smt2) with the skin replaced by
;   the pair's own gap, and strict.
; Justifies: granula_kernels::horizon (skipping candidates while u_i + u_j < h); a step
;   of horizon_safety.
; Assumes: S = R_i + R_j >= 0, a = |r0| >= 0, b = |e| >= 0.
; Kind: real arithmetic (QF_NRA), scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const a Real)
(declare-const b Real)
(declare-const p Real)
(declare-const S Real)
(declare-const g Real)
(assert (>= S 0.0))
(assert (>= a (+ S g)))
(assert (>= b 0.0))
(assert (< b g))
(assert (>= p (- (* a b))))
(assert (not (> (+ (* a a) (* 2.0 p) (* b b)) (* S S))))
(check-sat)
