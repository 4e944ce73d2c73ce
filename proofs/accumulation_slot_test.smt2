; Lemma: accumulation_slot_test -- the SIMD accumulation's one-comparison slot test decides
;   as the reference's range tests do. For 64-bit unsigned lo, len and slots x, i, j, with
;   hi = lo + len not wrapping, `line_of(x)` is `x - lo` (mod 2^64) if that is below len,
;   else none. Then:
;   (1) line_of(x) is some iff lo <= x < hi (so x - lo does not wrap: the index is the
;       integer difference the reference takes): the loop over the pairs below own skips exactly where the reference's `j < lo || j >= hi` holds
;       (both then test in_contact alike), and adds to line j - lo, as the reference does;
;   (2) for a first slot i >= lo (every pair from own on: own is the partition point of
;       first < lo of a list sorted by first), line_of(i) is none iff i >= hi, the
;       reference's `break`;
;   (3) for such an i and a second slot j > i, line_of(j) is some iff j < hi, the
;       reference's test before adding to the second slot.
;   So sum_lines makes the reference's decisions in the reference's order, and
;   accumulation_range_order (generated from the reference's conditions) covers it; every
;   line index it uses is below len, so its unchecked reads and writes are in bounds, for
;   any input (one against the sorting only changes which pairs are summed).
; Justifies: granula_kernels::simd accumulate.rs sum_lines (`line_of` and its three uses:
;   `let Some(j) = line_of(pair_j[k]) else { continue };`, `let Some(i) =
;   line_of(pair_i[k]) else { break };`, `if let Some(j) = line_of(pair_j[k]) {`) and its
;   unsafe `take` / `add_to_second` calls (condition `s < len`).
; Assumes: usize is 64 bits (the x86-64 builds granula supports); lo + len does not wrap
;   (a slot range of the particle columns, whose length fits in memory); slots are u32
;   widened to usize (a subset of the 64-bit values proved here).
; Kind: bit vectors (QF_BV).
; Code: sum_lines_loops ac1d8722769eb384
; Expect: unsat (proved)
(set-logic QF_BV)
(declare-const lo (_ BitVec 64))
(declare-const len (_ BitVec 64))
(declare-const x (_ BitVec 64))
(declare-const i (_ BitVec 64))
(declare-const j (_ BitVec 64))
(define-fun hi () (_ BitVec 64) (bvadd lo len))
(define-fun line ((x (_ BitVec 64))) (_ BitVec 64) (bvsub x lo))
(define-fun in_range ((x (_ BitVec 64))) Bool (bvult (line x) len))
; hi = lo + len does not wrap
(assert (bvule lo hi))
(assert (not (and (= (in_range x) (and (bvuge x lo) (bvult x hi)))
                  (=> (bvuge i lo) (= (not (in_range i)) (bvuge i hi)))
                  (=> (and (bvuge i lo) (bvugt j i)) (= (in_range j) (bvult j hi))))))
(check-sat)
