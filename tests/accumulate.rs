//! The SIMD path's accumulation (`simd::scatter_pairs_range`, each slot's sums in one line)
//! against the reference's `reference::scatter_pairs_range`: for random sorted pair lists
//! (slots anywhere, repeated firsts, candidates in and out of contact, forces of every sign
//! and scale, zeros of both signs) split into one to four slot ranges at random points, every
//! force and torque component must be bitwise equal, and the scratch (lines and touched bits)
//! must be clear again after each call. Both add the same terms in the same order, so nothing
//! looser is right. Up to 200 slots and 120 candidates: ranges with fewer than one candidate
//! per `simd::FRONTIER_SLOTS` slots take the touched bits' form, over several 64-slot words,
//! some with no contact at all (the path that does not read the lines); denser ones, and the
//! dense lists (a chain in contact through every slot), take the frontier's. The kernels'
//! unit test `frontier_and_marked_lines_give_the_references_bits` runs each form on every
//! list.

use granula::kernels::reference::{self, ForceSums, PairForces};
use granula::kernels::simd::{self, SumScratch};
use proptest::prelude::*;

/// A force component: zero of either sign, or a value from 1e-12 to 1e6 of either sign.
fn component() -> impl Strategy<Value = f64> {
    prop_oneof![
        1 => Just(0.0),
        1 => Just(-0.0),
        8 => (-12.0f64..6.0, any::<bool>()).prop_map(|(e, neg)| if neg { -(10f64.powf(e)) } else { 10f64.powf(e) }),
    ]
}

/// Up to `max` contact flags with the six force and lever components of a candidate.
fn contact_forces(max: usize) -> impl Strategy<Value = Vec<(bool, [f64; 6])>> {
    prop::collection::vec((any::<bool>(), [component(), component(), component(), component(), component(), component()]), 0..max)
}

/// The pair forces of `len` candidates, taken from `forces` in turn (none in contact if it is
/// empty).
fn pair_forces(len: usize, forces: &[(bool, [f64; 6])]) -> PairForces {
    let mut f = PairForces::default();
    f.resize(len);
    for (k, (touching, c)) in forces.iter().cycle().take(len).enumerate() {
        f.in_contact[k] = *touching;
        (f.fx[k], f.fy[k], f.fz[k], f.cx[k], f.cy[k], f.cz[k]) = (c[0], c[1], c[2], c[3], c[4], c[5]);
    }
    f
}

/// Every component of the six sum columns bitwise equal.
fn same_bits(expected: &[Vec<f64>; 6], got: &[Vec<f64>; 6]) -> Result<(), TestCaseError> {
    for (c, (e, g)) in expected.iter().zip(got).enumerate() {
        for k in 0..e.len() {
            prop_assert_eq!(e[k].to_bits(), g[k].to_bits(), "column {} of slot {}: {} against {}", c, k, e[k], g[k]);
        }
    }
    Ok(())
}

/// Radii of the slots, a sorted candidate list (`first < second`, by `first` then `second`),
/// its contact flags and forces, and the cuts of the slot ranges (from 0 to the slot count).
type Case = (Vec<f64>, Vec<(u32, u32)>, PairForces, Vec<usize>);

/// A [`Case`] of `slots` particles with up to `max_pairs` random candidates and, if `chain`,
/// the chain `(k, k + 1)` among them in contact, so that every slot touches.
fn sorted_case(slots: std::ops::Range<usize>, max_pairs: usize, chain: bool) -> impl Strategy<Value = Case> {
    slots
        .prop_flat_map(move |slots| {
            let pair = (0..slots as u32 - 1).prop_flat_map(move |i| (Just(i), i + 1..slots as u32));
            let forces = contact_forces(120);
            (prop::collection::vec(1e-4f64..1e-2, slots), prop::collection::vec(pair, 0..max_pairs), forces, prop::collection::vec(0..slots, 0..4))
        })
        .prop_map(move |(radius, mut pairs, forces, mut cuts)| {
            let slots = radius.len() as u32;
            if chain {
                pairs.extend((0..slots - 1).map(|k| (k, k + 1)));
            }
            pairs.sort_unstable();
            pairs.dedup();
            let mut f = pair_forces(pairs.len(), &forces);
            if chain {
                for (k, p) in pairs.iter().enumerate() {
                    if p.1 == p.0 + 1 {
                        f.in_contact[k] = true;
                    }
                }
            }
            cuts.push(0);
            cuts.push(radius.len());
            cuts.sort_unstable();
            cuts.dedup();
            (radius, pairs, f, cuts)
        })
}

/// Up to 200 slots and 120 random candidates.
fn case() -> impl Strategy<Value = Case> {
    sorted_case(2..200, 120, false)
}

