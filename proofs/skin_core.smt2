; Lemma: skin_core -- the scalar core of skin safety: if a >= R + s (distance at build
;   time, pair not listed), b^2 <= s^2 (relative displacement at most s), and
;   p >= -a b (skin_norm_product.smt2), then a^2 + 2p + b^2 >= R^2, i.e. the new squared
;   distance |d + e|^2 = |d|^2 + 2 d.e + |e|^2 is at least (R_i + R_j)^2.
; Justifies: the skin criterion of granula::world; a step of the skin-safety proof.
; Assumes: R = R_i + R_j >= 0, s >= 0, a = |d| >= 0, b = |e| >= 0.
; Kind: real arithmetic (QF_NRA), scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const a Real)
(declare-const b Real)
(declare-const p Real)
(declare-const R Real)
(declare-const s Real)
(assert (>= R 0.0))
(assert (>= s 0.0))
(assert (>= a (+ R s)))
(assert (>= b 0.0))
(assert (<= (* b b) (* s s)))
(assert (>= p (- (* a b))))
(assert (not (>= (+ (* a a) (* 2.0 p) (* b b)) (* R R))))
(check-sat)
