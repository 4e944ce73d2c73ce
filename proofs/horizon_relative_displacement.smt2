; Lemma: horizon_relative_displacement -- two displacements bounded by their own travels
;   give a relative displacement bounded by the sum: with ni = |a_i| <= Ui, nj = |a_j| <= Uj
;   and q = a_i . a_j >= -ni nj (skin_cauchy_schwarz + skin_norm_product),
;   |a_i - a_j|^2 = ni^2 - 2q + nj^2 <= (Ui + Uj)^2 (skin_expansion). Here a_k = dx_k - V dt_total
;   is particle k's displacement in the moving frame since the pair's horizon was set, and
;   Uk = u_k - u_k0 its travel since then; the frame displacement cancels in
;   r = x_i - x_j, so a_i - a_j is the change of r.
; Justifies: granula_kernels::horizon::wake (the sum u_i + u_j of both travels), a step of
;   horizon_safety.
; Assumes: real arithmetic; ni, nj are norms (>= 0).
; Kind: real arithmetic (QF_NRA), scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const ni Real)
(declare-const nj Real)
(declare-const q Real)
(declare-const Ui Real)
(declare-const Uj Real)
(assert (and (>= ni 0.0) (>= nj 0.0)))
(assert (<= ni Ui))
(assert (<= nj Uj))
(assert (>= q (- (* ni nj))))
(assert (not (<= (+ (* ni ni) (* -2.0 q) (* nj nj)) (* (+ Ui Uj) (+ Ui Uj)))))
(check-sat)
