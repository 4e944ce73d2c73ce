//! The contact stage over lanes of `wide` vectors: the results of
//! [`crate::reference::pair_forces`], bit for bit, for speed.
//!
//! # Contract
//! [`pair_forces`] (the reference's arguments plus reusable scratch), and
//! [`pair_forces_with_records`] and [`pair_forces_variant`] (the particles as loaded
//! [`Records`] or, for the latter, as their own columns: [`Spheres`]; the output as
//! [`PairForcesMut`]) give, for every candidate `k`, the
//! reference's `in_contact[k]`; for a contact its force, lever `c = −n × F_t` and updated
//! spring bitwise equal to the reference's (up to the sign of zeros); for a non-contact a
//! zero spring (its force columns are unspecified, written or not:
//! [`crate::reference::accumulate_pairs`] skips them). The tally has the reference's contact count and its energy sums up to
//! summation order (lane-wise partial sums), or zero energy sums where the caller asked for
//! the count alone ([`Tally::Contacts`]). Every [`Variant`] gives the general kernel's
//! results of the same width, tally included bitwise (see "Variants").
//!
//! The sign of a zero is the one thing not reproduced, and nothing downstream can see it:
//! the accumulation starts every sum at `+0`, and such a sum never becomes `−0`
//! (`x + (−0) = x`, and an exact cancellation rounds to `+0`); no division or square root of
//! the kernel takes a force or spring component as operand, only sums of their squares
//! (`+0` for either zero).
//!
//! # Threads
//! The spheres are shared (`Records`, loaded once per step with [`Records::load`], and
//! `Particles` are `Sync`); each thread then runs [`pair_forces_variant`] on its own contiguous part
//! of the pair list, with its own part of the springs, its own [`LaneScratch`] and its own
//! part of one [`PairForces`] ([`PairForcesMut::split_at`]). Each part's result is what the
//! whole list would give for those candidates (the kernel has no state across candidates
//! besides the tally), and the parts' tallies add up ([`StageTally::plus`]; the energy sums
//! then depend on where the list was split, by summation order only).
//!
//! # Design
//! 1. **Spheres.** The kernel reads either `[x, y, z, R]`, `[v, m]` and `[ω, 0]` of every
//!    particle from 32-byte aligned [`Records`] (four particles' columns are four aligned
//!    loads and a 4×4 transpose) or the same values from the particle columns, lane by lane
//!    ([`Spheres`]). Records cost a loading pass over every particle per step
//!    (`pair_kernel`'s `records_load`); the `World` reads the columns, which measured as
//!    fast or faster over the whole impact even at its densest (docs/design.md, "The pair
//!    stage"; figures in docs/performance.md). The pair list's slots are checked once per call
//!    (`Pairs::new`) so that the spheres are read without a bounds check per lane (an
//!    `unsafe` with its proof beside it). The springs are read and written either in the
//!    candidates' order or where a longer table keeps them ([`SpringsMut`],
//!    [`ListedSprings`]: the `World` lets the kernel update its list's springs in place; the
//!    table's slots are checked once per call, so it too is read without a check per
//!    access).
//! 2. **Rejection pass** over all candidates in lanes, for a neighbour list's candidates
//!    ([`Candidates::Listed`]): the conservative but exact test
//!    `fl(r·r) ≤ fl((R_i + R_j)²)` (positions and radii only; `may_touch` proves it exact) writes
//!    `in_contact = false`, zeroes the springs of the candidates that cannot touch (a chunk's
//!    springs are only written if one is not zero already) and appends the others to a
//!    compacted list (one vector store for a chunk that passes whole). Candidates that nearly
//!    all touch ([`Candidates::Touching`], the `World`'s awake candidates) skip it: the
//!    contact pass decides contact exactly anyway, and the rejection pass would read every
//!    candidate's positions and radii a second time to leave out a few per cent.
//! 3. **Contact pass** over the compacted list (or every candidate) in lanes, in blocks of 16 chunks
//!    and three phases per block (kinematics and normal force, spring rotation and trial
//!    force, Coulomb cap and stores). Per contact the law needs ten correctly rounded square
//!    roots and divisions when sliding (seven when sticking), and they bound it together with the
//!    instruction count (docs/performance.md, "The law alone by packing size"). The phases keep
//!    each chain of dependent ones short, so that the out-of-order core overlaps many chunks (a
//!    whole law per chunk is one chain of six, longer than the reorder buffer covers). Chunks of
//!    consecutive candidates, the usual case in a dense packing, load and store contiguously.
//! 4. **Exactness.** Every lane runs the reference's operation sequence: no fused
//!    multiply-add, `d = √(r·r)`, `n = r (1/d)`, `R_i R_j/(R_i + R_j)`, the rotation with its
//!    `|p|² > 0` select, the cap `|F_t|² > (μ F_n)²` with `F_t (μ F_n/√|F_t|²)`, the spring
//!    reset `(F_t + v_t c_t)(−1/k_t)`, the `k_t > 0` guard. Where the code differs from the
//!    letter of the reference it gives the same bits: `R*`, `m*` are computed once when every
//!    sphere of a chunk has slot 0's radius and mass (same inputs, same operations); the
//!    factors `fl(4/3) Y*` and `8 G*` of `k_n`, `k_t` are computed once per law (the
//!    reference's `4.0 / 3.0 * Y * s` multiplies in that order);
//!    `max(x, 0)` is `vmaxpd`, which like `f64::max` returns 0 for a NaN `x`; the lever's
//!    differences are reversed instead of negated (`b − a = −(a − b)` exactly, rounding being
//!    symmetric; only the sign of a zero can differ). Optional work is skipped per chunk only
//!    where its lanes would be discarded (no spring to rotate, no lane sliding).
//!
//! # Variants
//! The kernel is generic over three compile-time switches of the law (`Switches`), eight
//! monomorphised versions (each also without the tally's energy sums where [`Tally`] says so:
//! a fourth switch that changes no force). [`Variant::for_laws`] picks the narrowest that is exact for a law table;
//! [`pair_forces_variant`] runs any variant that is exact for it ([`Variant::is_exact_for`])
//! and panics otherwise. A variant leaves out a term only where the general kernel's value of
//! it is `±0` for every pair, so its results differ from the general kernel's by zero signs
//! only; the tally is bitwise equal (the same lanes add the same terms in the same order, a
//! left-out term being `±0` added to a sum that starts at `+0`). This holds for inputs on
//! which the general kernel computes no infinity or NaN (`0 · ∞` would be NaN where the
//! variant has 0).
//! * **frictionless** (every `μ = 0`): `μ F_n = ±0`, so a lane slides iff `|F_t|² > 0`, and the
//!   cap factor `±0/√|F_t|²` is `±0`, which makes the capped `F_t` zero: the variant writes
//!   `F_t = 0` without the cap's square root and division, and the reset spring
//!   `(v_t c_t)(−1/k_t)` (`0` without damping, and no division). It still rotates and
//!   advances the spring and computes the trial force and the lever, because with `μ = 0` the
//!   reference still depends on them: (a) whether a lane slides is `|F_t|² > 0` of the trial
//!   force; (b) with damping a sliding spring is not zero but `−c_t v_t/k_t` (the sliding
//!   reset `ξ = −(F_t + c_t v_t)/k_t` of docs/model.md, "Contact law"), which the next step
//!   rotates and the tally counts as spring energy; (c) a contact whose trial `|F_t|²` is 0
//!   does not slide and keeps its trial force and spring: all components of `F_t` below about
//!   `1.5·10⁻¹⁶²` N, whose squares underflow, or an exact cancellation of `k_t ξ` and `c_t v_t` (at
//!   `Δt = 0`). So a μ = 0 scene still has springs and, in case (c), tiny torques: the left-out
//!   term is the cap.
//! * **elastic** (every `γ_n = γ_t = 0`, `e = 1`): `c_n`, `c_t` are not computed (two square
//!   roots per contact), `F_n = max(k_n δ, 0)`, the trial `F_t = ξ (−k_t)`, the reset
//!   `F_t (−1/k_t)`, and no dashpot loss. The general kernel's `c = (±0) √(k m*)` is `±0`
//!   (`γ` is `−0` for `e = 1` in the paper's damping, `−√5 β(1) = −√5 · (+0)`), and adding or
//!   subtracting `c v = ±0` changes no nonzero value.
//! * **single-material** (every law of the table bitwise equal): the law's constants are
//!   splatted once instead of gathered per lane: the same bits. Equal sizes are not a
//!   switch of the law but a property of the spheres: `R*`, `m*` are hoisted per chunk
//!   whenever its spheres all have slot 0's radius and mass (Design, item 4), and on
//!   [`Spheres::Uniform`] ([`UniformSpheres::of`]: every particle has slot 0's radius and
//!   mass, bitwise) the radii and masses are splatted instead of gathered and the chunk's
//!   test is left out: the same values, so the same bits, with two of the eleven gathered
//!   columns of the second spheres and the test spared (docs/design.md, "The pair stage";
//!   measured in docs/performance.md).
//!
//! Correctly rounded square roots and divisions per sliding contact (single material, equal
//! sizes): general 10, frictionless 8, elastic 8, frictionless+elastic 3 while no spring is
//! loaded (the rotation is skipped per chunk, and with `μ = 0` and `e = 1` every sliding
//! spring is reset to zero; 5 otherwise). Instructions per contact (callgrind, 4 lanes, a
//! compressed FCC packing where every candidate slides, rejection pass included): general
//! 201–205; single-material 178, frictionless+single-material 174, elastic+single-material
//! 158, frictionless+elastic+single-material 150. Once the divider no longer bounds the pass,
//! the gathers, the rejection pass and the stores do.
//!
//! # Lane width
//! [`pair_forces`] and [`pair_forces_with_records`] use 4 lanes ([`Width::X4`]). On the
//! x86-64-v3 build (AVX2) an `f64x8` is two registers: more spills (≈ 215 instead of ≈ 183
//! instructions per contact) and slower; where the CPU has AVX-512F and VL
//! ([`wide_registers`]), [`Width::X8`] instead runs on one AVX-512 register per value
//! (`zmm::Zmm`, the same IEEE operations per lane as `wide`'s, so the same bits) in the
//! contact stage's AVX-512 copy. On the first hosts (an x86-64-v4 build, `wide`'s `f64x8` in
//! one register) 8 lanes measured no faster than 4; on an AMD Zen 5 (full-width AVX-512
//! units) the impact runs faster with 8 (docs/performance.md, "Instruction set: AVX2 against
//! AVX-512"), which is why `granula impact` times both on its first steps
//! (`granula::world::fastest_lanes`). Both widths are tested against the reference at every tail
//! length.

