; Lemma: coulomb_cap_rounding_len2 -- rounding of the squared norm: the computed
;   len2 = fl(fl(fl(fx*fx) + fl(fy*fy)) + fl(fz*fz)) lies within
;   [(1-u)^3, (1+u)^3] times the exact |F_t|^2 = A + B + C.
; Justifies: granula_kernels::vec3::norm2 as used by hertz_mindlin (`f_t_len2`), one step
;   of the rounding bound coulomb_cap_rounding.smt2.
; Assumes: the standard model of floating point: every operation returns
;   exact * (1 + delta) with |delta| <= u (round to nearest, no underflow, no overflow,
;   no fused multiply-add); u <= 2^-10 covers f64 (2^-53), f32 (2^-24) and
;   Float16 (2^-11). A, B, C stand for fx^2, fy^2, fz^2 >= 0.
; Kind: real arithmetic (QF_NRA) about floating point, scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const A Real)
(declare-const B Real)
(declare-const C Real)
(declare-const u Real)
(declare-const d1 Real)
(declare-const d2 Real)
(declare-const d3 Real)
(declare-const d4 Real)
(declare-const d5 Real)
(define-fun within ((x Real) (b Real)) Bool (<= (- b) x b))
(assert (and (>= u 0.0) (<= u (/ 1.0 1024.0))))
(assert (and (within d1 u) (within d2 u) (within d3 u) (within d4 u) (within d5 u)))
(assert (and (>= A 0.0) (>= B 0.0) (>= C 0.0)))
(define-fun len2 () Real
  (* (+ (* (+ (* A (+ 1.0 d1)) (* B (+ 1.0 d2))) (+ 1.0 d4)) (* C (+ 1.0 d3))) (+ 1.0 d5)))
(define-fun lo () Real (* (- 1.0 u) (- 1.0 u) (- 1.0 u)))
(define-fun hi () Real (* (+ 1.0 u) (+ 1.0 u) (+ 1.0 u)))
(assert (not (and (<= (* lo (+ A B C)) len2) (<= len2 (* hi (+ A B C))))))
(check-sat)
