//! The SIMD contact stage against the scalar reference, and its variants against the general
//! kernel (issue 4, "differential proptests" and item 4).
//!
//! Every SIMD entry point follows the reference's operation sequence exactly (no fused
//! multiply-add; `+ − × ÷ √` are correctly rounded in both), so for every candidate:
//! * `in_contact` is equal;
//! * for a contact, force, lever and updated spring are **bitwise** equal, up to the sign of
//!   zeros (`==` on `f64`), and not NaN;
//! * for a non-contact, the spring is zero (its force columns are unspecified);
//! * the contact count is equal, and each energy sum of the tally differs only by summation
//!   order: both are sums of the same `n` non-negative terms `t_k` (bitwise equal per
//!   contact), and any order of recursive or pairwise summation of `n` terms has
//!   `|ŝ − s| ≤ γ_{n−1} Σ t_k ≤ γ_n s` with `γ_n = n u / (1 − n u)`, `u = 2⁻⁵³` (Higham,
//!   *Accuracy and Stability of Numerical Algorithms*, §4.2). So
//!   `|ŝ_ref − ŝ_simd| ≤ 2 γ_n s ≤ 2 γ_n / (1 − γ_n) · max(ŝ_ref, ŝ_simd)`;
//! * a variant's tally is bitwise equal to the general kernel's of the same width (same lanes,
//!   same order, its left-out terms `±0`).
//!
//! The kernels compared ([`Kernel`]): every variant exact for the law table (the general one
//! always) at 4 and 8 lanes on loaded `Records`, the narrowest one at 4 and 8 lanes on the
//! particle columns (`simd::Spheres::Columns`), the narrowest one at 4 and 8 lanes on the
//! columns with the springs kept in a longer table at every other entry from an offset
//! (`simd::ListedSprings`: the entries between must stay untouched), the same without the
//! rejection pass (`simd::Candidates::Touching`, as the world runs it: its tally's lanes
//! hold other candidates, so it is checked against the reference's by the order bound only),
//! where the particles have one radius and one mass the narrowest one on
//! `simd::UniformSpheres` (radii and masses splatted) with and without the rejection pass and
//! the energy sums, the dispatching `simd::pair_forces`, and the list split into three
//! uneven parts run on three threads over one shared `Records`.
//!
//! Cases:
//! * `random_candidates`: 3000 random lists of lengths 0..40 (every tail length of both lane
//!   widths: about 58 000 candidates in all, 55 % in contact with overlaps from 1e-12 R to
//!   0.3 R, 20 % within a few ulps of touching, 22 % apart, 3 % with coincident centres),
//!   2–3 materials with e in (0, 1] and μ in [0, 1], springs zero, below, at and beyond the
//!   Coulomb limit;
//! * `random_variant_scenes`: 2000 such lists on law tables made for the variants: every
//!   μ = 0, every e = 1, both, and materials with identical constants, in any combination
//!   (each with `γ = −0` or `+0` for e = 1), every exact variant compared, and half of them
//!   with one radius for every particle (`UniformSpheres` where the masses are equal too);
//! * `dense_packing` and `dense_packing_variant_scenes`: 100 velocity-Verlet steps of a
//!   3000-ball packing in a converging flow, on the world's pair list of 16 026 candidates (up
//!   to 15 824 contacts, nearly all springs loaded), each kernel integrated in lockstep with the
//!   reference: every step compared as above, and the particles after it bitwise; for steel,
//!   and for steel with μ = 0, with e = 1, and with both;
//! * `underflowing_contact`: the `k_t = 0` guard; `frictionless_underflowing_tangential_force`:
//!   with μ = 0 a contact whose `|F_t|²` underflows keeps its tangential force and torque;
//!   `scratch_is_reusable`: one scratch for lists of changing length;
//!   `horizon_wake_is_the_reference`: the horizon test's fast path (`horizon::wake_into`,
//!   in AVX2 and AVX-512 registers, travels gathered or loaded lane by lane) against its
//!   scalar form (`horizon::wake_reference`), NaN and ties included, and
//!   `horizon_wake_refuses_a_bad_slot_anywhere`: a slot without a travel refused wherever it is;
//!   `one_pass_half_steps_are_the_column_passes`: the world's one-pass half-steps against
//!   the column passes, bitwise; `variant_choice` and
//!   `inexact_variant_is_refused`: `Variant::for_laws`, `is_exact_for`, the names, and the
//!   refusal of an inexact variant.

use granula::kernels::damping::DampingMode;
use granula::kernels::hertz_mindlin::PairLaw;
use granula::kernels::horizon;
use granula::kernels::integrate::{self, drift, kick, spin_kick};
use granula::kernels::material::sphere_mass;
use granula::kernels::particles::{ParticleInit, Particles};
use granula::kernels::reference::{self, LawTable, PairForces, StageTally};
use granula::kernels::simd::{self, Candidates, LaneScratch, PairForcesMut, Records, SimdScratch, Tally, UniformSpheres, Variant, Width};
use granula::kernels::vec3::{add, dot, norm, scale, sub, Vec3};
use granula::internals::neighbour::Csr;
use granula::internals::packing::{fcc_block, rng, uniform, Rng};
use granula::scene::Material;
use granula::world::pair_law;
use granula::{Scene, World};
use proptest::prelude::*;

/// One way of running the SIMD contact stage.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kernel {
    /// `simd::pair_forces_variant` with this variant, on loaded `Records`.
    Lanes(Variant, Width),
    /// `simd::pair_forces_variant` with this variant, on the particle columns.
    Columns(Variant, Width),
    /// As `Columns`, with candidate `k`'s spring at entry `2k + 1` of a longer table that
    /// starts at list index 3 (`simd::ListedSprings`).
    Listed(Variant, Width),
    /// As `Listed`, without the rejection pass (`simd::Candidates::Touching`): the world's
    /// kernel with the energy ledger.
    Touching(Variant, Width),
    /// With the contact count alone (`simd::Tally::Contacts`): as `Columns` for
    /// `Candidates::Listed`, as `Touching` (the world's kernel without the ledger) for
    /// `Candidates::Touching`. The energy sums must be 0, all else as with energies.
    Contacts(Variant, Width, Candidates),
    /// As `Columns` (for `Candidates::Listed`) or `Touching` (for `Candidates::Touching`,
    /// springs in order) on `simd::UniformSpheres` (particles of one radius and one mass):
    /// radii and masses splatted, with the tally asked for.
    Uniform(Variant, Width, Candidates, Tally),
    /// `simd::pair_forces`, which loads its own records.
    Dispatch,
    /// `simd::pair_forces_with_records` on three uneven parts of the list, one thread each,
    /// all reading one `Records` (so it must be `Sync`).
    Threads,
}

/// Reusable state of every [`Kernel`].
#[derive(Default)]
struct Scratch {
    simd: SimdScratch,
    records: Records,
    lanes: [LaneScratch; 3],
}

/// The eight variants.
fn all_variants() -> impl Iterator<Item = Variant> {
    (0..8u32).map(|b| Variant { friction: b & 1 != 0, damping: b & 2 != 0, single_material: b & 4 != 0 })
}

/// The kernels to compare for `laws` on the particles `p`: those of the module
/// documentation, the general variant first at each width (the `Uniform` ones where `p` has
/// one radius and one mass).
fn kernels_for(laws: &LawTable, p: &Particles) -> Vec<Kernel> {
    let mut k = Vec::new();
    let uniform = UniformSpheres::of(p).is_some();
    for w in [Width::X4, Width::X8] {
        k.push(Kernel::Lanes(Variant::GENERAL, w));
        k.extend(all_variants().filter(|v| *v != Variant::GENERAL && v.is_exact_for(laws)).map(|v| Kernel::Lanes(v, w)));
        k.push(Kernel::Columns(Variant::for_laws(laws), w));
        k.push(Kernel::Listed(Variant::for_laws(laws), w));
        k.push(Kernel::Touching(Variant::for_laws(laws), w));
        for c in [Candidates::Listed, Candidates::Touching] {
            k.push(Kernel::Contacts(Variant::for_laws(laws), w, c));
            if uniform {
                k.extend([Tally::Energies, Tally::Contacts].map(|t| Kernel::Uniform(Variant::for_laws(laws), w, c, t)));
            }
        }
    }
    k.extend([Kernel::Dispatch, Kernel::Threads]);
    k
}