mod accumulate;
mod dispatch;
mod kernel;
mod lanes;
mod spheres;
mod springs;
#[cfg(all(target_arch = "x86_64", not(target_feature = "avx512f")))]
mod zmm;

use core::fmt;
use core::sync::atomic::{AtomicBool, Ordering};

use wide::{f64x4, f64x8};

use crate::hertz_mindlin::PairLaw;
use crate::particles::Particles;
use crate::stage::{LawTable, PairForces, StageTally};
use crate::vec3::Vec3;
pub use accumulate::{scatter_pairs, scatter_pairs_range, SumScratch, FRONTIER_SLOTS};
pub use lanes::Quad;
pub use spheres::{Spheres, UniformSpheres};
pub use springs::{ListedSprings, SpringsMut};

/// The particles as the SIMD kernel reads them: one 32-byte aligned record of four `f64`
/// per particle and quantity, `[x, y, z, R]`, `[v_x, v_y, v_z, m]`, `[ω_x, ω_y, ω_z, 0]`, and
/// the material indices. Loaded once per contact stage ([`Records::load`]) and read by any
/// number of [`pair_forces_with_records`] calls, from any number of threads.
#[derive(Clone, Debug, Default)]
pub struct Records {
    pos: Vec<Quad>,
    vel: Vec<Quad>,
    spin: Vec<Quad>,
    material: Vec<u16>,
}

