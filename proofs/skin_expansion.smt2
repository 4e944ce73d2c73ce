; Lemma: skin_expansion -- |d + e|^2 = |d|^2 + 2 d.e + |e|^2 and
;   |u - w|^2 = |u|^2 - 2 u.w + |w|^2 for all 3-vectors.
; Justifies: the skin criterion of granula::world; the step of the skin-safety proof that
;   relates the new separation x_i' - x_j' = d + e (d = x_i - x_j at build time,
;   e = dx_i - dx_j) and the relative displacement to scalars (skin_safety.smt2).
; Assumes: nothing.
; Kind: real arithmetic (QF_NRA), 3-D polynomial identities.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const d1 Real)
(declare-const d2 Real)
(declare-const d3 Real)
(declare-const e1 Real)
(declare-const e2 Real)
(declare-const e3 Real)
(define-fun sum2 () Real (+ (* (+ d1 e1) (+ d1 e1)) (* (+ d2 e2) (+ d2 e2)) (* (+ d3 e3) (+ d3 e3))))
(define-fun diff2 () Real (+ (* (- d1 e1) (- d1 e1)) (* (- d2 e2) (- d2 e2)) (* (- d3 e3) (- d3 e3))))
(define-fun dot () Real (+ (* d1 e1) (* d2 e2) (* d3 e3)))
(define-fun dd () Real (+ (* d1 d1) (* d2 d2) (* d3 d3)))
(define-fun ee () Real (+ (* e1 e1) (* e2 e2) (* e3 e3)))
(assert (not (and (= sum2 (+ dd (* 2.0 dot) ee)) (= diff2 (+ dd (* -2.0 dot) ee)))))
(check-sat)
