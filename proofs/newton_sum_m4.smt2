; Lemma: newton_sum_m4 -- the closed form for a particle with M = 4 pair entries: the
;   computed sum h4 = fl(fl(fl(0 + F1 + F2) + F3) + F4) (signs absorbed into F_k)
;   satisfies |h4 - (F1 + F2 + F3 + F4)| <= ((1 + u)^3 - 1) (|F1| + |F2| + |F3| + |F4|).
;   Stated in one piece (four terms, three rounding errors as bounded variables) it times
;   out; it is proved here from three instances of newton_sum_step.smt2.
; Justifies: granula_kernels::reference::accumulate_pairs and scatter_pairs (the same
;   order per slot: accumulation_range_order) for a particle with 4 entries.
; Assumes: the standard model (|delta| <= u, no underflow, no overflow); u >= 0.
; Kind: real arithmetic (QF_NRA) about floating point, scalar.
; Expect: unsat (proved)
(set-logic QF_NRA)
(declare-const F1 Real)
(declare-const F2 Real)
(declare-const F3 Real)
(declare-const F4 Real)
(declare-const u Real)
(declare-const d2 Real)
(declare-const d3 Real)
(declare-const d4 Real)
(define-fun ab ((x Real)) Real (ite (>= x 0.0) x (- x)))
(define-fun within ((x Real) (b Real)) Bool (<= (- b) x b))
(assert (>= u 0.0))
(assert (and (within d2 u) (within d3 u) (within d4 u)))
; computed sums (0 + F1 is exact)
(define-fun h1 () Real F1)
(define-fun h2 () Real (* (+ h1 F2) (+ 1.0 d2)))
(define-fun h3 () Real (* (+ h2 F3) (+ 1.0 d3)))
(define-fun h4 () Real (* (+ h3 F4) (+ 1.0 d4)))
; exact partial sums, sums of magnitudes, error constants
(define-fun s1 () Real F1)
(define-fun s2 () Real (+ s1 F2))
(define-fun s3 () Real (+ s2 F3))
(define-fun s4 () Real (+ s3 F4))
(define-fun t1 () Real (ab F1))
(define-fun t2 () Real (+ t1 (ab F2)))
(define-fun t3 () Real (+ t2 (ab F3)))
(define-fun t4 () Real (+ t3 (ab F4)))
(define-fun next ((c Real)) Real (+ (* c (+ 1.0 u)) u))
(define-fun c1 () Real 0.0)
(define-fun c2 () Real (next c1))
(define-fun c3 () Real (next c2))
; newton_sum_step, instantiated
(define-fun step ((S Real) (E Real) (T Real) (F Real) (c Real) (d Real)) Bool
  (=> (and (>= c 0.0) (within d u) (within E (* c T)) (within S T))
      (within (- (* (+ S E F) (+ 1.0 d)) (+ S F)) (* (next c) (+ T (ab F))))))
(assert (step s1 (- h1 s1) t1 F2 c1 d2))
(assert (step s2 (- h2 s2) t2 F3 c2 d3))
(assert (step s3 (- h3 s3) t3 F4 c3 d4))
(assert (not (within (- h4 s4) (* (- (* (+ 1.0 u) (+ 1.0 u) (+ 1.0 u)) 1.0) t4))))
(check-sat)
