; Lemma: lanes_zero_sum -- adding a zero changes no sum: in IEEE binary64 with round to
;   nearest, for every s other than -0 (NaN and infinities included),
;   (1) s + (+0) = s + (-0) = s - (+0) = s - (-0) = s bit for bit (z3's one NaN stands
;       for every NaN; x86 returns a NaN operand's payload);
;   (2) a sum or difference is -0 only as (-0) + (-0) or (-0) - (+0), so a sum that starts
;       at +0 never becomes -0, whatever is added or subtracted;
;   hence every sum started at +0 is unchanged, bit for bit, by the +0 or -0 of a lane or
;   candidate that carries no force.
; Justifies: granula_kernels::simd kernel.rs, the lane tallies (normal_energy,
;   spring_energy, tangential_damping_loss start at splat(0.0) and add select(..., zero));
;   reference::scatter_pairs_range and accumulate_pairs (sums start at 0.0; a touching
;   candidate with k_t <= 0 adds its +0 force and lever); the simd module's "sign of a zero"
;   argument (a kernel zero of either sign leaves the accumulated force unchanged).
; Assumes: IEEE 754 binary64 addition and subtraction, round to nearest even (Rust's
;   default, no flush-to-zero).
; Kind: floating point (QF_FP), Float64, bit-precise (three checks, each in a fresh solver
;   state: z3 takes 20 s for them after push/pop, 1 s this way).
; Expect: unsat (proved)
(set-logic QF_FP)
(declare-const s (_ FloatingPoint 11 53))
(declare-const t (_ FloatingPoint 11 53))
(define-fun pz () (_ FloatingPoint 11 53) (_ +zero 11 53))
(define-fun nz () (_ FloatingPoint 11 53) (_ -zero 11 53))
; (1)
(assert (not (= s nz)))
(assert (not (and (= (fp.add RNE s pz) s) (= (fp.add RNE s nz) s) (= (fp.sub RNE s pz) s) (= (fp.sub RNE s nz) s))))
(check-sat)
(reset)
; (2) sums
(set-logic QF_FP)
(declare-const s (_ FloatingPoint 11 53))
(declare-const t (_ FloatingPoint 11 53))
(define-fun pz () (_ FloatingPoint 11 53) (_ +zero 11 53))
(define-fun nz () (_ FloatingPoint 11 53) (_ -zero 11 53))
(assert (fp.isZero (fp.add RNE s t)))
(assert (fp.isNegative (fp.add RNE s t)))
(assert (not (and (= s nz) (= t nz))))
(check-sat)
(reset)
; (2) differences
(set-logic QF_FP)
(declare-const s (_ FloatingPoint 11 53))
(declare-const t (_ FloatingPoint 11 53))
(define-fun pz () (_ FloatingPoint 11 53) (_ +zero 11 53))
(define-fun nz () (_ FloatingPoint 11 53) (_ -zero 11 53))
(assert (fp.isZero (fp.sub RNE s t)))
(assert (fp.isNegative (fp.sub RNE s t)))
(assert (not (and (= s nz) (= t pz))))
(check-sat)
