; Lemma: newton_sum_step -- induction step of the rounding bound of a sequential sum:
;   if the computed partial sum is S + E (S exact, |S| <= T = sum of |terms| so far) with
;   |E| <= c T, then adding one more term F with one rounding,
;   fl(S + E + F) = (S + E + F)(1 + delta), leaves an error
;   |fl(S + E + F) - (S + F)| <= (c (1 + u) + u) (T + |F|).
;   Base: the first term is added to +0.0 exactly (c_1 = 0), so after m terms
;   c_m = (1 + u)^(m-1) - 1 (c_(m+1) = c_m (1 + u) + u): for every m, by induction.
; Justifies: the per-particle sums `fx += f.fx[q]` / `fx -= f.fx[q]` of
;   granula_kernels::reference::accumulate_pairs and of scatter_pairs_range
;   (`fx[i] += f.fx[k]` / `fx[j] -= f.fx[k]`, the world's accumulation: the same terms in
;   the same order per slot, accumulation_range_order); one lemma per force component.
; Assumes: the standard model (|delta| <= u, no underflow, no overflow); u >= 0.
; Kind: real arithmetic (QF_NRA) about floating point, scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const S Real)
(declare-const E Real)
(declare-const T Real)
(declare-const F Real)
(declare-const c Real)
(declare-const u Real)
(declare-const d Real)
(define-fun absF () Real (ite (>= F 0.0) F (- F)))
(define-fun within ((x Real) (b Real)) Bool (<= (- b) x b))
(assert (>= c 0.0))
(assert (>= u 0.0))
(assert (within d u))
(assert (within E (* c T)))
(assert (within S T))
(define-fun err () Real (- (* (+ S E F) (+ 1.0 d)) (+ S F)))
(assert (not (within err (* (+ (* c (+ 1.0 u)) u) (+ T absF)))))
(check-sat)