impl Records {
    /// Copies the positions, radii, velocities, masses, angular velocities and materials of
    /// every particle of `p` (nothing is allocated once the records have grown to
    /// `p.len()`). Call it whenever `p` has changed (every step, after the drift), before
    /// the contact stage.
    pub fn load(&mut self, p: &Particles) {
        let n = p.len();
        let (x, y, z, radius) = (&p.x[..n], &p.y[..n], &p.z[..n], &p.radius[..n]);
        let (vx, vy, vz, mass) = (&p.vx[..n], &p.vy[..n], &p.vz[..n], &p.mass[..n]);
        let (wx, wy, wz) = (&p.wx[..n], &p.wy[..n], &p.wz[..n]);
        self.pos.clear();
        self.pos.extend((0..n).map(|k| Quad([x[k], y[k], z[k], radius[k]])));
        self.vel.clear();
        self.vel.extend((0..n).map(|k| Quad([vx[k], vy[k], vz[k], mass[k]])));
        self.spin.clear();
        self.spin.extend((0..n).map(|k| Quad([wx[k], wy[k], wz[k], 0.0])));
        self.material.clear();
        self.material.extend_from_slice(&p.material[..n]);
    }

    /// Number of particles loaded.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether no particle is loaded.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
}

/// Reusable buffers of one [`pair_forces_with_records`] call (one per thread); nothing is
/// allocated once they have grown to the longest pair list seen.
#[derive(Clone, Debug, Default)]
pub struct LaneScratch {
    /// The candidates the law runs on after the rejection test ([`Candidates::Listed`]), in
    /// list order ([`Candidates::Touching`] runs it on every candidate without a list).
    maybe: Vec<u32>,
}

