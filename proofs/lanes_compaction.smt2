; Lemma: lanes_compaction -- the branch-free compaction writes exactly the selected lanes,
;   in lane order: starting from count c0, the loop
;       maybe[count] = k[l]; count += bit(l)        (l = 0 .. N-1, bit(l) = mask >> l & 1)
;   leaves count = c0 + popcount(mask), keeps every entry below c0, and puts lane l's
;   candidate k[l] at c0 + popcount(mask & (2^l - 1)) for every selected lane l (the q-th
;   entry from c0 is the lane of the q-th set bit); checked for N = 8 and, on the first
;   four lanes, N = 4 (the two widths of granula_kernels::simd::Width). The unselected
;   lanes' writes land at or after the final count: overwritten by the next selected lane,
;   or past the end (the kernel's `maybe` has room for len + N entries). Second check: the
;   induction step of the same loop over any number of items (out[count] = k; count += b
;   keeps out[0..count) and appends k iff b), which is horizon::wake_into.
; Justifies: granula_kernels::simd kernel.rs `reject` (the mixed-chunk branch:
;   `maybe[count] = k[l]; count += bit as usize;`), and granula_kernels::horizon::wake_into
;   (`out[count] = k as u32; count += usize::from(sum >= horizons[k]);`, by induction over
;   the candidates; world.rs wake_par runs it per chunk and moves the pieces together in
;   chunk order).
; Assumes: nothing beyond the bit-vector semantics (count is a usize: 64 bits, no wrap,
;   as count <= len + N < 2^64; the kernel asserts len <= u32::MAX - N).
; Kind: bit vectors and arrays (QF_ABV).
; Code: reject 1cc2bbb335876762
; Code: wake_test 5a36cfb6b2e6198f
; Expect: unsat (proved)
(set-logic QF_ABV)
(declare-const mask (_ BitVec 32))
(declare-const c0 (_ BitVec 64))
(declare-const out0 (Array (_ BitVec 64) (_ BitVec 32)))
(declare-const q (_ BitVec 64))
(declare-const k0 (_ BitVec 32))
(declare-const k1 (_ BitVec 32))
(declare-const k2 (_ BitVec 32))
(declare-const k3 (_ BitVec 32))
(declare-const k4 (_ BitVec 32))
(declare-const k5 (_ BitVec 32))
(declare-const k6 (_ BitVec 32))
(declare-const k7 (_ BitVec 32))
(assert (bvult mask (_ bv256 32)))
(assert (bvult c0 #x7fffffffffffffff))
; bit(l) = mask >> l & 1, as a usize
(define-fun bit ((l (_ BitVec 32))) (_ BitVec 64) ((_ zero_extend 32) (bvand (bvlshr mask l) (_ bv1 32))))
; the loop, unrolled
(define-fun out1 () (Array (_ BitVec 64) (_ BitVec 32)) (store out0 c0 k0))
(define-fun c1 () (_ BitVec 64) (bvadd c0 (bit (_ bv0 32))))
(define-fun out2 () (Array (_ BitVec 64) (_ BitVec 32)) (store out1 c1 k1))
(define-fun c2 () (_ BitVec 64) (bvadd c1 (bit (_ bv1 32))))
(define-fun out3 () (Array (_ BitVec 64) (_ BitVec 32)) (store out2 c2 k2))
(define-fun c3 () (_ BitVec 64) (bvadd c2 (bit (_ bv2 32))))
(define-fun out4 () (Array (_ BitVec 64) (_ BitVec 32)) (store out3 c3 k3))
(define-fun c4 () (_ BitVec 64) (bvadd c3 (bit (_ bv3 32))))
(define-fun out5 () (Array (_ BitVec 64) (_ BitVec 32)) (store out4 c4 k4))
(define-fun c5 () (_ BitVec 64) (bvadd c4 (bit (_ bv4 32))))
(define-fun out6 () (Array (_ BitVec 64) (_ BitVec 32)) (store out5 c5 k5))
(define-fun c6 () (_ BitVec 64) (bvadd c5 (bit (_ bv5 32))))
(define-fun out7 () (Array (_ BitVec 64) (_ BitVec 32)) (store out6 c6 k6))
(define-fun c7 () (_ BitVec 64) (bvadd c6 (bit (_ bv6 32))))
(define-fun out8 () (Array (_ BitVec 64) (_ BitVec 32)) (store out7 c7 k7))
(define-fun c8 () (_ BitVec 64) (bvadd c7 (bit (_ bv7 32))))
; specification: popcount of the low 8 bits, bit by bit
(define-fun popcount ((x (_ BitVec 32))) (_ BitVec 64) (bvadd ((_ zero_extend 63) ((_ extract 0 0) x)) ((_ zero_extend 63) ((_ extract 1 1) x)) ((_ zero_extend 63) ((_ extract 2 2) x)) ((_ zero_extend 63) ((_ extract 3 3) x)) ((_ zero_extend 63) ((_ extract 4 4) x)) ((_ zero_extend 63) ((_ extract 5 5) x)) ((_ zero_extend 63) ((_ extract 6 6) x)) ((_ zero_extend 63) ((_ extract 7 7) x))))
(define-fun below ((l (_ BitVec 32))) (_ BitVec 32) (bvsub (bvshl (_ bv1 32) l) (_ bv1 32)))
(define-fun selected ((l (_ BitVec 32))) Bool (= (bvand (bvlshr mask l) (_ bv1 32)) (_ bv1 32)))
(assert (not (and
  ; N = 8
  (and
    (= c8 (bvadd c0 (popcount (bvand mask (below (_ bv8 32))))))
    (=> (bvult q c0) (= (select out8 q) (select out0 q)))
    (=> (selected (_ bv0 32)) (= (select out8 (bvadd c0 (popcount (bvand mask (below (_ bv0 32)))))) k0))
    (=> (selected (_ bv1 32)) (= (select out8 (bvadd c0 (popcount (bvand mask (below (_ bv1 32)))))) k1))
    (=> (selected (_ bv2 32)) (= (select out8 (bvadd c0 (popcount (bvand mask (below (_ bv2 32)))))) k2))
    (=> (selected (_ bv3 32)) (= (select out8 (bvadd c0 (popcount (bvand mask (below (_ bv3 32)))))) k3))
    (=> (selected (_ bv4 32)) (= (select out8 (bvadd c0 (popcount (bvand mask (below (_ bv4 32)))))) k4))
    (=> (selected (_ bv5 32)) (= (select out8 (bvadd c0 (popcount (bvand mask (below (_ bv5 32)))))) k5))
    (=> (selected (_ bv6 32)) (= (select out8 (bvadd c0 (popcount (bvand mask (below (_ bv6 32)))))) k6))
    (=> (selected (_ bv7 32)) (= (select out8 (bvadd c0 (popcount (bvand mask (below (_ bv7 32)))))) k7)))
  ; N = 4: the first four lanes of a 4-bit mask
  (=> (bvult mask (_ bv16 32)) (and
    (= c4 (bvadd c0 (popcount (bvand mask (below (_ bv4 32))))))
    (=> (bvult q c0) (= (select out4 q) (select out0 q)))
    (=> (selected (_ bv0 32)) (= (select out4 (bvadd c0 (popcount (bvand mask (below (_ bv0 32)))))) k0))
    (=> (selected (_ bv1 32)) (= (select out4 (bvadd c0 (popcount (bvand mask (below (_ bv1 32)))))) k1))
    (=> (selected (_ bv2 32)) (= (select out4 (bvadd c0 (popcount (bvand mask (below (_ bv2 32)))))) k2))
    (=> (selected (_ bv3 32)) (= (select out4 (bvadd c0 (popcount (bvand mask (below (_ bv3 32)))))) k3)))))))
(check-sat)
(reset)
; induction step over any number of items: out[0..count) holds the items selected so far
(set-logic QF_ABV)
(declare-const out (Array (_ BitVec 64) (_ BitVec 32)))
(declare-const count (_ BitVec 64))
(declare-const k (_ BitVec 32))
(declare-const b Bool)
(declare-const q (_ BitVec 64))
(assert (bvult count #x7fffffffffffffff))
(define-fun out_next () (Array (_ BitVec 64) (_ BitVec 32)) (store out count k))
(define-fun count_next () (_ BitVec 64) (bvadd count (ite b (_ bv1 64) (_ bv0 64))))
(assert (not (and (=> (bvult q count) (= (select out_next q) (select out q)))
                  (=> b (and (= (select out_next count) k) (= count_next (bvadd count (_ bv1 64)))))
                  (=> (not b) (= count_next count)))))
(check-sat)