/// [`case`] with every slot touching: the chain `(k, k + 1)` in contact among the pairs.
fn dense_case() -> impl Strategy<Value = Case> {
    sorted_case(64..200, 60, true)
}

/// The six sum columns over all slots, each range summed by `sum(range start, sums, own)`.
fn columns(n: usize, cuts: &[usize], first: &[u32], mut sum: impl FnMut(usize, ForceSums<'_>, usize)) -> [Vec<f64>; 6] {
    let mut cols = [(); 6].map(|_| vec![f64::NAN; n]);
    let [fx, fy, fz, tx, ty, tz] = &mut cols;
    let mut rest = ForceSums { fx, fy, fz, tx, ty, tz };
    for w in cuts.windows(2) {
        let (range, tail) = rest.split_at(w[1] - w[0]);
        rest = tail;
        let own = first.partition_point(|&i| (i as usize) < w[0]);
        sum(w[0], range, own);
    }
    cols
}

/// The SIMD accumulation of `pairs` over the slot ranges between `cuts` against the
/// reference's, bitwise, on a scratch used before (every line a contact of this list adds to
/// holds stale sums, which a clear bit must hide), which must be left clear after each call.
fn ranges_are_the_reference(radius: &[f64], pairs: &[(u32, u32)], f: &PairForces, cuts: &[usize]) -> Result<(), TestCaseError> {
    let n = radius.len();
    let first: Vec<u32> = pairs.iter().map(|p| p.0).collect();
    let second: Vec<u32> = pairs.iter().map(|p| p.1).collect();
    let expected = columns(n, cuts, &first, |lo, sums, own| {
        let len = sums.fx.len();
        reference::scatter_pairs_range(lo, sums, &radius[lo..lo + len], &first, &second, f, own);
    });
    let mut scratch = SumScratch::default();
    columns(n, &[0, n], &first, |lo, sums, own| {
        simd::scatter_pairs_range(lo, sums, radius, &first, &second, f, own, &mut scratch);
    });
    let mut left_clear = scratch.is_clear();
    let got = columns(n, cuts, &first, |lo, sums, own| {
        let len = sums.fx.len();
        simd::scatter_pairs_range(lo, sums, &radius[lo..lo + len], &first, &second, f, own, &mut scratch);
        left_clear &= scratch.is_clear();
    });
    same_bits(&expected, &got)?;
    prop_assert!(left_clear, "the scratch must be left clear after every call");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn packed_accumulation_is_the_reference_bit_for_bit((radius, pairs, f, cuts) in case()) {
        ranges_are_the_reference(&radius, &pairs, &f, &cuts)?;
    }

    /// Lists where every slot touches (a chain `(k, k + 1)` in contact, with more pairs): the
    /// frontier passes every slot.
    #[test]
    fn packed_accumulation_of_dense_lists_is_the_reference_bit_for_bit((radius, pairs, f, cuts) in dense_case()) {
        ranges_are_the_reference(&radius, &pairs, &f, &cuts)?;
    }

    /// Any list over one range: unsorted, first slots in several runs, pairs of a slot with
    /// itself (the SIMD path holds the sums of the current first slot in registers; a pair
    /// with itself or a later run of the same slot must still see and give the same sums).
    #[test]
    fn packed_accumulation_of_any_list_is_the_reference_bit_for_bit((radius, pairs, f) in any_list()) {
        let n = radius.len();
        let first: Vec<u32> = pairs.iter().map(|p| p.0).collect();
        let second: Vec<u32> = pairs.iter().map(|p| p.1).collect();
        let expected = columns(n, &[0, n], &first, |lo, sums, own| {
            reference::scatter_pairs_range(lo, sums, &radius, &first, &second, &f, own);
        });
        let mut scratch = SumScratch::default();
        let got = columns(n, &[0, n], &first, |lo, sums, own| {
            simd::scatter_pairs_range(lo, sums, &radius, &first, &second, &f, own, &mut scratch);
        });
        same_bits(&expected, &got)?;
        prop_assert!(scratch.is_clear(), "the scratch must be left clear");
    }
}

/// `slots` radii and an unsorted list of any pairs of slots (a slot with itself included),
/// with contact flags and forces.
fn any_list() -> impl Strategy<Value = (Vec<f64>, Vec<(u32, u32)>, PairForces)> {
    (1usize..12).prop_flat_map(|slots| {
        let pair = (0..slots as u32, 0..slots as u32);
        let forces = contact_forces(60);
        (prop::collection::vec(1e-4f64..1e-2, slots), prop::collection::vec(pair, 0..60), forces)
    })
    .prop_map(|(radius, pairs, forces)| {
        let f = pair_forces(pairs.len(), &forces);
        (radius, pairs, f)
    })
}
