; Lemma: lanes_select -- a masked-out lane stores exactly +0.0. A lane of a mask is all
;   zeros or all ones (M); M is closed under AND and NOT, so every mask the contact pass
;   combines (touching = (delta > 0) & (d > 0), live = touching & (k_t > 0), live & lanes,
;   counted & !sliding) is a lane mask. For m in M:
;   (1) AVX's blend by the mask's top bit (vblendvpd, what wide's f64x4/f64x8 `select`
;       compiles to on x86-64-v3) equals the bitwise blend (m & t) | (!m & f) (wide's
;       portable fallback), so the result does not depend on the build;
;   (2) select(m, t, +0.0) is the bit pattern 0 (+0.0) when m = 0 and t when m = all ones;
;   (3) movemask (to_bitmask) reports bit 1 exactly for the all-ones lanes, so
;       `touching.bitmask()` (in_contact) and the contact count agree with the masks.
; Justifies: granula_kernels::simd kernel.rs `cap_phase` (`live_or_zero`: force, lever and
;   spring of a lane that is not live, i.e. delta <= 0, d = 0, k_t <= 0 or padding, are
;   +0.0), the energy tallies `select(live & lanes, term, zero)` of normal_phase and
;   cap_phase, the trial_phase rotation select, and `(touching & lanes).bitmask()`.
; Assumes: the comparisons (vcmppd: simd_gt, simd_le, simd_eq) write all ones or all zeros
;   per lane (their hardware definition; not proved here); bit 63 is the lane's top bit.
; Kind: bit vectors (QF_BV), one 64-bit lane.
; Code: live_lanes 0f5fbc494fbd8b3f
; Code: live_or_zero 84570de764272ea6
; Expect: unsat (proved)
(set-logic QF_BV)
(define-fun ones () (_ BitVec 64) #xffffffffffffffff)
(define-fun zero () (_ BitVec 64) #x0000000000000000)
(define-fun lane_mask ((m (_ BitVec 64))) Bool (or (= m zero) (= m ones)))
(define-fun blendv ((m (_ BitVec 64)) (t (_ BitVec 64)) (f (_ BitVec 64))) (_ BitVec 64)
  (ite (= ((_ extract 63 63) m) #b1) t f))
(define-fun bitblend ((m (_ BitVec 64)) (t (_ BitVec 64)) (f (_ BitVec 64))) (_ BitVec 64)
  (bvor (bvand m t) (bvand (bvnot m) f)))
(define-fun movemask ((m (_ BitVec 64))) (_ BitVec 1) ((_ extract 63 63) m))
(declare-const m1 (_ BitVec 64))
(declare-const m2 (_ BitVec 64))
(declare-const t (_ BitVec 64))
(declare-const f (_ BitVec 64))
(assert (lane_mask m1))
(assert (lane_mask m2))
(assert (not (and (lane_mask (bvand m1 m2))
                  (lane_mask (bvnot m1))
                  (= (blendv m1 t f) (bitblend m1 t f))
                  (=> (= m1 zero) (= (blendv m1 t zero) zero))
                  (=> (= m1 ones) (= (blendv m1 t zero) t))
                  (= (= (movemask m1) #b1) (= m1 ones)))))
(check-sat)
