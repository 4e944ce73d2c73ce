//! The contact stage's entry point: [`pair_forces_variant`] picks the compiled copy of the
//! contact pass of [`super::kernel`] for a [`Variant`], a sphere and spring layout and the
//! CPU's registers ([`dispatch`]), and [`pair_forces`] runs its two passes.

use super::kernel::{contacts, reject, LawLanes, Pairs, Scheduled, Shared, Sizes, Switch, Switches, TallyLanes};
use super::lanes::Lanes;
use super::spheres::Source;
use super::springs::{SpringStore, SpringsMut};
use super::{Candidates, LaneScratch, PairForcesMut, Spheres, Tally, Variant};
use crate::reference::{LawTable, StageTally};

/// The arguments of a contact-stage call other than its spheres and springs.
struct Stage<'a> {
    candidates: Candidates,
    pair_i: &'a [u32],
    pair_j: &'a [u32],
    laws: &'a LawTable,
    dt: f64,
    scratch: &'a mut LaneScratch,
    out: PairForcesMut<'a>,
}

/// The contact stage of [`crate::reference::pair_forces`] in lanes of `N` on `spheres`,
/// with the terms of `K`: see [`super::pair_forces_variant`]. [`Candidates::Listed`] runs
/// the law on the candidates that pass [`reject`]; [`Candidates::Touching`] on every
/// candidate, in list order: the same operations on each candidate, so the same results
/// (the law's second test decides contact exactly, and writes `in_contact` and a zero
/// spring for a candidate apart as [`reject`] does), with the tally's lanes holding other
/// candidates.
#[inline(always)]
fn pair_forces<const WIDE: bool, const N: usize, V: Lanes<N>, K: Switches, S: Source, T: SpringStore + ?Sized>(spheres: &S, springs: &mut T, stage: Stage) -> StageTally {
    let Stage { candidates, pair_i, pair_j, laws, dt, scratch, mut out } = stage;
    let pairs = Pairs::new(pair_i, pair_j, spheres);
    let len = pair_i.len();
    assert_eq!(springs.len(), len, "pair list and springs differ in length");
    assert_eq!(out.len(), len, "pair list and output columns differ in length");
    assert!(len <= u32::MAX as usize - N, "pair list too long for u32 candidate indices");
    let scheduled = match candidates {
        Candidates::Listed => {
            let maybe = &mut scratch.maybe;
            if maybe.len() < len + N {
                maybe.resize(len + N, 0);
            }
            let count = reject_out_of_line::<WIDE, N, V, S, T>(&pairs, springs, out.in_contact, maybe);
            Scheduled::Listed(&maybe[..count])
        }
        Candidates::Touching => Scheduled::All(len),
    };
    let count = scheduled.len();
    let zero = V::splat(0.0);
    let mut t = TallyLanes { contacts: 0, normal_energy: zero, spring_energy: zero, tangential_damping_loss: zero };
    if count > 0 {
        // Some candidate, hence some particle, exists: slot 0 does.
        let (r0, m0) = spheres.size(0);
        let sh = Shared {
            pairs,
            laws,
            single: K::SINGLE_MATERIAL.then(|| LawLanes::of(|_| &laws.laws[0])),
            sizes: Sizes {
                radius: V::splat(r0),
                mass: V::splat(m0),
                r_star: V::splat(r0 * r0 / (r0 + r0)),
                m_star: V::splat(m0 * m0 / (m0 + m0)),
            },
            dt: V::splat(dt),
        };
        contacts::<N, V, K, S, T>(&sh, springs, scheduled, &mut out, &mut t);
    }
    let sum = |v: V| v.to_array().iter().sum::<f64>();
    StageTally {
        contacts: t.contacts,
        normal_energy: sum(t.normal_energy),
        spring_energy: sum(t.spring_energy),
        tangential_damping_loss: sum(t.tangential_damping_loss),
    }
}

/// [`reject`] out of line, in the copy of the contact pass it is called from (`WIDE`: in
/// [`pair_forces_wide_registers`], with AVX-512 enabled). Inlined into the pass, it changes
/// how the compiler allocates the law's registers, and the eight-lane law ran slower
/// (`pair_stage_compressed/simd_x8_touching_contacts_kernel`), though it does not run there;
/// compiled out of line without AVX-512, each of its eight-lane intrinsics is a call (the pass
/// was much slower with eight lanes).
#[inline(always)]
fn reject_out_of_line<const WIDE: bool, const N: usize, V: Lanes<N>, S: Source, T: SpringStore + ?Sized>(
    pairs: &Pairs<S>,
    springs: &mut T,
    in_contact: &mut [bool],
    maybe: &mut [u32],
) -> usize {
    #[cfg(target_arch = "x86_64")]
    if WIDE {
        // SAFETY: `WIDE` is set only in `pair_forces_wide_registers`, which runs only on a CPU
        // with AVX-512F and AVX-512VL.
        return unsafe { reject_wide_registers::<N, V, S, T>(pairs, springs, in_contact, maybe) };
    }
    reject_narrow_registers::<N, V, S, T>(pairs, springs, in_contact, maybe)
}

