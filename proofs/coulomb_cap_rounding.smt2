; Lemma: coulomb_cap_rounding -- the rounded cap never exceeds the limit by more than a
;   factor 1 + 10u in the squared norm (|F_t| <= limit (1 + 5u)), in both branches:
;   sliding (len2 > fl(limit^2)): |fl(F_t * sc)|^2 <= limit^2 (1 + 10u);
;   sticking (len2 <= fl(limit^2)): the unchanged |F_t|^2 <= limit^2 (1 + 10u) (the
;   comparison itself is rounded, so a sticking force can also be above limit by ~4u).
;   For f64, u = 2^-53: |F_t| <= mu F_n (1 + 5.6e-16), where mu F_n is the computed limit.
;   Assembled from instances of the step lemmas (coulomb_cap_rounding_len2, _scale,
;   _component (once per axis), _constant), written over the atoms
;   fx2 = fx^2, ..., sc2 = sc^2, gx2 = fl(fx sc)^2, ... that the steps talk about.
; Justifies: granula_kernels::hertz_mindlin::hertz_mindlin, step 3 (the cap), in floating
;   point; the tolerance that a test of the cap must allow.
; Assumes: the standard model (|delta| <= u <= 2^-10, no underflow, no overflow, no FMA).
;   Float16 lemmas (coulomb_cap_float16_*) show that the overshoot is real and that
;   no NaN or infinity appears; underflow is excluded here, not handled.
; Kind: real arithmetic (QF_NRA) about floating point, 3-D via scalar atoms.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const fx2 Real)
(declare-const fy2 Real)
(declare-const fz2 Real)
(declare-const L Real)
(declare-const u Real)
(declare-const len2 Real)
(declare-const lim2 Real)
(declare-const sc2 Real)
(declare-const d9 Real)
(declare-const gx2 Real)
(declare-const gy2 Real)
(declare-const gz2 Real)
(declare-const F Real)
(declare-const m3 Real)
(declare-const m5 Real)
(declare-const p2 Real)
(declare-const b Real)
(define-fun within ((x Real) (e Real)) Bool (<= (- e) x e))
(assert (and (>= u 0.0) (<= u (/ 1.0 1024.0))))
(assert (and (>= fx2 0.0) (>= fy2 0.0) (>= fz2 0.0) (>= L 0.0)))
(assert (= F (+ fx2 fy2 fz2)))
(assert (= m3 (* (- 1.0 u) (- 1.0 u) (- 1.0 u))))
(assert (= m5 (* m3 (- 1.0 u) (- 1.0 u))))
(assert (= p2 (* (+ 1.0 u) (+ 1.0 u))))
(assert (= b (+ 1.0 (* 10.0 u))))
; coulomb_cap_rounding_len2 (lower half)
(assert (>= len2 (* m3 F)))
; lim2 = fl(limit * limit), L = limit^2
(assert (within d9 u))
(assert (= lim2 (* L (+ 1.0 d9))))
(define-fun sliding () Bool (> len2 lim2))
; coulomb_cap_rounding_scale (applies when len2 > 0, i.e. when sliding)
(assert (=> sliding (<= (* sc2 F m5) (* L p2))))
; coulomb_cap_rounding_component, one instance per axis
(assert (<= gx2 (* fx2 sc2 p2)))
(assert (<= gy2 (* fy2 sc2 p2)))
(assert (<= gz2 (* fz2 sc2 p2)))
; coulomb_cap_rounding_constant
(assert (<= (* p2 p2) (* b m5)))
(assert (<= (+ 1.0 u) (* b m3)))
(define-fun out2 () Real (ite sliding (+ gx2 gy2 gz2) F))
(assert (not (<= out2 (* L b))))
(check-sat)