/// Reusable buffers of [`pair_forces`]: its own [`Records`] and [`LaneScratch`].
#[derive(Clone, Debug, Default)]
pub struct SimdScratch {
    records: Records,
    lanes: LaneScratch,
}

/// The columns of a [`PairForces`], or of a contiguous range of its candidates, borrowed for
/// writing: the output of [`pair_forces_with_records`] for one part of a pair list. Every
/// column has the same length.
#[derive(Debug)]
pub struct PairForcesMut<'a> {
    in_contact: &'a mut [bool],
    fx: &'a mut [f64],
    fy: &'a mut [f64],
    fz: &'a mut [f64],
    cx: &'a mut [f64],
    cy: &'a mut [f64],
    cz: &'a mut [f64],
}

impl<'a> PairForcesMut<'a> {
    /// All candidates of `out` (resize it to the pair list first, [`PairForces::resize`]);
    /// panics if its columns differ in length.
    pub fn new(out: &'a mut PairForces) -> Self {
        let PairForces { in_contact, fx, fy, fz, cx, cy, cz } = out;
        PairForcesMut::from_columns(in_contact, fx, fy, fz, cx, cy, cz)
    }

    /// The output columns of a range of candidates, given one by one; panics if they differ
    /// in length.
    pub fn from_columns(
        in_contact: &'a mut [bool],
        fx: &'a mut [f64],
        fy: &'a mut [f64],
        fz: &'a mut [f64],
        cx: &'a mut [f64],
        cy: &'a mut [f64],
        cz: &'a mut [f64],
    ) -> Self {
        let n = in_contact.len();
        assert!([&*fx, &*fy, &*fz, &*cx, &*cy, &*cz].iter().all(|c| c.len() == n), "PairForces columns differ in length");
        PairForcesMut { in_contact, fx, fy, fz, cx, cy, cz }
    }

