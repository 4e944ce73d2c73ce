; Lemma: skin_norm_product -- if p^2 <= D E, a = sqrt(D), b = sqrt(E), then p >= -a b.
;   With p = d.e, D = |d|^2, E = |e|^2 (Cauchy-Schwarz, skin_cauchy_schwarz.smt2):
;   d.e >= -|d| |e|.
; Justifies: the skin criterion of granula::world; a step of the skin-safety proof.
; Assumes: a, b are the non-negative square roots of D, E.
; Kind: real arithmetic (QF_NRA), scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const p Real)
(declare-const D Real)
(declare-const E Real)
(declare-const a Real)
(declare-const b Real)
(assert (>= a 0.0))
(assert (>= b 0.0))
(assert (= (* a a) D))
(assert (= (* b b) E))
(assert (<= (* p p) (* D E)))
(assert (not (>= p (- (* a b)))))
(check-sat)
