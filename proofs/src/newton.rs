//! Generated lemma of Newton's third law in the accumulation: the entry order of
//! `granula::internals::neighbour::Csr`.

use granula::internals::neighbour::Csr;

use crate::Status;

/// A small pair list, sorted by `(first, second)` as the cell search emits it: slot 0 has
/// M = 4 partners, slot 5 none.
const NEWTON_PAIRS: [(u32, u32); 6] = [(0, 1), (0, 2), (0, 3), (0, 4), (1, 2), (3, 4)];
const NEWTON_SLOTS: usize = 6;

/// The error constant after `j` terms, `c_1 = 0`, `c_(j+1) = next(c_j)` (newton_sum_step).
fn error_constant(j: usize) -> String {
    if j == 1 {
        "0.0".into()
    } else {
        format!("(next {})", error_constant(j - 1))
    }
}

pub fn newton_total_csr() -> String {
    let first: Vec<u32> = NEWTON_PAIRS.iter().map(|p| p.0).collect();
    let second: Vec<u32> = NEWTON_PAIRS.iter().map(|p| p.1).collect();
    let mut csr = Csr::default();
    csr.build(NEWTON_SLOTS, &first, &second);
    let slot = |k: usize| &csr.entries[csr.offsets[k] as usize..csr.offsets[k + 1] as usize];
    // Each pair has exactly two entries: `+` at its first slot, `-` at its second.
    let mut seen = vec![Vec::new(); NEWTON_PAIRS.len()];
    for k in 0..NEWTON_SLOTS {
        for &e in slot(k) {
            seen[(e >> 1) as usize].push((k as u32, e & 1));
        }
    }
    for (q, s) in seen.iter().enumerate() {
        assert_eq!(s, &[(NEWTON_PAIRS[q].0, 0), (NEWTON_PAIRS[q].1, 1)], "Csr entries of pair {q}");
    }
    let m = (0..NEWTON_SLOTS).map(|k| slot(k).len()).max().expect("slots");
    // The signed term of an entry: + P_q at the pair's first slot, - P_q at its second.
    let term = |e: u32| if e & 1 == 0 { format!("P{}", e >> 1) } else { format!("(- P{})", e >> 1) };
    let mut sums = String::new();
    let mut slots = String::new();
    let mut total = String::new();
    for k in 0..NEWTON_SLOTS {
        let entries = slot(k);
        total += &format!("(declare-const H{k} Real)\n");
        if entries.is_empty() {
            sums += &format!("; slot {k}: no entries\n");
            total += &format!("(assert (= H{k} 0.0))\n");
            continue;
        }
        let terms: Vec<String> = entries.iter().map(|&e| term(e)).collect();
        let magnitudes: Vec<String> = terms.iter().map(|t| format!("(ab {t})")).collect();
        sums += &format!(
            "; slot {k}: entries {entries:?}\n(define-fun s{k} () Real (+ 0.0 {}))\n(define-fun t{k} () Real (+ 0.0 {}))\n",
            terms.join(" "),
            magnitudes.join(" ")
        );
        total += &format!("(assert (within (- H{k} s{k}) (* {} t{k})))\n", error_constant(entries.len()));
        if entries.len() == 1 {
            continue;
        }
        // The computed sum of slot k in entry order, one rounding per addition after the
        // first (exact: +0.0 + x = x), bounded by chained newton_sum_step instances.
        slots += &format!("; slot {k}: the sum of {} entries in order\n(push 1)\n", entries.len());
        slots += &format!("(define-fun s{k}_1 () Real {t})\n(define-fun h{k}_1 () Real {t})\n(define-fun t{k}_1 () Real (ab {t}))\n", t = terms[0]);
        for (i, t) in terms.iter().enumerate().skip(1) {
            let n = i + 1;
            slots += &format!(
                "(declare-const d{k}_{n} Real)
(assert (within d{k}_{n} u))
(define-fun s{k}_{n} () Real (+ s{k}_{i} {t}))
(define-fun h{k}_{n} () Real (* (+ h{k}_{i} {t}) (+ 1.0 d{k}_{n})))
(define-fun t{k}_{n} () Real (+ t{k}_{i} (ab {t})))
(assert (step s{k}_{i} (- h{k}_{i} s{k}_{i}) t{k}_{i} {t} {c} d{k}_{n}))
",
                c = error_constant(i)
            );
        }
        slots += &format!(
            "(assert (not (within (- h{k}_{n} s{k}) (* {c} t{k}))))\n(check-sat)\n(pop 1)\n",
            n = entries.len(),
            c = error_constant(entries.len())
        );
    }
    let pairs: Vec<String> = (0..NEWTON_PAIRS.len()).map(|q| format!("(ab P{q})")).collect();
    let c_m = format!("(- {} 1.0)", (1..m).fold("1.0".to_string(), |acc, _| format!("(* {acc} (+ 1.0 u))")));
    format!(
        "; Lemma: newton_total_csr -- Newton's third law of the accumulation, with its rounding
;   bound: for the pair list {pairs_list:?} over {n_slots} slots, indexed by
;   granula::internals::neighbour::Csr::build exactly as the world does (entry e: pair e >> 1, + at
;   its first slot, - at its second; the entries of each slot are listed below), the
;   per-particle sums computed in entry order satisfy
;     |Sum_k fl(F_k)| <= 2 ((1 + u)^(M-1) - 1) Sum_pairs |P_p|,   M = {m} (largest slot),
;   per force component. With u = 0 (exact arithmetic) the total internal force is exactly
;   zero: each pair force enters once with + and once with -. First, for each slot with
;   m >= 2 entries, the computed sum h is within c_m = (1 + u)^(m-1) - 1 times the sum of
;   magnitudes of the exact sum (chained newton_sum_step instances; one check each); then
;   the total, with those bounds as hypotheses on the computed sums H_k (each pair is
;   counted in two slots, hence the factor 2). A pair not in contact is skipped by both of
;   its slots (PairForces::in_contact): the same list without that pair.
; Justifies: granula_kernels::reference::accumulate_pairs with the index of
;   granula::internals::neighbour::Csr::build (the test also checks the two entries of every pair),
;   and reference::scatter_pairs / scatter_pairs_range, the world's accumulation (serial
;   and threaded), which add each slot's terms in the same order
;   (accumulation_range_order).
; Assumes: the standard model (|delta| <= u, no underflow, no overflow); u >= 0; the exact
;   pair forces P_p are the same numbers for both slots (one stored value per pair).
; Kind: real arithmetic (QF_NRA) about floating point, scalar. Generated by proofs/src/newton.rs
;   from Csr::build; do not edit (GRANULA_BLESS_PROOFS=1 regenerates it).
{expect}
(set-logic QF_NRA)
(declare-const u Real)
{decl}(define-fun ab ((x Real)) Real (ite (>= x 0.0) x (- x)))
(define-fun within ((x Real) (b Real)) Bool (<= (- b) x b))
(define-fun next ((c Real)) Real (+ (* c (+ 1.0 u)) u))
; newton_sum_step, instantiated below
(define-fun step ((S Real) (E Real) (T Real) (F Real) (c Real) (d Real)) Bool
  (=> (and (>= c 0.0) (within d u) (within E (* c T)) (within S T))
      (within (- (* (+ S E F) (+ 1.0 d)) (+ S F)) (* (next c) (+ T (ab F))))))
(assert (>= u 0.0))
; exact sums s_k and sums of magnitudes t_k of each slot
{sums}{slots}; the total of the computed sums H_k
{total}(assert (not (within (+ 0.0 {totals}) (* 2.0 {c_m} (+ {pairs_abs})))))
(check-sat)
",
        pairs_list = NEWTON_PAIRS,
        n_slots = NEWTON_SLOTS,
        expect = Status::Proved.header(),
        decl = (0..NEWTON_PAIRS.len()).map(|q| format!("(declare-const P{q} Real)\n")).collect::<String>(),
        totals = (0..NEWTON_SLOTS).map(|k| format!("H{k}")).collect::<Vec<_>>().join(" "),
        pairs_abs = pairs.join(" "),
    )
}