    /// Number of candidates.
    pub fn len(&self) -> usize {
        self.in_contact.len()
    }

    /// Whether there are no candidates.
    pub fn is_empty(&self) -> bool {
        self.in_contact.is_empty()
    }

    /// The candidates `..mid` and `mid..` (as [`slice::split_at_mut`]); panics if
    /// `mid > self.len()`.
    pub fn split_at(self, mid: usize) -> (PairForcesMut<'a>, PairForcesMut<'a>) {
        let (in_contact, in_contact_b) = self.in_contact.split_at_mut(mid);
        let (fx, fx_b) = self.fx.split_at_mut(mid);
        let (fy, fy_b) = self.fy.split_at_mut(mid);
        let (fz, fz_b) = self.fz.split_at_mut(mid);
        let (cx, cx_b) = self.cx.split_at_mut(mid);
        let (cy, cy_b) = self.cy.split_at_mut(mid);
        let (cz, cz_b) = self.cz.split_at_mut(mid);
        (
            PairForcesMut { in_contact, fx, fy, fz, cx, cy, cz },
            PairForcesMut { in_contact: in_contact_b, fx: fx_b, fy: fy_b, fz: fz_b, cx: cx_b, cy: cy_b, cz: cz_b },
        )
    }
}

/// Which terms of the law a contact kernel evaluates (issue 4, item 4): the general kernel
/// evaluates all of them; a narrower variant leaves out terms that are identically zero for
/// the law table (up to the sign of zeros), so that every variant gives the general kernel's
/// results, bitwise (see the module documentation, "Variants").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Variant {
    /// The Coulomb cap; may be left out if every law has `μ = 0`.
    pub friction: bool,
    /// The normal and tangential dashpots; may be left out if every law has
    /// `γ_n = γ_t = 0` (`e = 1`).
    pub damping: bool,
    /// One law, hoisted out of the loop, for every pair; may be set if every law of the
    /// table is bitwise equal (one material, or several with the same constants).
    pub single_material: bool,
}

impl Variant {
    /// Every term, a law looked up per pair.
    pub const GENERAL: Variant = Variant { friction: true, damping: true, single_material: false };

    /// The narrowest variant that is exact for `laws`.
    pub fn for_laws(laws: &LawTable) -> Variant {
        let all = |f: fn(&PairLaw) -> bool| laws.laws.iter().all(f);
        let first = laws.laws.first();
        Variant {
            friction: !all(|l| l.friction == 0.0),
            damping: !all(|l| l.gamma_n == 0.0 && l.gamma_t == 0.0),
            single_material: first.is_some_and(|a| laws.laws.iter().all(|b| same_bits(a, b))),
        }
    }

    /// Whether every term that `self` leaves out is zero for `laws` (so that `self` gives the
    /// general kernel's results).
    pub fn is_exact_for(&self, laws: &LawTable) -> bool {
        let narrowest = Variant::for_laws(laws);
        (self.friction || !narrowest.friction)
            && (self.damping || !narrowest.damping)
            && (!self.single_material || narrowest.single_material)
    }
}

/// Whether two laws have bitwise equal constants.
fn same_bits(a: &PairLaw, b: &PairLaw) -> bool {
    let bits = |l: &PairLaw| [l.youngs_modulus, l.shear_modulus, l.gamma_n, l.gamma_t, l.friction].map(f64::to_bits);
    bits(a) == bits(b)
}

/// `general`, or the left-out terms and hoisting joined by `+`: `frictionless`, `elastic`,
/// `single-material` (for example `frictionless+elastic+single-material`).
impl fmt::Display for Variant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts = [(!self.friction, "frictionless"), (!self.damping, "elastic"), (self.single_material, "single-material")];
        let mut names = parts.iter().filter(|(on, _)| *on).map(|(_, name)| *name);
        match names.next() {
            None => f.write_str("general"),
            Some(first) => {
                f.write_str(first)?;
                names.try_for_each(|name| write!(f, "+{name}"))
            }
        }
    }
}

