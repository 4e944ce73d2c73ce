; Lemma: coulomb_cap_rounding_constant -- the constant of the rounding bound:
;   (1+u)^4 <= (1 + 10u)(1-u)^5 and (1+u) <= (1 + 10u)(1-u)^3 for 0 <= u <= 2^-10.
;   (First order the two sides differ by 9u and 4u: 10u is the round number above the
;   model's worst case 9u + O(u^2).)
; Justifies: the factor 1 + 10u of coulomb_cap_rounding.smt2 (hertz_mindlin's cap).
; Assumes: nothing beyond the range of u.
; Kind: real arithmetic (QF_NRA), univariate.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const u Real)
(assert (and (>= u 0.0) (<= u (/ 1.0 1024.0))))
(define-fun b () Real (+ 1.0 (* 10.0 u)))
(assert (not (and
  (<= (* (+ 1.0 u) (+ 1.0 u) (+ 1.0 u) (+ 1.0 u))
      (* b (- 1.0 u) (- 1.0 u) (- 1.0 u) (- 1.0 u) (- 1.0 u)))
  (<= (+ 1.0 u) (* b (- 1.0 u) (- 1.0 u) (- 1.0 u))))))
(check-sat)