/// Runs `kernel`; `out` is resized to the list.
#[allow(clippy::too_many_arguments)]
fn run(
    kernel: Kernel,
    p: &Particles,
    pair_i: &[u32],
    pair_j: &[u32],
    laws: &LawTable,
    springs: &mut [Vec3],
    dt: f64,
    s: &mut Scratch,
    out: &mut PairForces,
) -> StageTally {
    let len = pair_i.len();
    match kernel {
        Kernel::Dispatch => simd::pair_forces(p, pair_i, pair_j, laws, springs, dt, &mut s.simd, out),
        Kernel::Lanes(v, w) => {
            out.resize(len);
            s.records.load(p);
            simd::pair_forces_variant(v, w, Candidates::Listed, Tally::Energies, &s.records, pair_i, pair_j, laws, springs, dt, &mut s.lanes[0], PairForcesMut::new(out))
        }
        Kernel::Uniform(v, w, c, t) => {
            out.resize(len);
            let uniform = UniformSpheres::of(p).expect("the particles have one radius and one mass");
            simd::pair_forces_variant(v, w, c, t, uniform, pair_i, pair_j, laws, springs, dt, &mut s.lanes[0], PairForcesMut::new(out))
        }
        Kernel::Columns(v, w) | Kernel::Contacts(v, w, Candidates::Listed) => {
            out.resize(len);
            let tally = if matches!(kernel, Kernel::Contacts(..)) { Tally::Contacts } else { Tally::Energies };
            simd::pair_forces_variant(v, w, Candidates::Listed, tally, p, pair_i, pair_j, laws, springs, dt, &mut s.lanes[0], PairForcesMut::new(out))
        }
        Kernel::Listed(v, w) | Kernel::Touching(v, w) | Kernel::Contacts(v, w, Candidates::Touching) => {
            let candidates = if matches!(kernel, Kernel::Listed(..)) { Candidates::Listed } else { Candidates::Touching };
            let tally = if matches!(kernel, Kernel::Contacts(..)) { Tally::Contacts } else { Tally::Energies };
            out.resize(len);
            // Entries between the candidates' hold a value no candidate has.
            let untouched: Vec3 = [f64::NAN, -7.0, f64::INFINITY];
            let mut table = vec![untouched; 2 * len + 1];
            for (k, spring) in springs.iter().enumerate() {
                table[2 * k + 1] = *spring;
            }
            let offset = 3;
            let slots: Vec<u32> = (0..len).map(|k| (2 * k + 1 + offset) as u32).collect();
            let listed = simd::ListedSprings::new(&mut table, &slots, offset);
            let tally = simd::pair_forces_variant(v, w, candidates, tally, p, pair_i, pair_j, laws, listed, dt, &mut s.lanes[0], PairForcesMut::new(out));
            for (k, spring) in springs.iter_mut().enumerate() {
                *spring = table[2 * k + 1];
            }
            for e in (0..table.len()).step_by(2) {
                assert!(table[e].map(f64::to_bits) == untouched.map(f64::to_bits), "{kernel:?}: table entry {e}, no candidate's, was written");
            }
            tally
        }
        Kernel::Threads => {
            out.resize(len);
            s.records.load(p);
            let (a, b) = (len * 2 / 7, len * 3 / 4);
            let (out_a, rest) = PairForcesMut::new(out).split_at(a);
            let (out_b, out_c) = rest.split_at(b - a);
            let (springs_a, rest) = springs.split_at_mut(a);
            let (springs_b, springs_c) = rest.split_at_mut(b - a);
            let records = &s.records;
            let [la, lb, lc] = &mut s.lanes;
            std::thread::scope(|sc| {
                let parts = [(0..a, springs_a, la, out_a), (a..b, springs_b, lb, out_b), (b..len, springs_c, lc, out_c)];
                let handles: Vec<_> = parts
                    .into_iter()
                    .map(|(r, sp, lanes, o)| {
                        sc.spawn(move || {
                            simd::pair_forces_with_records(records, &pair_i[r.clone()], &pair_j[r], laws, sp, dt, lanes, o)
                        })
                    })
                    .collect();
                handles.into_iter().fold(StageTally::default(), |t, h| t.plus(&h.join().unwrap()))
            })
        }
    }
}

/// `γ_n = n u / (1 − n u)`, `u = 2⁻⁵³`.
fn gamma(n: usize) -> f64 {
    let nu = n as f64 * f64::EPSILON / 2.0;
    nu / (1.0 - nu)
}

/// The summation-order bound of the module documentation for sums of `n` non-negative terms.
fn sums_agree(a: f64, b: f64, n: usize) -> bool {
    let g = gamma(n);
    a >= 0.0 && b >= 0.0 && (a - b).abs() <= 2.0 * g / (1.0 - g) * a.max(b)
}

/// The tally's fields as bits.
fn tally_bits(t: &StageTally) -> (usize, [u64; 3]) {
    (t.contacts, [t.normal_energy, t.spring_energy, t.tangential_damping_loss].map(f64::to_bits))
}

/// What the reference gives for one input: tally, updated springs and output.
struct Expected {
    tally: StageTally,
    springs: Vec<Vec3>,
    out: PairForces,
}

impl Expected {
    /// The reference's results for this input.
    fn of(p: &Particles, pair_i: &[u32], pair_j: &[u32], laws: &LawTable, springs: &[Vec3], dt: f64) -> Expected {
        let (mut springs, mut out) = (springs.to_vec(), PairForces::default());
        let tally = reference::pair_forces(p, pair_i, pair_j, laws, &mut springs, dt, &mut out);
        Expected { tally, springs, out }
    }
}

