; Lemma: damping_normal_power -- the normal dashpot never does positive work: with
;   F_n = max(k_n delta - c_n v_n, 0), the dashpot power (F_n - k_n delta) v_n <= 0, in
;   the unclipped branch (it is -c_n v_n^2) and in the clipped one (F_n = 0 needs
;   c_n v_n >= k_n delta >= 0, so the power -k_n delta v_n <= 0).
; Justifies: `f_n = (elastic_normal - c_n * v_n).max(0.0)` in
;   granula_kernels::hertz_mindlin::hertz_mindlin and the sign of
;   ContactPower::normal_damping in granula_kernels::reference (contact_power).
; Assumes: exact real arithmetic; delta > 0 (a contact), k_n >= 0, c_n >= 0
;   (damping_coefficients.smt2); in contact_power F.n = F_n, i.e. F_t . n = 0.
; Kind: real arithmetic (QF_NRA), scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const kn Real)
(declare-const cn Real)
(declare-const delta Real)
(declare-const vn Real)
(assert (>= kn 0.0))
(assert (>= cn 0.0))
(assert (> delta 0.0))
(define-fun trial () Real (- (* kn delta) (* cn vn)))
(define-fun fn () Real (ite (>= trial 0.0) trial 0.0))
(assert (not (<= (* (- fn (* kn delta)) vn) 0.0)))
(check-sat)
