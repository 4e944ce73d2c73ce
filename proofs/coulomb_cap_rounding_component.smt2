; Lemma: coulomb_cap_rounding_component -- rounding of one capped component:
;   g = fl(f * sc) satisfies g^2 <= f^2 sc^2 (1+u)^2.
; Justifies: granula_kernels::vec3::scale as used by the cap in hertz_mindlin
;   (`scale(f_t, ...)`); one step of coulomb_cap_rounding.smt2.
; Assumes: the standard model (|delta| <= u <= 2^-10, no underflow/overflow).
; Kind: real arithmetic (QF_NRA) about floating point, scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const f Real)
(declare-const sc Real)
(declare-const u Real)
(declare-const d8 Real)
(assert (and (>= u 0.0) (<= u (/ 1.0 1024.0)) (<= (- u) d8 u)))
(define-fun g () Real (* f sc (+ 1.0 d8)))
(assert (not (<= (* g g) (* f f sc sc (+ 1.0 u) (+ 1.0 u)))))
(check-sat)