/// Checks what `kernel` gave (`tally`, updated springs `s`, `out`) against the reference's
/// results by the contract of the module documentation; a variant's tally is checked
/// against the general kernel's of its width, which `general` collects (the general kernel
/// comes first in [`kernels_for`]).
fn check(
    kernel: Kernel,
    e: &Expected,
    tally: &StageTally,
    s: &[Vec3],
    out: &PairForces,
    general: &mut Vec<(Width, StageTally)>,
) -> Result<(), String> {
    let len = e.springs.len();
    if out.in_contact.len() != len || out.fx.len() != len || s.len() != len {
        return Err(format!("{kernel:?}: output columns not resized"));
    }
    for (k, sk) in s.iter().enumerate() {
        let c = e.out.in_contact[k];
        if out.in_contact[k] != c {
            return Err(format!("{kernel:?}: candidate {k}: in_contact {} vs reference {c}", out.in_contact[k]));
        }
        if !c {
            if *sk != [0.0; 3] {
                return Err(format!("{kernel:?}: candidate {k} not in contact: spring {sk:?} not zero"));
            }
            continue;
        }
        let simd = [out.fx[k], out.fy[k], out.fz[k], out.cx[k], out.cy[k], out.cz[k], sk[0], sk[1], sk[2]];
        let (o, r) = (&e.out, &e.springs[k]);
        let refv = [o.fx[k], o.fy[k], o.fz[k], o.cx[k], o.cy[k], o.cz[k], r[0], r[1], r[2]];
        if simd.iter().any(|v| v.is_nan()) || simd != refv {
            return Err(format!("{kernel:?}: candidate {k}: force, lever, spring\n  simd {simd:?}\n  ref  {refv:?}"));
        }
    }
    let (n, t) = (e.tally.contacts, &e.tally);
    if let Kernel::Contacts(..) | Kernel::Uniform(.., Tally::Contacts) = kernel {
        return if tally_bits(tally) == tally_bits(&StageTally { contacts: n, ..StageTally::default() }) {
            Ok(())
        } else {
            Err(format!("{kernel:?}: tally {tally:?}, not the reference's {n} contacts with zero energy sums"))
        };
    }
    if tally.contacts != n
        || !sums_agree(tally.normal_energy, t.normal_energy, n)
        || !sums_agree(tally.spring_energy, t.spring_energy, n)
        || !sums_agree(tally.tangential_damping_loss, t.tangential_damping_loss, n)
    {
        return Err(format!("{kernel:?}: tally {tally:?}\n  reference {t:?}"));
    }
    if let Kernel::Lanes(v, w) | Kernel::Columns(v, w) | Kernel::Listed(v, w) | Kernel::Uniform(v, w, Candidates::Listed, Tally::Energies) = kernel {
        if v == Variant::GENERAL && matches!(kernel, Kernel::Lanes(..)) {
            general.retain(|(gw, _)| *gw != w);
            general.push((w, *tally));
        } else {
            let g = general.iter().find(|(gw, _)| *gw == w).expect("the general kernel is checked first").1;
            if tally_bits(tally) != tally_bits(&g) {
                return Err(format!("{kernel:?}: tally {tally:?}\n  general {g:?}"));
            }
        }
    }
    Ok(())
}

/// Runs the reference and each of `kernels` on the same input (each on its own copy of the
/// springs, with stale values in its output) and [`check`]s them. Returns the reference's
/// results.
#[allow(clippy::too_many_arguments)]
fn compare(
    p: &Particles,
    pair_i: &[u32],
    pair_j: &[u32],
    laws: &LawTable,
    springs: &[Vec3],
    dt: f64,
    kernels: &[Kernel],
    scratch: &mut Scratch,
) -> Result<Expected, String> {
    let e = Expected::of(p, pair_i, pair_j, laws, springs, dt);
    // The energies found when asked, from the springs the evaluation left, are the
    // reference's sums: the same terms added in the same (list) order.
    let asked = reference::pair_elastic_energy(p, laws, pair_i.iter().zip(pair_j).zip(&e.springs).map(|((&i, &j), &s)| (i, j, s)));
    if [asked.normal, asked.spring].map(f64::to_bits) != [e.tally.normal_energy, e.tally.spring_energy].map(f64::to_bits) {
        return Err(format!("energies found when asked {asked:?}, reference tally {:?}", e.tally));
    }
    let mut general = Vec::new();
    for &kernel in kernels {
        let mut s = springs.to_vec();
        // Stale values in the output must not matter.
        let mut out = PairForces::default();
        out.resize(pair_i.len());
        out.in_contact.fill(true);
        out.fx.fill(f64::NAN);
        let tally = run(kernel, p, pair_i, pair_j, laws, &mut s, dt, scratch, &mut out);
        check(kernel, &e, &tally, &s, &out, &mut general)?;
    }
    Ok(e)
}

/// A uniformly random unit vector, or (one time in eight) a signed coordinate axis.
fn direction(g: &mut Rng) -> Vec3 {
    if uniform(g) < 0.125 {
        let mut a = [0.0; 3];
        a[(uniform(g) * 3.0) as usize % 3] = if uniform(g) < 0.5 { -1.0 } else { 1.0 };
        return a;
    }
    let z = 2.0 * uniform(g) - 1.0;
    let phi = 2.0 * std::f64::consts::PI * uniform(g);
    let s = (1.0 - z * z).sqrt();
    [s * phi.cos(), s * phi.sin(), z]
}

/// Uniform in `[lo, hi)`.
fn between(g: &mut Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * uniform(g)
}

/// The law table of `mats` (every pair from the smaller e and μ) under `damping`.
fn law_table(mats: &[Material], damping: DampingMode) -> LawTable {
    let m = mats.len();
    let mut scene = Scene::new(1e-8, 1e-6, mats.to_vec());
    scene.damping = damping;
    LawTable { materials: m, laws: (0..m * m).map(|ab| pair_law(&scene, ab / m, ab % m)).collect() }
}

/// 2 or 3 random materials (Y 50–300 GPa, ν 0.1–0.45, ρ 2000–9000 kg/m³, e in (0, 1] with
/// e = 1 one time in five, μ in [0, 1] with μ = 0 one time in five), and their law table
/// (paper damping: the kernel sees only the resulting γ's).
fn materials(g: &mut Rng) -> (Vec<Material>, LawTable) {
    let m = 2 + (uniform(g) < 0.5) as usize;
    let mats: Vec<Material> = (0..m)
        .map(|k| {
            let e = if uniform(g) < 0.2 { 1.0 } else { between(g, 0.01, 1.0) };
            let mu = if uniform(g) < 0.2 { 0.0 } else { uniform(g) };
            Material::new(&format!("m{k}"), between(g, 50e9, 300e9), between(g, 0.1, 0.45), between(g, 2000.0, 9000.0), e, mu)
        })
        .collect();
    let laws = law_table(&mats, DampingMode::Paper);
    (mats, laws)
}

/// 1–3 random materials as in [`materials`], but with every μ = 0 if `frictionless`, every
/// e = 1 if `elastic` (then paper or exact damping at random: `γ = −0` or `+0`; otherwise
/// paper damping), and all with the constants of the first if `identical`.
fn variant_materials(g: &mut Rng, frictionless: bool, elastic: bool, identical: bool) -> (Vec<Material>, LawTable) {
    let m = 1 + (uniform(g) * 3.0) as usize % 3;
    let mut mats: Vec<Material> = (0..m)
        .map(|k| {
            let e = if elastic { 1.0 } else { between(g, 0.01, 1.0) };
            let mu = if frictionless { 0.0 } else { uniform(g) };
            Material::new(&format!("m{k}"), between(g, 50e9, 300e9), between(g, 0.1, 0.45), between(g, 2000.0, 9000.0), e, mu)
        })
        .collect();
    if identical {
        for k in 1..m {
            mats[k] = Material { name: format!("m{k}"), ..mats[0].clone() };
        }
    }
    let damping = if elastic && uniform(g) < 0.5 { DampingMode::Exact } else { DampingMode::Paper };
    let laws = law_table(&mats, damping);
    (mats, laws)
}

