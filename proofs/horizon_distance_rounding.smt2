; Lemma: horizon_distance_rounding -- rounding of a computed distance
;   d = fl(sqrt(fl(fl(fl(rx*rx) + fl(ry*ry)) + fl(rz*rz)))) with rx = fl(x_i - x_j), ...:
;   (1) the squared norm lies within [(1-u)^5, (1+u)^5] times the exact |x_i - x_j|^2 =
;       X + Y + Z (each term carries the rounding of its difference twice, its square, and
;       at most two additions; all terms are >= 0);
;   (2) then d lies within [(1-4u), (1+4u)] times the exact distance a = sqrt(X + Y + Z)
;       ((1+u)^3.5 <= 1 + 4u for u <= 2^-10).
; Justifies: the distances of granula_kernels::horizon::horizon (`distance2.sqrt()` of the
;   d2 computed in src/world.rs), of the contact test in reference::pair_kinematics and
;   the SIMD kernel (the same sequence), and of the relative speed |v - V| in
;   horizon::advance_travel (the same sequence on velocities); steps of horizon_rounding
;   and horizon_travel_rounding.
; Assumes: the standard model (|delta| <= u <= 2^-10, no underflow, no overflow, no FMA:
;   .cargo/config.toml enables FMA instructions but rustc does not contract a * b + c);
;   sqrt correctly rounded (IEEE 754).
; Kind: real arithmetic (QF_NRA) about floating point, scalar (two checks).
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const u Real)
(define-fun within ((x Real) (b Real)) Bool (<= (- b) x b))
(define-fun lo () Real (* (- 1.0 u) (- 1.0 u) (- 1.0 u) (- 1.0 u) (- 1.0 u)))
(define-fun hi () Real (* (+ 1.0 u) (+ 1.0 u) (+ 1.0 u) (+ 1.0 u) (+ 1.0 u)))
(assert (and (>= u 0.0) (<= u (/ 1.0 1024.0))))
; (1) the squared norm: X = rx^2, Y = ry^2, Z = rz^2 exact; e1..e3 round the differences,
;     e4..e6 the squares, e7, e8 the two additions
(declare-const X Real)
(declare-const Y Real)
(declare-const Z Real)
(declare-const e1 Real)
(declare-const e2 Real)
(declare-const e3 Real)
(declare-const e4 Real)
(declare-const e5 Real)
(declare-const e6 Real)
(declare-const e7 Real)
(declare-const e8 Real)
(assert (and (within e1 u) (within e2 u) (within e3 u) (within e4 u)))
(assert (and (within e5 u) (within e6 u) (within e7 u) (within e8 u)))
(assert (and (>= X 0.0) (>= Y 0.0) (>= Z 0.0)))
(define-fun d2 () Real
  (* (+ (* (+ (* X (+ 1.0 e1) (+ 1.0 e1) (+ 1.0 e4)) (* Y (+ 1.0 e2) (+ 1.0 e2) (+ 1.0 e5))) (+ 1.0 e7))
        (* Z (+ 1.0 e3) (+ 1.0 e3) (+ 1.0 e6)))
     (+ 1.0 e8)))
(assert (not (and (<= (* lo (+ X Y Z)) d2) (<= d2 (* hi (+ X Y Z))))))
(check-sat)
(reset)
; (2) the square root (a fresh solver state: z3 is slower on nonlinear problems after
;     push/pop): s = sqrt(d2c) exact, d = fl(s) = s (1 + e9); D = |r|^2 = a^2
(set-logic QF_NRA)
(declare-const u Real)
(define-fun within ((x Real) (b Real)) Bool (<= (- b) x b))
(define-fun lo () Real (* (- 1.0 u) (- 1.0 u) (- 1.0 u) (- 1.0 u) (- 1.0 u)))
(define-fun hi () Real (* (+ 1.0 u) (+ 1.0 u) (+ 1.0 u) (+ 1.0 u) (+ 1.0 u)))
(assert (and (>= u 0.0) (<= u (/ 1.0 1024.0))))
(declare-const D Real)
(declare-const d2c Real)
(declare-const s Real)
(declare-const a Real)
(declare-const e9 Real)
(assert (within e9 u))
(assert (and (>= a 0.0) (= (* a a) D)))
(assert (and (>= s 0.0) (= (* s s) d2c)))
(assert (and (<= (* lo D) d2c) (<= d2c (* hi D))))
(define-fun d () Real (* s (+ 1.0 e9)))
(assert (not (and (<= (* (- 1.0 (* 4.0 u)) a) d) (<= d (* (+ 1.0 (* 4.0 u)) a)))))
(check-sat)
