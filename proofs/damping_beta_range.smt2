; Lemma: damping_beta_range -- for L = ln e <= 0 (0 < e <= 1),
;   beta = L / sqrt(L^2 + pi^2) lies in (-1, 0], and beta = 0 exactly when L = 0 (e = 1).
; Justifies: granula_kernels::damping::beta (`l / (l * l + PI * PI).sqrt()`).
; Assumes: exact real arithmetic; ln e <= 0 for 0 < e <= 1 (a property of ln that is not
;   proved here); pi > 0 (only its sign is used); q is the non-negative root of L^2 + pi^2.
; Kind: real arithmetic (QF_NRA), scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const L Real)
(declare-const pi Real)
(declare-const q Real)
(assert (<= L 0.0))
(assert (> pi 0.0))
(assert (>= q 0.0))
(assert (= (* q q) (+ (* L L) (* pi pi))))
(define-fun beta () Real (/ L q))
(assert (not (and (< (- 1.0) beta) (<= beta 0.0) (= (= beta 0.0) (= L 0.0)))))
(check-sat)