/// [`reject`] compiled on its own for the copy of the contact pass without AVX-512 enabled
/// (never called from [`pair_forces_wide_registers`]).
#[inline(never)]
fn reject_narrow_registers<const N: usize, V: Lanes<N>, S: Source, T: SpringStore + ?Sized>(pairs: &Pairs<S>, springs: &mut T, in_contact: &mut [bool], maybe: &mut [u32]) -> usize {
    reject::<N, V, S, T>(pairs, springs, in_contact, maybe)
}

/// [`reject`] compiled on its own with AVX-512F and AVX-512VL enabled.
///
/// # Safety
/// The CPU must have AVX-512F and AVX-512VL (and the OS keep their state).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl")]
#[inline(never)]
unsafe fn reject_wide_registers<const N: usize, V: Lanes<N>, S: Source, T: SpringStore + ?Sized>(pairs: &Pairs<S>, springs: &mut T, in_contact: &mut [bool], maybe: &mut [u32]) -> usize {
    reject::<N, V, S, T>(pairs, springs, in_contact, maybe)
}

/// [`pair_forces`] compiled with AVX-512F and AVX-512VL enabled, for the same operations: the
/// compiler may then keep the pass's vectors in 32 registers (`ymm0`–`ymm31`, with the same
/// 256-bit instructions in their EVEX encoding) instead of 16, which spares stack traffic;
/// the arithmetic is the same IEEE operations, so the results are the same bits.
///
/// # Safety
/// The CPU must have AVX-512F and AVX-512VL (and the OS keep their state).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl")]
unsafe fn pair_forces_wide_registers<const N: usize, V: Lanes<N>, K: Switches, S: Source, T: SpringStore + ?Sized>(spheres: &S, springs: &mut T, stage: Stage) -> StageTally {
    pair_forces::<true, N, V, K, S, T>(spheres, springs, stage)
}

/// [`pair_forces_wide_registers`] where [`super::wide_registers`] says so, else
/// [`pair_forces`].
#[inline(always)]
fn dispatch<const N: usize, V: Lanes<N>, K: Switches, S: Source, T: SpringStore + ?Sized>(spheres: &S, springs: &mut T, stage: Stage) -> StageTally {
    // The conditions on `V`'s constants are decided when `V` is known: a copy a lane type
    // never runs is not compiled for it (`Lanes::WIDE_COPY`, `Lanes::PLAIN_COPY`).
    #[cfg(target_arch = "x86_64")]
    if V::WIDE_COPY {
        if V::PLAIN_COPY {
            if super::wide_registers() {
                // SAFETY: `wide_registers` is true only on a CPU with AVX-512F and AVX-512VL.
                return unsafe { pair_forces_wide_registers::<N, V, K, S, T>(spheres, springs, stage) };
            }
        } else {
            // SAFETY: a lane type with the AVX-512 copy only (`Zmm`) is used only where
            // `wide_registers` found AVX-512F and AVX-512VL (`simd::contact_stage`).
            return unsafe { pair_forces_wide_registers::<N, V, K, S, T>(spheres, springs, stage) };
        }
    }
    if V::PLAIN_COPY {
        pair_forces::<false, N, V, K, S, T>(spheres, springs, stage)
    } else {
        unreachable!("a lane type without the plain copy runs only where AVX-512 is")
    }
}

