; Lemma: skin_cauchy_schwarz -- (d.e)^2 <= |d|^2 |e|^2 for all 3-vectors d, e.
; Justifies: the skin criterion of granula::world (World::update_contacts with
;   REBUILD_FRACTION); a step of the skin-safety proof (skin_safety.smt2 instantiates it).
; Assumes: nothing (d, e are arbitrary real 3-vectors).
; Kind: real arithmetic (QF_NRA), 3-D.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const d1 Real)
(declare-const d2 Real)
(declare-const d3 Real)
(declare-const e1 Real)
(declare-const e2 Real)
(declare-const e3 Real)
(define-fun dot () Real (+ (* d1 e1) (* d2 e2) (* d3 e3)))
(define-fun dd () Real (+ (* d1 d1) (* d2 d2) (* d3 d3)))
(define-fun ee () Real (+ (* e1 e1) (* e2 e2) (* e3 e3)))
(assert (not (<= (* dot dot) (* dd ee))))
(check-sat)