/// Lanes per vector of the SIMD kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Width {
    /// `f64x4`: one AVX2 register on x86-64-v3 (the default: see "Lane width").
    X4,
    /// `f64x8`: one AVX-512 register on x86-64-v4, two AVX2 registers on x86-64-v3.
    X8,
}

/// What the candidates of a [`pair_forces_variant`] call are, which decides whether the
/// kernel first leaves out those that cannot touch. Either way every candidate gets the
/// same `in_contact`, spring and (for a contact) force and lever; only the tally's lane sums
/// add the same terms in another order (a candidate's lane is its place among the
/// candidates the law runs on).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Candidates {
    /// A neighbour list's candidates, many of them apart (about half of a Verlet skin list
    /// on a dense packing): a rejection pass that reads only positions and radii leaves out
    /// those that cannot touch, and the law runs on the others, packed into lanes.
    Listed,
    /// Candidates that nearly all touch, such as those a contact horizon wakes
    /// ([`crate::horizon`]): the law runs on every candidate in list order, without the
    /// rejection pass (which would read the positions and radii once more to leave out few).
    Touching,
}

/// What a [`pair_forces_variant`] call sums in its [`StageTally`] besides the forces. The
/// forces, levers, springs and `in_contact` are the same either way.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Tally {
    /// The contact count and the energy sums: normal `Σ 2/5 k_n δ²`, springs `Σ ½ k_t |ξ|²`
    /// and the tangential dashpot's loss (the terms of
    /// [`crate::contact::ContactForce`]).
    Energies,
    /// The contact count only; the energy sums are 0. The sums' products and selects are a
    /// measurable part of the contact pass (`pair_kernel`'s `pair_stage_compressed`;
    /// docs/performance.md, "Kernel variants"): a caller that reads the energies seldom finds them
    /// when it needs them instead ([`crate::reference::pair_elastic_energy`]). Faster for
    /// [`Spheres::Columns`] and [`Spheres::Uniform`] (the `World`'s layouts); [`Records`] compute
    /// the sums and drop them.
    Contacts,
}

/// Whether the contact stage and the horizon test may run their AVX-512 copies (the default).
static WIDE_REGISTERS_ALLOWED: AtomicBool = AtomicBool::new(true);

/// Whether [`pair_forces_variant`] runs its copy compiled with AVX-512F and AVX-512VL enabled,
/// and [`crate::horizon::wake_into`] its eight-lane AVX-512 form: on a CPU that has both
/// (detected at run time, so the default x86-64-v3 build takes them on such a CPU too) unless
/// [`allow_wide_registers`] turned them off. The contact stage's copy performs the same
/// operations with up to 32 vector registers instead of 16 (less stack traffic), and the
/// horizon test the same sums and comparisons eight lanes at a time, so both give the same
/// results; only their speed differs.
#[inline]
pub fn wide_registers() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        WIDE_REGISTERS_ALLOWED.load(Ordering::Relaxed) && std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512vl")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Allows (the default) or forbids the AVX-512 copies of the contact stage and the horizon
/// test for the whole process ([`wide_registers`]): for measuring one against the other and
/// for testing that both give the same results.
pub fn allow_wide_registers(allowed: bool) {
    WIDE_REGISTERS_ALLOWED.store(allowed, Ordering::Relaxed);
}

