//! z3 over every lemma (`proofs/README.md`), by family, and over the deliberately false
//! variants, which it must refute.

use granula_proofs::{accumulation, check_group, false_variants, z3};

#[test]
fn skin_safety_lemmas() {
    check_group("skin_");
}

#[test]
fn coulomb_cap_lemmas() {
    check_group("coulomb_");
}

#[test]
fn damping_lemmas() {
    check_group("damping_");
}

#[test]
fn morton_lemmas() {
    check_group("morton_");
}

#[test]
fn newton_third_law_lemmas() {
    check_group("newton_");
}

#[test]
fn contact_horizon_lemmas() {
    check_group("horizon_");
}

#[test]
fn lane_masking_lemmas() {
    check_group("lanes_");
}

/// The accumulation lemmas take their loop conditions from the reference's
/// `scatter_pairs_range`. The SIMD path's one-line-per-slot form
/// (`kernels/src/simd/accumulate.rs`) has the same loops, with one comparison in place of
/// each of the reference's slot tests: `proofs/accumulation_slot_test.smt2` proves that it
/// decides as the reference's three conditions (the ones checked here) do.
#[test]
fn accumulation_order_lemmas() {
    let conditions = accumulation::scatter_conditions().map(|(code, _)| code);
    assert_eq!(
        conditions.each_ref().map(String::as_str),
        ["j < lo || j >= hi", "i >= hi", "j < hi"],
        "reference.rs scatter_pairs_range changed its slot tests: review proofs/accumulation_slot_test.smt2 \
         (which states the reference's tests) against them, then update them here"
    );
    check_group("accumulation_");
}

/// The same generators with a wrong constant, and hand-written lemmas without one of their
/// assumptions: z3 must find the counterexample.
#[test]
fn false_lemmas_are_not_proved() {
    for (name, text) in false_variants() {
        let a = z3(name, &text);
        println!("{name:<40} {:?} {:6.2} s", a.verdicts, a.seconds);
        assert_eq!(a.verdicts, ["sat"], "{name}: a false lemma must be refuted, z3 said\n{}", a.output);
    }
}