/// A random candidate list of `len` pairs over fresh particles (each candidate adds a
/// particle `j`; its `i` is a fresh particle or, one time in four, an earlier one), with
/// random radii (0.5–2 mm), materials, velocities (±10 m/s) and spins (±10⁴ rad/s). Each
/// candidate is, at random:
/// * in contact, overlap `δ = 10^U(−12, log₁₀ 0.3) · R_min`, in any direction;
/// * barely touching or barely apart: `d = (R_i + R_j)(1 + m ε)` for `m` in −4..=4 (the
///   boundary of the cheap rejection test);
/// * apart by up to 10 % of `R_min`;
/// * coincident centres (`d = 0`, not a contact).
///
/// Springs: zero, random below, at (±0.1 %) or beyond (up to 10×) the Coulomb length
/// `μ (4/3 Y*) δ / (8 G*)` (where `|F_t| = μ k_n δ` for a spring alone; with `μ = 0` the
/// length for `μ = 0.5`), in a random direction (not in the tangent plane, so the rotation
/// acts), one time in eight along `n`.
fn candidates(g: &mut Rng, len: usize, mats: &[Material], laws: &LawTable, one_radius: Option<f64>) -> (Particles, Vec<u32>, Vec<u32>, Vec<Vec3>) {
    let radius = |g: &mut Rng| one_radius.unwrap_or_else(|| between(g, 0.5e-3, 2e-3));
    let mut p = Particles::default();
    let add_particle = |g: &mut Rng, p: &mut Particles, x: Vec3, r: f64, material: usize| -> u32 {
        p.push(ParticleInit {
            position: x,
            velocity: [0.0; 3].map(|_| between(g, -10.0, 10.0)),
            angular_velocity: [0.0; 3].map(|_| between(g, -1e4, 1e4)),
            radius: r,
            mass: sphere_mass(r, mats[material].density),
            material: material as u16,
        });
        (p.len() - 1) as u32
    };
    let (mut pair_i, mut pair_j, mut springs) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..len {
        let i = if !p.is_empty() && uniform(g) < 0.25 {
            (uniform(g) * p.len() as f64) as u32 % p.len() as u32
        } else {
            let x = [0.0; 3].map(|_| between(g, -0.05, 0.05));
            let (r, m) = (radius(g), (uniform(g) * mats.len() as f64) as usize % mats.len());
            add_particle(g, &mut p, x, r, m)
        };
        let (ri, mi) = (p.radius[i as usize], p.material[i as usize] as usize);
        let (rj, mj) = (radius(g), (uniform(g) * mats.len() as f64) as usize % mats.len());
        let n = direction(g);
        let sum = ri + rj;
        let kind = uniform(g);
        let d = if kind < 0.55 {
            sum - ri.min(rj) * 10f64.powf(between(g, -12.0, 0.3f64.log10()))
        } else if kind < 0.75 {
            sum * (1.0 + (uniform(g) * 9.0 - 4.0).floor() * f64::EPSILON)
        } else if kind < 0.97 {
            sum + ri.min(rj) * 0.1 * uniform(g)
        } else {
            0.0
        };
        let xj = sub(p.position(i as usize), scale(n, d));
        let j = add_particle(g, &mut p, xj, rj, mj);
        let law = laws.get(mi as u16, mj as u16);
        let mu = if law.friction > 0.0 { law.friction } else { 0.5 };
        let coulomb = mu * (4.0 / 3.0 * law.youngs_modulus) * (sum - d).max(0.0) / (8.0 * law.shear_modulus);
        let along_n = uniform(g) < 0.125;
        let dir = if along_n { n } else { direction(g) };
        let factor = match (uniform(g) * 5.0) as u32 {
            0 => 0.0,
            1 => uniform(g),
            2 => between(g, 0.999, 1.001),
            3 => between(g, 1.0, 10.0),
            _ => between(g, 0.0, 2.0),
        };
        // Candidates of any order: (i, j) or (j, i).
        if uniform(g) < 0.5 {
            pair_i.push(i);
            pair_j.push(j);
            springs.push(scale(dir, factor * coulomb));
        } else {
            pair_i.push(j);
            pair_j.push(i);
            springs.push(scale(dir, -factor * coulomb));
        }
    }
    (p, pair_i, pair_j, springs)
}