/// The contact stage of [`crate::reference::pair_forces`] for the candidates
/// `(pair_i[k], pair_j[k])` (scheduled as `candidates` says, summed as `tally` says) on `spheres` (loaded [`Records`] or the [`Particles`] themselves:
/// the same results, see [`Spheres`] for which is faster when), with the terms of `variant`
/// in lanes of `width`: updates candidate `k`'s spring (`springs[k]`, or where a
/// [`ListedSprings`] keeps it: [`SpringsMut`], the same results) and writes candidate `k` to
/// `out` (`springs` and `out` have the list's length; see the module documentation for the
/// results). Panics if the lengths differ, the list refers to a slot not loaded, or `variant`
/// leaves out a term that is not zero for `laws` ([`Variant::is_exact_for`]).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn pair_forces_variant<'a, 'b>(
    variant: Variant,
    width: Width,
    candidates: Candidates,
    tally: Tally,
    spheres: impl Into<Spheres<'a>>,
    pair_i: &[u32],
    pair_j: &[u32],
    laws: &LawTable,
    springs: impl Into<SpringsMut<'b>>,
    dt: f64,
    scratch: &mut LaneScratch,
    out: PairForcesMut<'_>,
) -> StageTally {
    contact_stage(variant, width, candidates, tally, spheres.into(), pair_i, pair_j, laws, springs.into(), dt, scratch, out)
}

/// [`pair_forces_variant`] with its layouts converted: not generic, so that its copies of the
/// contact pass are compiled once, in this crate, and not again in every crate or test that
/// calls it.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn contact_stage(
    variant: Variant,
    width: Width,
    candidates: Candidates,
    tally: Tally,
    spheres: Spheres<'_>,
    pair_i: &[u32],
    pair_j: &[u32],
    laws: &LawTable,
    springs: SpringsMut<'_>,
    dt: f64,
    scratch: &mut LaneScratch,
    out: PairForcesMut<'_>,
) -> StageTally {
    assert!(variant.is_exact_for(laws), "the {variant} kernel leaves out terms that these laws need");
    match width {
        Width::X4 => kernel::pair_forces_variant::<4, f64x4>(variant, candidates, tally, spheres, pair_i, pair_j, laws, springs, dt, scratch, out),
        Width::X8 => {
            // Where `f64x8` is two AVX2 registers (this build) but the CPU has AVX-512, the
            // eight lanes are one AVX-512 register: the same operations (`simd::zmm`).
            #[cfg(all(target_arch = "x86_64", not(target_feature = "avx512f")))]
            if wide_registers() {
                return kernel::pair_forces_variant::<8, zmm::Zmm>(variant, candidates, tally, spheres, pair_i, pair_j, laws, springs, dt, scratch, out);
            }
            kernel::pair_forces_variant::<8, f64x8>(variant, candidates, tally, spheres, pair_i, pair_j, laws, springs, dt, scratch, out)
        }
    }
}

/// [`pair_forces_variant`] with the narrowest exact variant ([`Variant::for_laws`]) in
/// lanes of 4, on a neighbour list's candidates ([`Candidates::Listed`]), with the energy
/// sums ([`Tally::Energies`]).
#[allow(clippy::too_many_arguments)]
pub fn pair_forces_with_records(
    records: &Records,
    pair_i: &[u32],
    pair_j: &[u32],
    laws: &LawTable,
    springs: &mut [Vec3],
    dt: f64,
    scratch: &mut LaneScratch,
    out: PairForcesMut<'_>,
) -> StageTally {
    pair_forces_variant(Variant::for_laws(laws), Width::X4, Candidates::Listed, Tally::Energies, records, pair_i, pair_j, laws, springs, dt, scratch, out)
}

/// The contact stage of [`crate::reference::pair_forces`] (same arguments plus reusable
/// `scratch`, same results: see the module documentation): loads the records of `p` into
/// `scratch`, then [`pair_forces_with_records`] (the narrowest exact variant, 4 lanes).
#[allow(clippy::too_many_arguments)]
pub fn pair_forces(
    p: &Particles,
    pair_i: &[u32],
    pair_j: &[u32],
    laws: &LawTable,
    springs: &mut [Vec3],
    dt: f64,
    scratch: &mut SimdScratch,
    out: &mut PairForces,
) -> StageTally {
    out.resize(pair_i.len());
    scratch.records.load(p);
    pair_forces_with_records(&scratch.records, pair_i, pair_j, laws, springs, dt, &mut scratch.lanes, PairForcesMut::new(out))
}
