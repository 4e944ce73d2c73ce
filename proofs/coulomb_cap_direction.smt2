; Lemma: coulomb_cap_direction -- the capped force is parallel to the uncapped one and not
;   reversed: it is F_t times sc = limit / |F_t| with 0 <= sc < 1, and sc > 0 when
;   limit > 0 (for limit = 0 the capped force is zero).
; Justifies: granula_kernels::hertz_mindlin::hertz_mindlin, step 3 (the cap scales all
;   three components by the same factor `limit / f_t_len2.sqrt()`).
; Assumes: exact real arithmetic; limit = mu F_n >= 0; the cap is applied
;   (|F_t|^2 > limit^2).
; Kind: real arithmetic (QF_NRA), 3-D.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const fx Real)
(declare-const fy Real)
(declare-const fz Real)
(declare-const limit Real)
(declare-const r Real)
(define-fun len2 () Real (+ (* fx fx) (* fy fy) (* fz fz)))
(assert (>= limit 0.0))
(assert (>= r 0.0))
(assert (= (* r r) len2))
(assert (> len2 (* limit limit)))
(define-fun sc () Real (/ limit r))
(assert (not (and (<= 0.0 sc) (< sc 1.0) (=> (> limit 0.0) (> sc 0.0)))))
(check-sat)