/// [`pair_forces`] with the switches of `variant` and `tally` on `spheres` with `springs`
/// (monomorphised for each of the eight variants, the three sphere layouts and both spring
/// layouts, with energies; and without, for the particle columns, uniform or not).
#[allow(clippy::too_many_arguments)]
pub(super) fn pair_forces_variant<const N: usize, V: Lanes<N>>(
    variant: Variant,
    candidates: Candidates,
    tally: Tally,
    spheres: Spheres<'_>,
    pair_i: &[u32],
    pair_j: &[u32],
    laws: &LawTable,
    springs: SpringsMut<'_>,
    dt: f64,
    scratch: &mut LaneScratch,
    out: PairForcesMut,
) -> StageTally {
    let stage = Stage { candidates, pair_i, pair_j, laws, dt, scratch, out };
    // Without energies only the particle columns (the `World`'s layout) have their own
    // copies; records run with energies and drop them, which gives the same results (the
    // switch changes no force, lever or spring) and spares 32 more copies of the pass per
    // lane width (8 variants, 2 spring layouts, 2 register sets).
    let energies = tally == Tally::Energies;
    macro_rules! with {
        ($f:literal, $d:literal, $s:literal) => {
            match (spheres, springs) {
                (Spheres::Records(r), SpringsMut::InOrder(sp)) => dispatch::<N, V, Switch<$f, $d, $s, true>, _, _>(r, sp, stage),
                (Spheres::Records(r), SpringsMut::Listed(mut sp)) => dispatch::<N, V, Switch<$f, $d, $s, true>, _, _>(r, &mut sp, stage),
                (Spheres::Columns(p), SpringsMut::InOrder(sp)) if energies => dispatch::<N, V, Switch<$f, $d, $s, true>, _, _>(p, sp, stage),
                (Spheres::Columns(p), SpringsMut::InOrder(sp)) => dispatch::<N, V, Switch<$f, $d, $s, false>, _, _>(p, sp, stage),
                (Spheres::Columns(p), SpringsMut::Listed(mut sp)) if energies => dispatch::<N, V, Switch<$f, $d, $s, true>, _, _>(p, &mut sp, stage),
                (Spheres::Columns(p), SpringsMut::Listed(mut sp)) => dispatch::<N, V, Switch<$f, $d, $s, false>, _, _>(p, &mut sp, stage),
                (Spheres::Uniform(u), SpringsMut::InOrder(sp)) if energies => dispatch::<N, V, Switch<$f, $d, $s, true>, _, _>(&u, sp, stage),
                (Spheres::Uniform(u), SpringsMut::InOrder(sp)) => dispatch::<N, V, Switch<$f, $d, $s, false>, _, _>(&u, sp, stage),
                (Spheres::Uniform(u), SpringsMut::Listed(mut sp)) if energies => dispatch::<N, V, Switch<$f, $d, $s, true>, _, _>(&u, &mut sp, stage),
                (Spheres::Uniform(u), SpringsMut::Listed(mut sp)) => dispatch::<N, V, Switch<$f, $d, $s, false>, _, _>(&u, &mut sp, stage),
            }
        };
    }
    let sums = match (variant.friction, variant.damping, variant.single_material) {
        (true, true, true) => with!(true, true, true),
        (true, true, false) => with!(true, true, false),
        (true, false, true) => with!(true, false, true),
        (true, false, false) => with!(true, false, false),
        (false, true, true) => with!(false, true, true),
        (false, true, false) => with!(false, true, false),
        (false, false, true) => with!(false, false, true),
        (false, false, false) => with!(false, false, false),
    };
    match tally {
        Tally::Energies => sums,
        Tally::Contacts => StageTally { contacts: sums.contacts, ..StageTally::default() },
    }
}

#[cfg(test)]
mod tests {
    /// Every function over lanes (`V: Lanes<N>`) that the contact pass calls is
    /// `#[inline(always)]`, so that it is compiled into [`super::pair_forces_wide_registers`]
    /// with AVX-512 enabled. One that is only `#[inline]` may be compiled on its own, without
    /// the feature, and every AVX-512 intrinsic in it becomes a call: the rejection pass was once
    /// much slower with eight lanes that way. The exceptions: the entry point
    /// `pair_forces_variant`, which selects the copy, and the narrow copy's out-of-line parts
    /// (`…_narrow_registers`, `#[inline(never)]`).
    #[test]
    fn functions_over_lanes_are_inlined_into_the_wide_registers_copy() {
        let sources = [
            ("kernel.rs", include_str!("kernel.rs")),
            ("dispatch.rs", include_str!("dispatch.rs")),
            ("spheres.rs", include_str!("spheres.rs")),
            ("springs.rs", include_str!("springs.rs")),
        ];
        let mut checked = 0;
        for (file, source) in sources {
            let lines: Vec<&str> = source.lines().map(str::trim).collect();
            for (n, line) in lines.iter().enumerate() {
                let Some(at) = line.find("fn ") else { continue };
                let generics = line[at..].split('(').next().unwrap_or("");
                if !generics.contains("Lanes<N>") || line.ends_with(';') || generics.contains("pair_forces_variant") {
                    continue;
                }
                let attributes: Vec<&str> = lines[..n].iter().rev().take_while(|l| l.starts_with("#[") || l.starts_with("///")).copied().collect();
                // The narrow copy's out-of-line parts are never called from the wide copy.
                let narrow = generics.contains("_narrow_registers<") && attributes.contains(&"#[inline(never)]");
                let inlined = narrow || attributes.iter().any(|a| *a == "#[inline(always)]" || a.starts_with("#[target_feature"));
                assert!(inlined, "{file}:{}: `{line}` is over lanes but not #[inline(always)]", n + 1);
                checked += 1;
            }
        }
        assert!(checked >= 10, "found only {checked} functions over lanes: has the signature style changed?");
    }
}