/// The time step of a random case: 0, 1 ns, 10 ns or random in 1 ns–1 µs.
fn time_step(g: &mut Rng, kind: u32) -> f64 {
    match kind {
        0 => 0.0,
        1 => 1e-9,
        2 => 1e-8,
        _ => between(g, 1e-9, 1e-6),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    /// Random candidate lists of every length 0..40 (every tail length of 4 and 8 lanes),
    /// mixed materials, contacts and non-contacts, springs at and beyond the Coulomb limit.
    #[test]
    fn random_candidates(len in 0usize..40, seed in any::<u64>(), dt_kind in 0u32..4) {
        let mut g = rng(seed);
        let (mats, laws) = materials(&mut g);
        let (p, pair_i, pair_j, springs) = candidates(&mut g, len, &mats, &laws, None);
        let dt = time_step(&mut g, dt_kind);
        let mut scratch = Scratch::default();
        if let Err(e) = compare(&p, &pair_i, &pair_j, &laws, &springs, dt, &kernels_for(&laws, &p), &mut scratch) {
            return Err(TestCaseError::fail(e));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// Random candidate lists on law tables made for the variants (`kind`: bit 0 every μ = 0,
    /// bit 1 every e = 1, bit 2 identical materials, bit 3 one radius): every exact variant
    /// against the reference and against the general kernel, and on `UniformSpheres` where
    /// the particles have one radius and one mass (bits 2 and 3); the narrowest variant is as
    /// narrow as the table allows.
    #[test]
    fn random_variant_scenes(len in 0usize..40, seed in any::<u64>(), dt_kind in 0u32..4, kind in 0u32..16) {
        let mut g = rng(seed);
        let (frictionless, elastic, identical, one_radius) = (kind & 1 != 0, kind & 2 != 0, kind & 4 != 0, kind & 8 != 0);
        let (mats, laws) = variant_materials(&mut g, frictionless, elastic, identical);
        let v = Variant::for_laws(&laws);
        prop_assert!((!frictionless || !v.friction) && (!elastic || !v.damping) && (!identical || v.single_material), "{v}");
        let radius = one_radius.then(|| between(&mut g, 0.5e-3, 2e-3));
        let (p, pair_i, pair_j, springs) = candidates(&mut g, len, &mats, &laws, radius);
        prop_assert!(UniformSpheres::of(&p).is_some() == (!p.is_empty() && one_radius && (identical || p.material.iter().all(|&m| m == p.material[0]))));
        let dt = time_step(&mut g, dt_kind);
        let mut scratch = Scratch::default();
        if let Err(e) = compare(&p, &pair_i, &pair_j, &laws, &springs, dt, &kernels_for(&laws, &p), &mut scratch) {
            return Err(TestCaseError::fail(e));
        }
    }
}

/// The same scratch serves lists of changing length and content (no stale state).
/// A travel or horizon for [`horizon_wake_is_the_reference`]: mostly small multiples of one
/// unit so that sums tie with horizons, with zeros, large values, infinities and NaN.
fn wake_value(g: &mut Rng, unit: f64) -> f64 {
    match (uniform(g) * 20.0) as u32 {
        0 => 0.0,
        1 => f64::NAN,
        2 => f64::INFINITY,
        3 => horizon::ALWAYS,
        4 => 1e300,
        _ => (uniform(g) * 8.0).floor() * unit,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// The horizon test's fast paths (AVX2 in the pinned build: the travels gathered or
    /// loaded lane by lane, a lane mask and a packing table; with AVX-512 registers where the
    /// CPU has them, eight lanes packed by `vpcompressd`) against its scalar form: the same
    /// woken candidates in the same order with the same slots beside them (the list's), for
    /// lists of every tail length, sorted by first slot or not, slots repeated, sums equal to
    /// horizons, NaN and infinite travels and horizons.
    #[test]
    fn horizon_wake_is_the_reference(len in 0usize..70, slots in 1usize..20, seed in any::<u64>()) {
        let mut g = rng(seed);
        // A unit of few significand bits, so that the f32 horizons and speeds below hold its
        // small multiples exactly and sums still tie with horizons.
        let unit = (1.0 + (uniform(&mut g) * 8.0).floor() / 8.0) * 2f64.powi(-20);
        let travel: Vec<f64> = (0..slots).map(|_| wake_value(&mut g, unit)).collect();
        let slot = |g: &mut Rng| ((uniform(g) * slots as f64) as u32).min(slots as u32 - 1);
        let mut pair_i: Vec<u32> = (0..len).map(|_| slot(&mut g)).collect();
        // Half the lists sorted by first slot, as the world's: their chunks' first slots
        // mostly lie in runs, which the AVX-512 form reads by one load and a permutation.
        if seed % 2 == 0 {
            pair_i.sort_unstable();
        }
        let pair_j: Vec<u32> = (0..len).map(|_| slot(&mut g)).collect();
        let horizons: Vec<f32> = (0..len).map(|_| wake_value(&mut g, 2.0 * unit) as f32).collect();
        // Frame speeds and a time whose drifts `W t` are of the order of the unit too.
        let time = 2f64.powi(-20) * (uniform(&mut g) * 4.0).floor();
        let speeds: Vec<f32> = (0..len).map(|_| wake_value(&mut g, 1.0) as f32).collect();
        let columns = || [(); 3].map(|_| vec![u32::MAX; len]);
        let mut reference = columns();
        let [index, first, second] = &mut reference;
        let expected = horizon::wake_reference(&travel, &pair_i, &pair_j, &horizons, &speeds, time, &mut horizon::Woken { index, first, second });
        for (q, &k) in reference[0][..expected].iter().enumerate() {
            prop_assert_eq!((reference[1][q], reference[2][q]), (pair_i[k as usize], pair_j[k as usize]), "the slots beside woken candidate {}", k);
        }
        for (wide, gathers) in WAKE_FORMS {
            let mut fast = columns();
            let [index, first, second] = &mut fast;
            let count = with_wake_form(wide, gathers, || horizon::wake_into(&travel, &pair_i, &pair_j, &horizons, &speeds, time, &mut horizon::Woken { index, first, second }));
            prop_assert_eq!(count, expected, "AVX-512 {}, hardware gathers {}", wide, gathers);
            for (f, r) in fast.iter().zip(&reference) {
                prop_assert_eq!(&f[..count], &r[..count], "AVX-512 {}, hardware gathers {}", wide, gathers);
            }
        }
    }
}

/// An f64 from any bit pattern, weighted toward the values where the f32 conversion is
/// delicate: near f32's largest finite and smallest subnormal magnitudes, zeros and
/// infinities.
fn conversion_value(bits: u64, pick: u8) -> f64 {
    let x = f64::from_bits(bits);
    match pick % 8 {
        0 => f64::from(f32::MAX) * (1.0 + x.fract().abs() * 1e-6),
        1 => f64::from(f32::from_bits(1)) * (x.fract().abs() * 4.0),
        2 => [0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY][(bits % 4) as usize],
        3 => (bits >> 11) as f64 * 2f64.powi(-53) * 1e-5,
        _ => x,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 20000, ..ProptestConfig::default() })]

    /// The list's f32 horizons and frame speeds (`horizon::stored_horizon`,
    /// `horizon::stored_speed`) are the nearest f32 on the safe side: a stored horizon is
    /// at most the f64 one and the next f32 up exceeds it; a stored speed is at least the
    /// f64 one and the next f32 down is below it (`proofs/horizon_stored.smt2` proves the
    /// first half bit for bit; this checks the code, the second half included). NaN stays
    /// NaN, infinities stay.
    #[test]
    fn stored_horizons_and_speeds_round_the_safe_way(bits in any::<u64>(), pick in any::<u8>()) {
        let x = conversion_value(bits, pick);
        let (h, w) = (horizon::stored_horizon(x), horizon::stored_speed(x));
        if x.is_nan() {
            prop_assert!(h.is_nan() && w.is_nan());
        } else if x.is_infinite() {
            prop_assert!(f64::from(h) == x && f64::from(w) == x, "{x:e} stored as {h:e} and {w:e}");
        } else {
            prop_assert!(f64::from(h) <= x && f64::from(h.next_up()) > x, "{x:e} stored as horizon {h:e}");
            prop_assert!(f64::from(w) >= x && f64::from(w.next_down()) < x, "{x:e} stored as speed {w:e}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 500, ..ProptestConfig::default() })]

    /// The one-pass half-steps of the world (`integrate::kick_drift_travel`,
    /// with and without its pending kick, `integrate::kicks`) give the bits of the column
    /// passes they replace (`kick`, `spin_kick`, `drift`, `horizon::advance_travel`), with and
    /// without gravity, and the largest `|v|²` and `|v − V|²` they return are those of folds
    /// with `f64::max` over the new velocities, a NaN velocity (one case in four) passed over.
    #[test]
    fn one_pass_half_steps_are_the_column_passes(n in 0usize..40, seed in any::<u64>(), gravity in any::<bool>(), nan in 0u8..4) {
        let mut g = rng(seed);
        let mut column = |scale: f64| -> Vec<f64> { (0..n).map(|_| scale * (2.0 * uniform(&mut g) - 1.0)).collect() };
        let (x, mut v, w, f, t) = ([0; 3].map(|_| column(0.05)), [0; 3].map(|_| column(200.0)), [0; 3].map(|_| column(1e4)), [0; 3].map(|_| column(1e3)), [0; 3].map(|_| column(1e-2)));
        if nan == 0 && n > 0 {
            v[1][n / 2] = f64::NAN;
        }
        let list_frame = [12.5, -3.0, 160.0];
        let (inv_mass, inv_inertia, travel) = (column(3e4).iter().map(|m| m.abs()).collect::<Vec<_>>(), column(1e10).iter().map(|i| i.abs()).collect::<Vec<_>>(), column(1e-4).iter().map(|u| u.abs()).collect::<Vec<_>>());
        let grav = if gravity { [0.3, -9.81, 1.5] } else { [0.0; 3] };
        let frames = [0; 3].map(|_| column(200.0));
        let frame = [&frames[0][..], &frames[1], &frames[2]];
        let dt = 1e-8;
        let h = 0.5 * dt;

        let (mut xa, mut va, mut wa, mut ua) = (x.clone(), v.clone(), w.clone(), travel.clone());
        for d in 0..3 {
            kick(&mut va[d], &f[d], &inv_mass, grav[d], h);
            spin_kick(&mut wa[d], &t[d], &inv_inertia, h);
        }
        for d in 0..3 {
            drift(&mut xa[d], &va[d], dt);
        }
        let [ax, ay, az] = &xa;
        let [avx, avy, avz] = &va;
        horizon::advance_travel(&mut ua, ax, ay, az, avx, avy, avz, frame, dt);

        let (mut xb, mut vb, mut wb, mut ub) = (x.clone(), v.clone(), w.clone(), travel.clone());
        {
            let [bx, by, bz] = &mut xb;
            let [bvx, bvy, bvz] = &mut vb;
            let [bwx, bwy, bwz] = &mut wb;
            let (fc, tc) = ([&f[0][..], &f[1], &f[2]], [&t[0][..], &t[1], &t[2]]);
            let maxima = integrate::kick_drift_travel([bx, by, bz], [bvx, bvy, bvz], [bwx, bwy, bwz], fc, tc, &inv_mass, &inv_inertia, &mut ub, grav, frame, list_frame, dt, false);
            prop_assert_eq!(maxima.map(f64::to_bits), speed_maxima(&va, list_frame).map(f64::to_bits));
        }
        let bits = |c: &[f64]| c.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for d in 0..3 {
            prop_assert_eq!(bits(&xa[d]), bits(&xb[d]));
            prop_assert_eq!(bits(&va[d]), bits(&vb[d]));
            prop_assert_eq!(bits(&wa[d]), bits(&wb[d]));
        }
        prop_assert_eq!(bits(&ua), bits(&ub));

        // The pending kick of the step before in the same pass: `kicks`, then the pass above.
        let (mut xe, mut ve, mut we, mut ue) = (x.clone(), v.clone(), w.clone(), travel.clone());
        let (fc, tc) = ([&f[0][..], &f[1], &f[2]], [&t[0][..], &t[1], &t[2]]);
        {
            let [evx, evy, evz] = &mut ve;
            let [ewx, ewy, ewz] = &mut we;
            integrate::kicks([evx, evy, evz], [ewx, ewy, ewz], fc, tc, &inv_mass, &inv_inertia, grav, h);
            let [ex, ey, ez] = &mut xe;
            integrate::kick_drift_travel([ex, ey, ez], [evx, evy, evz], [ewx, ewy, ewz], fc, tc, &inv_mass, &inv_inertia, &mut ue, grav, frame, list_frame, dt, false);
        }
        let (mut xf, mut vf, mut wf, mut uf) = (x.clone(), v.clone(), w.clone(), travel.clone());
        {
            let ([fx_, fy_, fz_], [fvx, fvy, fvz], [fwx, fwy, fwz]) = (&mut xf, &mut vf, &mut wf);
            let maxima = integrate::kick_drift_travel([fx_, fy_, fz_], [fvx, fvy, fvz], [fwx, fwy, fwz], fc, tc, &inv_mass, &inv_inertia, &mut uf, grav, frame, list_frame, dt, true);
            prop_assert_eq!(maxima.map(f64::to_bits), speed_maxima(&ve, list_frame).map(f64::to_bits));
        }
        for d in 0..3 {
            prop_assert_eq!(bits(&xe[d]), bits(&xf[d]));
            prop_assert_eq!(bits(&ve[d]), bits(&vf[d]));
            prop_assert_eq!(bits(&we[d]), bits(&wf[d]));
        }
        prop_assert_eq!(bits(&ue), bits(&uf));

        let (mut vc, mut wc) = (v.clone(), w.clone());
        for d in 0..3 {
            kick(&mut vc[d], &f[d], &inv_mass, grav[d], h);
            spin_kick(&mut wc[d], &t[d], &inv_inertia, h);
        }
        let (mut vd, mut wd) = (v.clone(), w.clone());
        {
            let [dvx, dvy, dvz] = &mut vd;
            let [dwx, dwy, dwz] = &mut wd;
            integrate::kicks([dvx, dvy, dvz], [dwx, dwy, dwz], [&f[0][..], &f[1], &f[2]], [&t[0][..], &t[1], &t[2]], &inv_mass, &inv_inertia, grav, h);
        }
        for d in 0..3 {
            prop_assert_eq!(bits(&vc[d]), bits(&vd[d]));
            prop_assert_eq!(bits(&wc[d]), bits(&wd[d]));
        }
    }
}

/// The largest `|v|²` and `|v − V|²` over velocity columns `v`, folds with `f64::max` from 0.
fn speed_maxima(v: &[Vec<f64>; 3], frame: [f64; 3]) -> [f64; 2] {
    (0..v[0].len()).fold([0.0f64; 2], |[a, b], k| {
        let (dx, dy, dz) = (v[0][k] - frame[0], v[1][k] - frame[1], v[2][k] - frame[2]);
        [a.max(v[0][k] * v[0][k] + v[1][k] * v[1][k] + v[2][k] * v[2][k]), b.max(dx * dx + dy * dy + dz * dz)]
    })
}

/// A list that refers to a slot without a travel is refused (as the scalar form's indexing
/// refuses it), not read out of bounds.
#[test]
#[should_panic(expected = "pair list refers to slot 3 of 3 travels")]
fn horizon_wake_refuses_a_slot_beyond_the_travels() {
    let mut out = horizon::WokenLists::default();
    horizon::wake(&[0.0; 3], &[0, 1, 2, 0, 1, 2, 0, 1], &[1, 2, 0, 1, 2, 0, 1, 3], &[1.0f32; 8], &[0.0f32; 8], 0.0, &mut out);
}

/// Wherever the bad slot is (in a chunk of four or eight, in the tail, a slot that is
/// negative as an i32, no travels at all), the horizon test refuses it with its message, with
/// and without AVX-512 registers.
#[test]
fn horizon_wake_refuses_a_bad_slot_anywhere() {
    let refused = |travels: usize, i: Vec<u32>, j: Vec<u32>| {
        let n = i.len();
        let wake = |(wide, gathers)| {
            with_wake_form(wide, gathers, || std::panic::catch_unwind(|| horizon::wake(&vec![0.0; travels], &i, &j, &vec![1.0f32; n], &vec![0.0f32; n], 0.0, &mut horizon::WokenLists::default())))
                .err()
                .and_then(|e| e.downcast_ref::<String>().cloned())
        };
        let [first, rest @ ..] = WAKE_FORMS.map(wake);
        for other in rest {
            assert_eq!(first, other, "two forms of the test refuse differently");
        }
        first
    };
    let ok: Vec<u32> = (0..19).map(|k| k % 3).collect();
    assert_eq!(refused(3, ok.clone(), ok.clone()), None);
    for (at, slot) in [(0, 3), (2, u32::MAX), (4, 7), (6, 1 << 31), (11, 5), (17, 3)] {
        let mut bad = ok.clone();
        bad[at] = slot;
        for (i, j) in [(bad.clone(), ok.clone()), (ok.clone(), bad.clone())] {
            let message = refused(3, i, j);
            assert_eq!(message.as_deref(), Some(format!("pair list refers to slot {slot} of 3 travels").as_str()), "slot {slot} at {at}");
        }
    }
    assert_eq!(refused(0, vec![0, 2], vec![1, 0]).as_deref(), Some("pair list refers to slot 1 of 0 travels"));
}

#[test]
fn scratch_is_reusable() {
    let mut g = rng(11);
    let mut scratch = Scratch::default();
    for len in [37, 0, 5, 80, 1, 16, 33] {
        let (mats, laws) = materials(&mut g);
        let (p, pair_i, pair_j, springs) = candidates(&mut g, len, &mats, &laws, None);
        compare(&p, &pair_i, &pair_j, &laws, &springs, 1e-8, &kernels_for(&laws, &p), &mut scratch).unwrap();
    }
}

/// A contact whose `k_t = 8 G* √(R* δ)` underflows to zero (subnormal moduli, overlap
/// 1e-12 R): it counts as a contact but carries no force and gets a zero spring, as in the
/// reference.
#[test]
fn underflowing_contact() {
    let law = PairLaw { youngs_modulus: 1e-320, shear_modulus: 1e-320, gamma_n: 0.5, gamma_t: 0.4, friction: 0.3 };
    let laws = LawTable { materials: 1, laws: vec![law] };
    let mut p = Particles::default();
    let r = 1e-3;
    for x in [[0.0, 0.0, 0.0], [2.0 * r - 1e-15, 0.0, 0.0]] {
        p.push(ParticleInit { position: x, velocity: [1.0, 2.0, 3.0], angular_velocity: [0.0; 3], radius: r, mass: 3e-5, material: 0 });
    }
    let springs = vec![[1e-9, 2e-9, 0.0]; 9];
    let (pair_i, pair_j) = (vec![0u32; 9], vec![1u32; 9]);
    let e = compare(&p, &pair_i, &pair_j, &laws, &springs, 1e-8, &kernels_for(&laws, &p), &mut Scratch::default()).unwrap();
    assert_eq!(e.tally.contacts, 9);
    assert!(e.springs.iter().all(|s| *s == [0.0; 3]) && e.out.fx.iter().all(|f| *f == 0.0));
}

/// With μ = 0 the reference's contact slides iff `|F_t|² > 0`. A tangential velocity of
/// 1e-170 m/s gives a trial `F_t` of order 1e-171 N, whose square underflows: the contact
/// sticks and keeps that force, its spring and a torque. The frictionless variants must
/// reproduce it (with and without damping), so they cannot drop torques or springs.
#[test]
fn frictionless_underflowing_tangential_force() {
    for e in [0.5, 1.0] {
        let steel = Material { friction: 0.0, restitution: e, ..Material::steel() };
        let laws = law_table(std::slice::from_ref(&steel), DampingMode::Paper);
        let v = Variant::for_laws(&laws);
        assert!(!v.friction && v.damping == (e < 1.0) && v.single_material, "{v}");
        let r = 1e-3;
        let mut p = Particles::default();
        // d = 2⁻⁹ m exactly, so that n = (1, 0, 0) and v_t = (0, 1e-170, 0) exactly.
        for (x, vel) in [([0.0, 0.0, 0.0], [-1.0, 1e-170, 0.0]), ([-(2f64.powi(-9)), 0.0, 0.0], [0.0; 3])] {
            let mass = sphere_mass(r, steel.density);
            p.push(ParticleInit { position: x, velocity: vel, angular_velocity: [0.0; 3], radius: r, mass, material: 0 });
        }
        let (pair_i, pair_j, springs) = (vec![0u32; 5], vec![1u32; 5], vec![[0.0; 3]; 5]);
        let kernels = kernels_for(&laws, &p);
        assert_eq!(kernels.len(), if e == 1.0 { 2 * 17 + 2 } else { 2 * 13 + 2 });
        let e = compare(&p, &pair_i, &pair_j, &laws, &springs, 1e-8, &kernels, &mut Scratch::default()).unwrap();
        assert_eq!(e.tally.contacts, 5);
        let (f, c, s) = (e.out.fy[0], e.out.cz[0], e.springs[0]);
        assert!(f != 0.0 && f.abs() < 1e-162 && c != 0.0 && s[1] != 0.0, "force {f}, lever {c}, spring {s:?}");
    }
}

/// `Variant::for_laws` picks the narrowest exact variant and names it, and
/// `Variant::is_exact_for` accepts exactly the variants at least as wide.
#[test]
fn variant_choice() {
    let steel = Material::steel();
    let glass = Material::new("glass", 63e9, 0.22, 2500.0, 0.8, 0.2);
    let cases = [
        (vec![steel.clone()], DampingMode::Exact, "single-material"),
        (vec![steel.clone(), glass.clone()], DampingMode::Exact, "general"),
        (vec![Material { friction: 0.0, ..steel.clone() }], DampingMode::Exact, "frictionless+single-material"),
        (vec![Material { restitution: 1.0, ..steel.clone() }, Material { restitution: 1.0, ..glass.clone() }], DampingMode::Paper, "elastic"),
        (
            vec![Material { restitution: 1.0, friction: 0.0, ..steel.clone() }, Material { restitution: 1.0, friction: 0.0, ..glass }],
            DampingMode::Exact,
            "frictionless+elastic",
        ),
        (vec![steel.clone(), Material { name: "steel 2".into(), ..steel.clone() }], DampingMode::Exact, "single-material"),
    ];
    for (mats, damping, name) in cases {
        let laws = law_table(&mats, damping);
        let v = Variant::for_laws(&laws);
        assert_eq!(v.to_string(), name);
        assert!(v.is_exact_for(&laws) && Variant::GENERAL.is_exact_for(&laws));
        for w in all_variants() {
            let narrower = (!w.friction && v.friction) || (!w.damping && v.damping) || (w.single_material && !v.single_material);
            assert_eq!(w.is_exact_for(&laws), !narrower, "{w} for {name}");
        }
    }
}

/// A variant that leaves out a term the laws need (friction, for steel) is refused.
#[test]
#[should_panic(expected = "leaves out terms that these laws need")]
fn inexact_variant_is_refused() {
    let laws = law_table(&[Material::steel()], DampingMode::Exact);
    let frictionless = Variant { friction: false, ..Variant::GENERAL };
    let mut out = PairForces::default();
    let (records, mut lanes) = (Records::default(), LaneScratch::default());
    simd::pair_forces_variant(frictionless, Width::X4, Candidates::Listed, Tally::Energies, &records, &[], &[], &laws, &mut [], 1e-8, &mut lanes, PairForcesMut::new(&mut out));
}

/// A spring table is refused where two candidates would share a spring or one lies outside
/// it (each case its own message).
#[test]
fn listed_springs_refuse_shared_or_outside_slots() {
    // A fresh table of four springs (entries 10..14 of a list from offset 10) per case.
    let refused = |slots: &[u32], offset: usize| {
        let r = std::panic::catch_unwind(|| {
            simd::ListedSprings::new(&mut [[0.0; 3]; 4], slots, offset);
        });
        r.err().and_then(|e| e.downcast_ref::<String>().cloned().or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string())))
    };
    assert_eq!(refused(&[11, 12, 13], 10), None);
    assert_eq!(refused(&[10, 13], 10), None);
    assert!(refused(&[11, 11], 10).is_some_and(|m| m.contains("do not increase strictly")));
    assert!(refused(&[12, 11], 10).is_some_and(|m| m.contains("do not increase strictly")));
    assert!(refused(&[9, 11], 10).is_some_and(|m| m.contains("outside the table")));
    assert!(refused(&[11, 14], 10).is_some_and(|m| m.contains("outside the table")));
}

/// Whether `a` and `b` hold the same bits in every column.
fn same_bits(a: &Particles, b: &Particles) -> bool {
    let cols = |p: &Particles| {
        [
            &p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz, &p.radius,
            &p.mass, &p.inv_mass, &p.inv_inertia,
        ]
        .map(|c| c.iter().map(|x| x.to_bits()).collect::<Vec<u64>>())
    };
    cols(a) == cols(b) && a.material == b.material && a.id == b.id
}

/// Counts of one lockstep run: candidates, and at most how many contacts, loaded springs and
/// sliding contacts a step had.
struct Lockstep {
    candidates: usize,
    contacts: usize,
    loaded: usize,
    sliding: usize,
}

/// A 3000-ball FCC packing of `material` (gap 0.5 %, jitter 0.2 %) in a converging flow
/// (strain rate 1800/s, so neighbours approach at about 5 m/s) with ±2 m/s noise and spins
/// of up to 2·10⁴ rad/s, stepped 600 steps by the world so that contacts exist and slide;
/// then 100 more velocity-Verlet steps on the world's pair list with each kernel of
/// [`kernels_for`] and with the reference in lockstep (each with its own particles and
/// springs, the springs starting from zero), [`check`]ing every step's results against the
/// reference's (on the same state: the states are compared bitwise after every step) and
/// the particles after it bitwise.
fn lockstep(material: Material) -> Lockstep {
    eprintln!("contact stage with AVX-512 registers: {}", simd::wide_registers());
    let r = 1e-3;
    let mut scene = Scene::new(1e-8, 1e-6, vec![material]);
    scene.skin = 1e-4;
    let mu = scene.materials[0].friction;
    let mut g = rng(5);
    let centres = fcc_block(3000, r, 0.005, 0.002, 9);
    let mid = centres.iter().fold([0.0; 3], |a, c| add(a, scale(*c, 1.0 / centres.len() as f64)));
    for c in centres {
        let v = add(scale(sub(mid, c), 1800.0), [0.0; 3].map(|_| between(&mut g, -2.0, 2.0)));
        let id = scene.add_particle(0, r, c, v);
        scene.particles[id].angular_velocity = [0.0; 3].map(|_| between(&mut g, -2e4, 2e4));
    }
    let mut world = World::new(&scene);
    for _ in 0..600 {
        world.step();
    }
    let (first, second) = world.candidate_pairs();
    let (first, second) = (first.to_vec(), second.to_vec());
    let laws = LawTable { materials: 1, laws: vec![pair_law(&scene, 0, 0)] };
    let kernels = kernels_for(&laws, &world.particles);
    assert!(kernels.iter().any(|k| matches!(k, Kernel::Uniform(..))), "the packing's balls have one size");
    let mut csr = Csr::default();
    csr.build(world.particles.len(), &first, &second);
    let dt = scene.dt;
    let h = 0.5 * dt;
    let steps = 100;
    let vmax = (0..world.particles.len()).map(|k| norm(world.particles.velocity(k))).fold(0.0, f64::max);
    // The list stays valid while every ball moves less than half the skin (with margin:
    // contact forces change the speeds a little during the steps).
    assert!(1.2 * vmax * steps as f64 * dt < 0.5 * scene.skin, "the list would go stale: v_max = {vmax} m/s");

    let advance = |p: &mut Particles, stage: &mut dyn FnMut(&mut Particles)| {
        // Velocity Verlet as World::step (no walls, no gravity).
        for (v, f) in [(&mut p.vx, &p.fx), (&mut p.vy, &p.fy), (&mut p.vz, &p.fz)] {
            kick(v, f, &p.inv_mass, 0.0, h);
        }
        for (w, t) in [(&mut p.wx, &p.tx), (&mut p.wy, &p.ty), (&mut p.wz, &p.tz)] {
            spin_kick(w, t, &p.inv_inertia, h);
        }
        for (x, v) in [(&mut p.x, &p.vx), (&mut p.y, &p.vy), (&mut p.z, &p.vz)] {
            drift(x, v, dt);
        }
        stage(p);
        for (v, f) in [(&mut p.vx, &p.fx), (&mut p.vy, &p.fy), (&mut p.vz, &p.fz)] {
            kick(v, f, &p.inv_mass, 0.0, h);
        }
        for (w, t) in [(&mut p.wx, &p.tx), (&mut p.wy, &p.ty), (&mut p.wz, &p.tz)] {
            spin_kick(w, t, &p.inv_inertia, h);
        }
    };
    let mut reference_state = (world.particles.clone(), vec![[0.0; 3]; first.len()]);
    let mut states: Vec<(Particles, Vec<Vec3>)> = kernels.iter().map(|_| reference_state.clone()).collect();
    let mut scratch = Scratch::default();
    let mut counts = Lockstep { candidates: first.len(), contacts: 0, loaded: 0, sliding: 0 };
    let mut out = PairForces::default();
    let mut general = Vec::new();
    for step in 0..steps {
        let (rp, rs) = &mut reference_state;
        let mut expected = None;
        advance(rp, &mut |p| {
            let e = Expected::of(p, &first, &second, &laws, rs, dt);
            reference::accumulate_pairs(p, &csr.offsets, &csr.entries, &e.out);
            rs.copy_from_slice(&e.springs);
            // Sliding contacts: |F_t| = |n × F_t| = |c| at the Coulomb limit μ F_n.
            let o = &e.out;
            let sliding = (0..first.len())
                .filter(|&k| {
                    let (i, j) = (first[k] as usize, second[k] as usize);
                    let r = sub(p.position(i), p.position(j));
                    let n = scale(r, 1.0 / norm(r));
                    let f_n = dot([o.fx[k], o.fy[k], o.fz[k]], n);
                    o.in_contact[k] && f_n > 0.0 && norm([o.cx[k], o.cy[k], o.cz[k]]) >= mu * f_n * (1.0 - 1e-9)
                })
                .count();
            counts.sliding = counts.sliding.max(sliding);
            counts.contacts = counts.contacts.max(e.tally.contacts);
            expected = Some(e);
        });
        let expected = expected.expect("the stage ran");
        counts.loaded = counts.loaded.max(rs.iter().filter(|s| **s != [0.0; 3]).count());
        for (&kernel, (p, s)) in kernels.iter().zip(states.iter_mut()) {
            advance(p, &mut |p| {
                // Stale values in the output must not matter.
                out.in_contact.fill(true);
                out.fx.fill(f64::NAN);
                let tally = run(kernel, p, &first, &second, &laws, s, dt, &mut scratch, &mut out);
                check(kernel, &expected, &tally, s, &out, &mut general).unwrap_or_else(|e| panic!("step {step}: {e}"));
                reference::accumulate_pairs(p, &csr.offsets, &csr.entries, &out);
            });
            assert!(same_bits(p, &reference_state.0), "{kernel:?}: particles differ after step {step}");
        }
    }
    eprintln!(
        "dense packing, {}: {} kernels, {} candidates; at most {} contacts, {} loaded springs, {} sliding",
        Variant::for_laws(&laws),
        kernels.len(),
        counts.candidates,
        counts.contacts,
        counts.loaded,
        counts.sliding
    );
    counts
}

/// [`lockstep`] for steel (μ = 0.3, e = 0.9): most contacts loaded, many sliding.
#[test]
fn dense_packing() {
    let c = with_registers(true, || lockstep(Material::steel()));
    assert!(2 * c.contacts > c.candidates, "too few contacts");
    assert!(2 * c.loaded > c.candidates && 10 * c.sliding > c.contacts, "too few loaded or sliding springs");
}

/// [`dense_packing`] with the contact stage's AVX-512-register copy forbidden
/// (`simd::allow_wide_registers(false)`): where the CPU has AVX-512F and VL,
/// [`dense_packing`] checks that copy against the reference and this test the 16-register
/// form, so both give the reference's bits (elsewhere both run the 16-register form). The
/// lockstep tests run one at a time ([`with_registers`]); other tests of this binary that run
/// meanwhile take the 16-register form too, which by the same claim changes none of their
/// results.
#[test]
fn dense_packing_with_sixteen_registers() {
    let c = with_registers(false, || lockstep(Material::steel()));
    assert!(2 * c.contacts > c.candidates, "too few contacts");
}

/// Serialises the tests that allow or forbid the AVX-512 copies (the lockstep tests and the
/// horizon tests), so that none runs while another has changed the process-wide switch.
static REGISTERS: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// `f` with the AVX-512-register copy allowed or forbidden (`simd::allow_wide_registers`),
/// allowed again after it, under [`REGISTERS`].
fn with_registers<T>(wide: bool, f: impl FnOnce() -> T) -> T {
    let _serial = REGISTERS.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    simd::allow_wide_registers(wide);
    let result = f();
    simd::allow_wide_registers(true);
    result
}

/// The forms of the horizon test's fast path: AVX-512 registers allowed or not, hardware
/// gathers of the travels allowed or not (`horizon::allow_hardware_gathers`). Forbidding
/// them always takes the loads; allowing them takes the gathers except on AMD's CPUs, where
/// both settings take the loads.
const WAKE_FORMS: [(bool, bool); 4] = [(false, false), (false, true), (true, false), (true, true)];

/// `f` with the AVX-512 copies allowed or forbidden and hardware gathers in the horizon test
/// allowed or forbidden, both allowed again after it, under [`REGISTERS`].
fn with_wake_form<T>(wide: bool, gathers: bool, f: impl FnOnce() -> T) -> T {
    with_registers(wide, || {
        horizon::allow_hardware_gathers(gathers);
        let result = f();
        horizon::allow_hardware_gathers(true);
        result
    })
}

/// [`lockstep`] for steel with μ = 0 (damped: the sliding springs hold `−c_t v_t/k_t`), with
/// e = 1, and with both (the springs stay zero).
#[test]
fn dense_packing_variant_scenes() {
    let steel = Material::steel();
    let lockstep = |m: Material| with_registers(true, || lockstep(m));
    let frictionless = lockstep(Material { friction: 0.0, ..steel.clone() });
    assert!(2 * frictionless.contacts > frictionless.candidates && 2 * frictionless.loaded > frictionless.candidates);
    let elastic = lockstep(Material { restitution: 1.0, ..steel.clone() });
    assert!(2 * elastic.loaded > elastic.candidates && 10 * elastic.sliding > elastic.contacts);
    let both = lockstep(Material { friction: 0.0, restitution: 1.0, ..steel });
    assert!(2 * both.contacts > both.candidates && both.loaded == 0);
}
