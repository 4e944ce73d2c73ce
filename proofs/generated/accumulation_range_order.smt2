; Lemma: accumulation_range_order -- summing slot ranges separately visits each slot's
;   pairs in the serial order. For a pair list sorted by (first, second) with
;   first < second < n, take a pair p = (i, j), a slot range lo <= k < hi (the slots one
;   thread sums) and own, the first pair with first >= lo (p < own iff i < lo: the list is
;   sorted and world.rs accumulate_par passes first.partition_point(|&i| i < lo)). Then the
;   contributions of p to slot k in scatter_pairs_range(lo, .., own) -- from the pairs below
;   own, `-F` to the second slot unless `!in_contact[k] || j < lo || j >= hi`; from own on, stopping at
;   `i >= hi`, `+F` to the first slot and `-F` to the second if `j < hi`
;   (conditions parsed from the code) -- are exactly those of the serial pass
;   scatter_pairs = scatter_pairs_range(0, .., 0) over all n slots, and exactly the entries of
;   Csr::build (`+` at the first slot, `-` at the second), and p adds to k at most once.
;   Second check: the stop condition holds for every later pair once it holds (it is
;   monotone in the sorted first slot), so the loop from own visits exactly the pairs with
;   own <= p and not stop(i). Both passes visit the pairs in increasing p (the loop over
;   0..own, then the loop from own; the serial loop over 0..n; Csr::build scatters in list
;   order), so every slot receives the same terms in the same order: the same bits, for any
;   split into ranges (accumulate_par's ranges partition 0..n: starts[0] = 0, increasing).
;   Candidates not in contact are skipped alike by every pass (and would add a zero:
;   lanes_zero_sum). So newton_total_csr's bound holds for scatter_pairs and the threaded
;   accumulation too.
; Justifies: granula_kernels::reference::{scatter_pairs, scatter_pairs_range} and
;   src/world.rs accumulate_par (threads give the serial bits), and the claim of
;   scatter_pairs that it sums in the order of accumulate_pairs with Csr::build.
; Assumes: the list is sorted by (first, second) with first < second (CellSearch::find
;   and ContactList keep it so; horizon::wake keeps list order); own is the partition point
;   of first < lo; the torque columns follow the force columns (the same loop bodies add
;   +c to both slots).
; Kind: linear integer arithmetic (QF_LIA), one pair and one slot (two checks). Generated
;   by proofs/src/accumulation.rs from the loop conditions of scatter_pairs_range in
;   kernels/src/reference.rs (the code it models: its `; Code:` lines); do not edit
;   (GRANULA_BLESS_PROOFS=1 regenerates it).
; Code: scatter_pairs_range 9289f60ecc2a529a
; Code: sum_lines_loops ac1d8722769eb384
; Expect: unsat (proved)
(set-logic QF_LIA)
(declare-const n Int)
(declare-const lo Int)
(declare-const hi Int)
(declare-const own Int)
(declare-const p Int)
(declare-const i Int)
(declare-const j Int)
(declare-const k Int)
; conditions of scatter_pairs_range, as written in reference.rs
(define-fun skip ((i Int) (j Int) (lo Int) (hi Int)) Bool (or (< j lo) (>= j hi)))
(define-fun stop ((i Int) (j Int) (lo Int) (hi Int)) Bool (>= i hi))
(define-fun second ((i Int) (j Int) (lo Int) (hi Int)) Bool (< j hi))
; what slot k receives from pair p in a pass over the slots lo..hi
(define-fun plus ((lo Int) (hi Int) (own Int)) Bool (and (>= p own) (not (stop i j lo hi)) (= i k)))
(define-fun minus ((lo Int) (hi Int) (own Int)) Bool
  (or (and (< p own) (not (skip i j lo hi)) (= j k))
      (and (>= p own) (not (stop i j lo hi)) (second i j lo hi) (= j k))))
(assert (and (<= 0 i) (< i j) (< j n) (<= 0 p)))
(assert (and (<= 0 lo) (< lo hi) (<= hi n) (<= lo k) (< k hi)))
(assert (= (< p own) (< i lo)))
(assert (not (and (= (plus lo hi own) (plus 0 n 0))
                  (= (minus lo hi own) (minus 0 n 0))
                  (= (plus 0 n 0) (= i k))
                  (= (minus 0 n 0) (= j k))
                  (not (and (plus lo hi own) (minus lo hi own))))))
(check-sat)
(reset)
; the stop condition is monotone in the (sorted) first slot
(set-logic QF_LIA)
(declare-const i Int)
(declare-const j Int)
(declare-const i2 Int)
(declare-const j2 Int)
(declare-const lo Int)
(declare-const hi Int)
(define-fun stop ((i Int) (j Int) (lo Int) (hi Int)) Bool (>= i hi))
(assert (and (<= i i2) (< i j) (< i2 j2)))
(assert (stop i j lo hi))
(assert (not (stop i2 j2 lo hi)))
(check-sat)
