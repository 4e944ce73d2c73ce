; Lemma: coulomb_cap_float16_overshoot -- REFUTED AS INTENDED: "the rounded cap never
;   exceeds the limit" is false. z3 finds finite Float16 inputs with limit >= 1/16 (far
;   from underflow) for which the exact squared norm of the capped force
;   fl(fx sc)^2 + fl(fy sc)^2 + fl(fz sc)^2 is larger than limit^2. The squares of
;   Float16 values are exact in Float32; the Float32 sum is rounded DOWN and limit^2
;   rounded UP, so a model is a genuine overshoot. This is why the bound of
;   coulomb_cap_rounding.smt2 has the factor 1 + 10u, and why a test of the cap must allow
;   a relative tolerance of a few ulps. z3 4.8.12 answers fx = -20.609375, fy = -7.5,
;   fz = -2.83203125, limit = 1.6689453125: |F_t|^2 = limit^2 (1 + 0.93u), u = 2^-11;
;   a larger one is fx = -0.423095703125, fy = -0.0312347412109375,
;   fz = -0.0019512176513671875, limit = 0.212158203125: limit^2 (1 + 4.09u).
; Justifies: the stated tolerance of granula_kernels::hertz_mindlin::hertz_mindlin's cap.
; Assumes: IEEE 754 round-to-nearest-even in Float16 as a PROXY for the f64 code.
; Kind: floating point (QF_FP), Float16 computation, Float32 exact comparison.
; Expect: sat (refuted as intended)
(set-logic QF_FP)
(define-sort H () (_ FloatingPoint 5 11))
(define-sort S () (_ FloatingPoint 8 24))
(declare-const fx H)
(declare-const fy H)
(declare-const fz H)
(declare-const limit H)
(define-fun finite ((x H)) Bool (not (or (fp.isNaN x) (fp.isInfinite x))))
(define-fun len2 () H
  (fp.add RNE (fp.add RNE (fp.mul RNE fx fx) (fp.mul RNE fy fy)) (fp.mul RNE fz fz)))
(define-fun lim2 () H (fp.mul RNE limit limit))
(assert (and (finite fx) (finite fy) (finite fz) (finite limit) (finite len2)))
(assert (fp.geq limit ((_ to_fp 5 11) RNE 0.0625)))
(assert (fp.gt len2 lim2))
(define-fun sc () H (fp.div RNE limit (fp.sqrt RNE len2)))
(define-fun wide ((x H)) S ((_ to_fp 8 24) RNE x))
(define-fun gx () S (wide (fp.mul RNE fx sc)))
(define-fun gy () S (wide (fp.mul RNE fy sc)))
(define-fun gz () S (wide (fp.mul RNE fz sc)))
(define-fun l () S (wide limit))
(define-fun g2_down () S
  (fp.add RTN (fp.add RTN (fp.mul RTN gx gx) (fp.mul RTN gy gy)) (fp.mul RTN gz gz)))
(assert (fp.gt g2_down (fp.mul RTP l l)))
(check-sat)
(get-value (fx fy fz limit))
