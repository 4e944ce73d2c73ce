//! The contact stage over lanes of `wide` vectors: the results of
//! [`crate::reference::pair_forces`], bit for bit, for speed.
//!
//! # Contract
//! [`pair_forces`], [`pair_forces_x4`] and [`pair_forces_x8`] take the reference's arguments
//! plus a reusable [`SimdScratch`] and give, for every candidate `k`, the reference's
//! `in_contact[k]`; for a contact its force, lever `c = −n × F_t` and updated spring
//! bitwise equal to the reference's (up to the sign of zeros); for a non-contact a zero
//! spring (its force columns are not written: [`crate::reference::accumulate_pairs`] skips
//! them). The tally has the reference's contact count and its energy sums up to summation
//! order (lane-wise partial sums).
//!
//! # Design
//! 1. **Records.** Each call copies `[x, y, z, R]`, `[v, m]` and `[ω, 0]` of every particle
//!    into 32-byte aligned records: four particles' columns are then four aligned loads and
//!    a 4×4 transpose. The pair list's slots are checked once (`Pairs::new`) so that the
//!    records are read without a bounds check per lane (the only `unsafe`, with its proof
//!    beside it).
//! 2. **Rejection pass** over all candidates in lanes: the conservative but exact test
//!    `fl(r·r) ≤ fl((R_i + R_j)²)` (positions and radii only; `may_touch` proves it exact) writes
//!    `in_contact = false`, zeroes the springs of the candidates that cannot touch (a chunk's
//!    springs are only written if one is not zero already) and appends the others to a
//!    compacted list (one vector store for a chunk that passes whole).
//! 3. **Contact pass** over the compacted list in lanes, in blocks of 16 chunks
//!    and three phases per block (kinematics and normal force, spring rotation and trial
//!    force, Coulomb cap and stores). Per contact the law needs ten correctly rounded square
//!    roots and divisions when sliding (seven when sticking), and they are the bound: the
//!    divider takes about 3 cycles per `f64` lane for either, in 256- and 512-bit registers
//!    alike. The phases keep each chain of dependent ones short, so that the out-of-order
//!    core overlaps many chunks (a whole law per chunk is one chain of six, longer than the
//!    reorder buffer covers; the phases made the pass about 1.5× faster). Chunks of
//!    consecutive candidates, the usual case in a dense packing, load and store contiguously.
//! 4. **Exactness.** Every lane runs the reference's operation sequence: no fused
//!    multiply-add, `d = √(r·r)`, `n = r (1/d)`, `R_i R_j/(R_i + R_j)`, the rotation with its
//!    `|p|² > 0` select, the cap `|F_t|² > (μ F_n)²` with `F_t (μ F_n/√|F_t|²)`, the spring
//!    reset `(F_t + v_t c_t)(−1/k_t)`, the `k_t > 0` guard. Where the code differs from the
//!    letter of the reference it gives the same bits: `R*`, `m*` are computed once when every
//!    sphere of a chunk has slot 0's radius and mass (same inputs, same operations);
//!    `max(x, 0)` is `vmaxpd`, which like `f64::max` returns 0 for a NaN `x`; the lever's
//!    differences are reversed instead of negated (`b − a = −(a − b)` exactly, rounding being
//!    symmetric; only the sign of a zero can differ). Optional work is skipped per chunk only
//!    where its lanes would be discarded (no spring to rotate, no lane sliding).
//!
//! # Lane width
//! [`pair_forces`] uses 4 lanes. On the x86-64-v3 build (AVX2) an `f64x8` is two registers:
//! more spills (≈ 215 instead of ≈ 183 instructions per contact) and 5–15 % slower. On an
//! x86-64-v4 build (AVX-512, one register) 8 lanes measured no faster than 4 either: the
//! divider, not the instruction count, bounds the contact pass. Both widths are tested
//! against the reference at every tail length.

use core::ops::{Add, BitAnd, Div, Mul, Neg, Not, Sub};

use wide::{f64x4, f64x8};

use crate::hertz_mindlin::PairLaw;
use crate::particles::Particles;
use crate::reference::{LawTable, PairForces, StageTally};
use crate::vec3::Vec3;

/// Four `f64` of one particle, aligned so that one aligned 256-bit load fetches them.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
struct Quad([f64; 4]);

/// Reusable buffers of the SIMD contact stage; nothing is allocated once they have grown to
/// the largest particle count and pair list seen.
#[derive(Clone, Debug, Default)]
pub struct SimdScratch {
    /// `[x, y, z, R]` of each particle.
    pos: Vec<Quad>,
    /// `[v_x, v_y, v_z, m]` of each particle.
    vel: Vec<Quad>,
    /// `[ω_x, ω_y, ω_z, 0]` of each particle.
    spin: Vec<Quad>,
    /// Candidates that pass the rejection test, in list order.
    maybe: Vec<u32>,
}

/// The `wide` operations the kernel needs, for `N` lanes of `f64`.
trait Lanes<const N: usize>:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + BitAnd<Output = Self>
    + Not<Output = Self>
{
    fn splat(x: f64) -> Self;
    fn from_array(a: [f64; N]) -> Self;
    fn to_array(self) -> [f64; N];
    /// The four columns of the records `records[idx[l]]` (a transpose).
    ///
    /// # Safety
    /// Every `idx[l] < records.len()`.
    unsafe fn columns(records: &[Quad], idx: &[u32; N]) -> [Self; 4];
    fn sqrt(self) -> Self;
    /// `self > rhs ? self : rhs` (`vmaxpd`): `rhs` where `self` is NaN, so `f64::max` for a
    /// non-NaN `rhs` (up to the sign of a zero result).
    fn max(self, rhs: Self) -> Self;
    fn eq(self, rhs: Self) -> Self;
    fn gt(self, rhs: Self) -> Self;
    fn le(self, rhs: Self) -> Self;
    /// Lane-wise `self ? t : f` for a mask `self`.
    fn select(self, t: Self, f: Self) -> Self;
    /// Bit `l` set where lane `l` of the mask `self` is true.
    fn bitmask(self) -> u32;
}

macro_rules! lanes_common {
    ($t:ty, $n:literal) => {
        #[inline(always)]
        fn splat(x: f64) -> Self {
            <$t>::splat(x)
        }
        #[inline(always)]
        fn from_array(a: [f64; $n]) -> Self {
            <$t>::new(a)
        }
        #[inline(always)]
        fn to_array(self) -> [f64; $n] {
            <$t>::to_array(self)
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            <$t>::sqrt(self)
        }
        #[inline(always)]
        fn max(self, rhs: Self) -> Self {
            <$t>::fast_max(self, rhs)
        }
        #[inline(always)]
        fn eq(self, rhs: Self) -> Self {
            self.simd_eq(rhs)
        }
        #[inline(always)]
        fn gt(self, rhs: Self) -> Self {
            self.simd_gt(rhs)
        }
        #[inline(always)]
        fn le(self, rhs: Self) -> Self {
            self.simd_le(rhs)
        }
        #[inline(always)]
        fn select(self, t: Self, f: Self) -> Self {
            <$t>::select(self, t, f)
        }
        #[inline(always)]
        fn bitmask(self) -> u32 {
            self.to_bitmask()
        }
    };
}

impl Lanes<4> for f64x4 {
    lanes_common!(f64x4, 4);
    #[inline(always)]
    unsafe fn columns(records: &[Quad], idx: &[u32; 4]) -> [Self; 4] {
        // SAFETY: the caller guarantees `idx[l] < records.len()`.
        let load = |l: usize| f64x4::new(unsafe { records.get_unchecked(idx[l] as usize) }.0);
        f64x4::transpose([load(0), load(1), load(2), load(3)])
    }
}

impl Lanes<8> for f64x8 {
    lanes_common!(f64x8, 8);
    #[inline(always)]
    unsafe fn columns(records: &[Quad], idx: &[u32; 8]) -> [Self; 4] {
        // SAFETY: the caller guarantees `idx[l] < records.len()`.
        let load = |l: usize| f64x4::new(unsafe { records.get_unchecked(idx[l] as usize) }.0);
        let lo = f64x4::transpose([load(0), load(1), load(2), load(3)]);
        let hi = f64x4::transpose([load(4), load(5), load(6), load(7)]);
        let join = |c: usize| {
            let (a, b) = (lo[c].to_array(), hi[c].to_array());
            f64x8::new([a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]])
        };
        [join(0), join(1), join(2), join(3)]
    }
}

/// A pair list whose slots are all below `slots`, checked once when it is built, so that
/// the records of listed particles are read without a bounds check per lane (the checks
/// are a fifth of the instructions of the rejection pass otherwise).
#[derive(Clone, Copy)]
struct Pairs<'a> {
    i: &'a [u32],
    j: &'a [u32],
    /// Every entry of `i` and `j` is below this.
    slots: usize,
}

impl<'a> Pairs<'a> {
    /// The list `(i[k], j[k])`; panics unless both have the same length and every entry is
    /// below `slots` (as the reference would panic on indexing).
    #[inline]
    fn new(i: &'a [u32], j: &'a [u32], slots: usize) -> Self {
        assert_eq!(i.len(), j.len(), "pair list columns differ in length");
        let top = i.iter().chain(j).fold(0u32, |m, &s| m.max(s));
        assert!(i.is_empty() || (top as usize) < slots, "pair list refers to slot {top} of {slots}");
        Pairs { i, j, slots }
    }

    /// The records of the first (`second = false`) or second particle of candidates
    /// `k[l]`, as four columns; panics if `records` has fewer than `slots` entries.
    #[inline(always)]
    fn gather<const N: usize, V: Lanes<N>>(&self, records: &[Quad], second: bool, k: &[u32; N]) -> [V; 4] {
        assert!(records.len() >= self.slots, "fewer particle records than slots");
        let side = if second { self.j } else { self.i };
        let idx: [u32; N] = per_lane(|l| side[k[l] as usize]);
        // SAFETY: every entry of `side` is below `self.slots` (checked in `Pairs::new`, and
        // `i`, `j` are shared borrows, so unchanged since), and `self.slots <= records.len()`.
        unsafe { V::columns(records, &idx) }
    }

    /// [`Self::gather`] for the candidates `c N .. c N + N`.
    #[inline(always)]
    fn gather_chunk<const N: usize, V: Lanes<N>>(&self, records: &[Quad], second: bool, c: usize) -> [V; 4] {
        assert!(records.len() >= self.slots, "fewer particle records than slots");
        let side = if second { self.j } else { self.i };
        let idx: &[u32; N] = side[c * N..c * N + N].try_into().unwrap();
        // SAFETY: as in `gather`.
        unsafe { V::columns(records, idx) }
    }
}

/// `[f(0), f(1), …, f(N − 1)]`, as a loop that always inlines (`core::array::from_fn` and
/// `map` are not always inlined in the hot loops).
#[inline(always)]
fn per_lane<const N: usize, T: Copy + Default>(mut f: impl FnMut(usize) -> T) -> [T; N] {
    let mut a = [T::default(); N];
    for (l, x) in a.iter_mut().enumerate() {
        *x = f(l);
    }
    a
}

/// Fills `out` with the records `it` (one per particle slot).
#[inline]
fn fill(out: &mut Vec<Quad>, it: impl ExactSizeIterator<Item = [f64; 4]>) {
    out.clear();
    out.extend(it.map(Quad));
}

/// Bit `l` set if candidate `k[l]` can touch: `D ≤ fl(S·S)` with `D = fl(r·r)` computed as
/// in [`crate::reference::pair_kinematics`] and `S = fl(R_i + R_j)`.
///
/// The test is conservative, and exact in this sense: the reference's contact
/// `fl(S − fl(√D)) > 0` implies `fl(√D) < S`, hence `√D < S` (rounding is monotone and `S` is
/// a float), hence `D < S²` exactly, hence `D ≤ fl(S²)` (monotone rounding again). The second
/// pass decides exactly.
#[inline(always)]
fn may_touch<const N: usize, V: Lanes<N>>(i: [V; 4], j: [V; 4]) -> u32 {
    let [xi, yi, zi, ri] = i;
    let [xj, yj, zj, rj] = j;
    let (rx, ry, rz) = (xi - xj, yi - yj, zi - zj);
    let s = ri + rj;
    (rx * rx + ry * ry + rz * rz).le(s * s).bitmask()
}

/// Whether every entry of `x` is `±0` (in vectors of four; `x.len()` is a multiple of 4).
#[inline(always)]
fn all_zero(x: &[f64]) -> bool {
    let any = x.chunks_exact(4).fold(f64x4::splat(0.0), |a, c| a | f64x4::from(c));
    any.simd_ne(f64x4::splat(0.0)).to_bitmask() == 0
}

/// Rejection pass over the candidates `k`: `in_contact[k] = false` for all, `springs[k] = 0` for
/// every candidate that cannot touch ([`may_touch`]; the springs of a chunk are written only
/// if one is not zero already, which spares the memory traffic of rewriting the zero
/// springs of a sparse packing), and the indices of the others appended to `maybe` in list
/// order (`maybe` needs room for `pairs.len() + N` entries); returns their number.
#[inline]
fn reject<const N: usize, V: Lanes<N>>(
    pairs: &Pairs,
    pos: &[Quad],
    springs: &mut [Vec3],
    in_contact: &mut [bool],
    maybe: &mut [u32],
) -> usize {
    let len = pairs.i.len();
    let full = len - len % N;
    let all = (1u32 << N) - 1;
    let mut count = 0;
    let chunks = springs[..full].chunks_exact_mut(N).zip(in_contact[..full].chunks_exact_mut(N));
    for (c, (sp, ic)) in chunks.enumerate() {
        let k0 = (c * N) as u32;
        let k: [u32; N] = per_lane(|l| k0 + l as u32);
        let mask = may_touch::<N, V>(pairs.gather_chunk(pos, false, c), pairs.gather_chunk(pos, true, c));
        ic.fill(false);
        if mask == all {
            maybe[count..count + N].copy_from_slice(&k);
            count += N;
        } else if mask == 0 {
            if !all_zero(sp.as_flattened()) {
                sp.fill([0.0; 3]);
            }
        } else {
            // Branch-free: a random mix of lanes would mispredict per lane.
            for (l, s) in sp.iter_mut().enumerate() {
                let bit = mask >> l & 1;
                maybe[count] = k[l];
                count += bit as usize;
                let keep = 0u64.wrapping_sub(u64::from(bit));
                *s = s.map(|x| f64::from_bits(x.to_bits() & keep));
            }
        }
    }
    if full < len {
        // The tail: lanes past the end repeat the last candidate (in bounds, never stored).
        let k: [u32; N] = per_lane(|l| (full + l).min(len - 1) as u32);
        let mask = may_touch::<N, V>(pairs.gather(pos, false, &k), pairs.gather(pos, true, &k));
        for (l, k) in (full..len).enumerate() {
            in_contact[k] = false;
            maybe[count] = k as u32;
            if mask >> l & 1 == 0 {
                springs[k] = [0.0; 3];
            } else {
                count += 1;
            }
        }
    }
    count
}

/// Pair constants in lanes.
#[derive(Clone, Copy)]
struct LawLanes<V> {
    youngs_modulus: V,
    shear_modulus: V,
    gamma_n: V,
    gamma_t: V,
    friction: V,
}

impl<V> LawLanes<V> {
    /// The fields of `law(l)` in lane `l`.
    #[inline(always)]
    fn of<'a, const N: usize>(law: impl Fn(usize) -> &'a PairLaw) -> Self
    where
        V: Lanes<N>,
    {
        let col = |f: fn(&PairLaw) -> f64| V::from_array(per_lane(|l| f(law(l))));
        LawLanes {
            youngs_modulus: col(|l| l.youngs_modulus),
            shear_modulus: col(|l| l.shear_modulus),
            gamma_n: col(|l| l.gamma_n),
            gamma_t: col(|l| l.gamma_t),
            friction: col(|l| l.friction),
        }
    }
}

/// Chunks of `N` candidates per block of the contact pass. It runs in three phases over a
/// block (kinematics and normal force; spring rotation and trial force; Coulomb cap and
/// stores), keeping the intermediates of a block in L1 (≈ 600 B per chunk of 4), so that
/// each phase has a short chain of dependent square roots and divisions and many
/// independent chunks for the out-of-order core to overlap.
const BLOCK_CHUNKS: usize = 16;

/// One chunk of the contact pass: its candidates and where its lanes go.
#[derive(Clone, Copy)]
struct Chunk<const N: usize> {
    /// Candidate of each lane; lanes from `valid` on repeat the last candidate (in bounds,
    /// never stored).
    k: [u32; N],
    /// Lanes that hold candidates.
    valid: usize,
    /// Whether the candidates are `k[0], k[0] + 1, …`: contiguous loads and stores.
    run: bool,
}

/// Kinematics and normal force of a chunk (phase 1 of the contact pass).
#[derive(Clone, Copy)]
struct Normal<V> {
    /// Unit normal `n`.
    n: [V; 3],
    /// Tangential velocity `v_t`.
    v_t: [V; 3],
    /// Normal force `F_n`.
    f_n: V,
    /// `k_t`, `c_t`.
    k_t: V,
    c_t: V,
    /// `μ F_n`.
    limit: V,
    /// Lanes in contact with `k_t > 0` (mask).
    live: V,
}

/// Rotated and advanced spring and trial tangential force of a chunk (phase 2).
#[derive(Clone, Copy)]
struct Trial<V> {
    /// Trial `F_t = trial (−k_t) − v_t c_t`.
    f_t: [V; 3],
    /// The rotated spring advanced by `v_t Δt`.
    xi: [V; 3],
    /// `|F_t|²`.
    f_t_len2: V,
    /// Live lanes beyond the Coulomb limit (mask).
    sliding: V,
}

/// Radius and mass of slot 0 with its effective values against itself: lanes whose both
/// spheres have exactly these get `R*`, `m*` without the two divisions (the same bits).
#[derive(Clone, Copy)]
struct Sizes<V> {
    radius: V,
    mass: V,
    r_star: V,
    m_star: V,
}

/// Sums of the energy terms, lane by lane, and the contact count.
struct TallyLanes<V> {
    contacts: usize,
    normal_energy: V,
    spring_energy: V,
    tangential_damping_loss: V,
}

/// Read-only inputs of the contact pass.
struct Shared<'a, V> {
    pos: &'a [Quad],
    vel: &'a [Quad],
    spin: &'a [Quad],
    material: &'a [u16],
    pairs: Pairs<'a>,
    laws: &'a LawTable,
    /// The law of every pair, if there is one material.
    single: Option<LawLanes<V>>,
    sizes: Sizes<V>,
    dt: V,
}

/// Phase 1 of [`contacts`]: the kinematics of [`crate::reference::pair_kinematics`] and the
/// normal part of [`crate::hertz_mindlin::hertz_mindlin`] in lanes, with the reference's
/// operation sequence. Per lane, with `r = x_i − x_j`, `d = √(r·r)`, `δ = (R_i + R_j) − d`,
/// contact iff `δ > 0 ∧ d > 0`:
/// `n = r (1/d)`, `v_rel = (v_i − v_j) − (R_i ω_i + R_j ω_j) × n`, `R* = R_i R_j/(R_i + R_j)`,
/// `m* = m_i m_j/(m_i + m_j)`; `s = √(R* δ)`, `k_n = (4/3 Y*) s`, `k_t = (8 G*) s`,
/// `c_n = γ_n √(k_n m*)`, `c_t = γ_t √(k_t m*)`, `v_n = v_rel·n`,
/// `F_n = max(k_n δ − c_n v_n, 0)`, `v_t = v_rel − n v_n`. Adds the contacts and the normal
/// energy `((0.4 k_n) δ) δ` of the lanes in `lanes` to `tally`; returns the touching lanes
/// as bits.
#[inline(always)]
fn normal_phase<const N: usize, V: Lanes<N>>(
    sh: &Shared<V>,
    c: &Chunk<N>,
    lanes: V,
    tally: &mut TallyLanes<V>,
) -> (Normal<V>, u32) {
    let zero = V::splat(0.0);
    let pairs = &sh.pairs;
    let law = match sh.single {
        Some(law) => law,
        None => LawLanes::of(|l| {
            let k = c.k[l] as usize;
            sh.laws.get(sh.material[pairs.i[k] as usize], sh.material[pairs.j[k] as usize])
        }),
    };
    let [xi, yi, zi, ri] = pairs.gather::<N, V>(sh.pos, false, &c.k);
    let [xj, yj, zj, rj] = pairs.gather::<N, V>(sh.pos, true, &c.k);
    let [vxi, vyi, vzi, mi] = pairs.gather::<N, V>(sh.vel, false, &c.k);
    let [vxj, vyj, vzj, mj] = pairs.gather::<N, V>(sh.vel, true, &c.k);
    let [wxi, wyi, wzi, _] = pairs.gather::<N, V>(sh.spin, false, &c.k);
    let [wxj, wyj, wzj, _] = pairs.gather::<N, V>(sh.spin, true, &c.k);

    let (rx, ry, rz) = (xi - xj, yi - yj, zi - zj);
    let d = (rx * rx + ry * ry + rz * rz).sqrt();
    let overlap = ri + rj - d;
    let touching = overlap.gt(zero) & d.gt(zero);
    let inv_d = V::splat(1.0) / d;
    let (nx, ny, nz) = (rx * inv_d, ry * inv_d, rz * inv_d);
    let (sx, sy, sz) = (ri * wxi + rj * wxj, ri * wyi + rj * wyj, ri * wzi + rj * wzj);
    let vrx = (vxi - vxj) - (sy * nz - sz * ny);
    let vry = (vyi - vyj) - (sz * nx - sx * nz);
    let vrz = (vzi - vzj) - (sx * ny - sy * nx);
    let z = &sh.sizes;
    let same = ri.eq(z.radius) & rj.eq(z.radius) & mi.eq(z.mass) & mj.eq(z.mass);
    let (radius, mass) = if same.bitmask() == (1 << N) - 1 {
        (z.r_star, z.m_star)
    } else {
        (ri * rj / (ri + rj), mi * mj / (mi + mj))
    };

    let s = (radius * overlap).sqrt();
    let k_n = V::splat(4.0 / 3.0) * law.youngs_modulus * s;
    let k_t = V::splat(8.0) * law.shear_modulus * s;
    let live = touching & k_t.gt(zero);
    let c_n = law.gamma_n * (k_n * mass).sqrt();
    let c_t = law.gamma_t * (k_t * mass).sqrt();
    let v_n = vrx * nx + vry * ny + vrz * nz;
    let f_n = (k_n * overlap - c_n * v_n).max(zero);
    let touching_bits = (touching & lanes).bitmask();
    tally.contacts += touching_bits.count_ones() as usize;
    tally.normal_energy = tally.normal_energy + (live & lanes).select(V::splat(0.4) * k_n * overlap * overlap, zero);
    let normal = Normal {
        n: [nx, ny, nz],
        v_t: [vrx - nx * v_n, vry - ny * v_n, vrz - nz * v_n],
        f_n,
        k_t,
        c_t,
        limit: law.friction * f_n,
        live,
    };
    (normal, touching.bitmask())
}

/// Phase 2 of [`contacts`]: the spring `ξ` rotated into the tangent plane keeping its
/// length, `p = ξ − n (ξ·n)`, `ξ' = p √(|ξ|²/|p|²)` if `|p|² > 0` else `0` (the square root
/// and division skipped when no lane needs them), advanced, `trial = ξ' + v_t Δt`, and the
/// trial force `F_t = trial (−k_t) − v_t c_t`, sliding where `|F_t|² > (μ F_n)²`.
#[inline(always)]
fn trial_phase<const N: usize, V: Lanes<N>>(a: &Normal<V>, spring: [Vec3; N], dt: V) -> Trial<V> {
    let zero = V::splat(0.0);
    let [nx, ny, nz] = a.n;
    let [vtx, vty, vtz] = a.v_t;
    let column = |c: usize| V::from_array(per_lane(|l| spring[l][c]));
    let (ox, oy, oz) = (column(0), column(1), column(2));
    let old_len2 = ox * ox + oy * oy + oz * oz;
    let on = ox * nx + oy * ny + oz * nz;
    let (px, py, pz) = (ox - nx * on, oy - ny * on, oz - nz * on);
    let projected_len2 = px * px + py * py + pz * pz;
    let rotate = projected_len2.gt(zero);
    let (qx, qy, qz) = if rotate.bitmask() != 0 {
        let f = (old_len2 / projected_len2).sqrt();
        (rotate.select(px * f, zero), rotate.select(py * f, zero), rotate.select(pz * f, zero))
    } else {
        (zero, zero, zero)
    };
    let (tx, ty, tz) = (qx + vtx * dt, qy + vty * dt, qz + vtz * dt);
    let neg_kt = -a.k_t;
    let f_t = [tx * neg_kt - vtx * a.c_t, ty * neg_kt - vty * a.c_t, tz * neg_kt - vtz * a.c_t];
    let f_t_len2 = f_t[0] * f_t[0] + f_t[1] * f_t[1] + f_t[2] * f_t[2];
    Trial { f_t, xi: [tx, ty, tz], f_t_len2, sliding: f_t_len2.gt(a.limit * a.limit) & a.live }
}

/// What a chunk writes: force, lever and spring, zero where not live.
struct ChunkOut<V> {
    force: [V; 3],
    lever: [V; 3],
    spring: [V; 3],
}

/// Phase 3 of [`contacts`]: the Coulomb cap where sliding, `F_t ← F_t (μ F_n/√|F_t|²)`,
/// `ξ ← (F_t + v_t c_t)(−1/k_t)` (skipped when no lane slides); force `n F_n + F_t`, lever
/// `c = −(n × F_t)`, computed as `n × F_t` with each difference reversed (`b − a = −(a − b)`
/// exactly, up to the sign of zero); adds the spring energy `(0.5 k_t) |ξ|²` and, where sticking, the dashpot
/// loss `(c_t |v_t|²) Δt` of the lanes in `lanes` to `tally`. Where `k_t ≤ 0` (`R* δ`
/// underflowed) force, lever and spring are zero, as in the reference.
#[inline(always)]
fn cap_phase<const N: usize, V: Lanes<N>>(a: &Normal<V>, t: &Trial<V>, dt: V, lanes: V, tally: &mut TallyLanes<V>) -> ChunkOut<V> {
    let zero = V::splat(0.0);
    let [nx, ny, nz] = a.n;
    let [vtx, vty, vtz] = a.v_t;
    let [mut ftx, mut fty, mut ftz] = t.f_t;
    let [mut xx, mut xy, mut xz] = t.xi;
    let sliding = t.sliding;
    if sliding.bitmask() != 0 {
        let f = a.limit / t.f_t_len2.sqrt();
        let (gx, gy, gz) = (ftx * f, fty * f, ftz * f);
        let inv = V::splat(-1.0) / a.k_t;
        xx = sliding.select((gx + vtx * a.c_t) * inv, xx);
        xy = sliding.select((gy + vty * a.c_t) * inv, xy);
        xz = sliding.select((gz + vtz * a.c_t) * inv, xz);
        ftx = sliding.select(gx, ftx);
        fty = sliding.select(gy, fty);
        ftz = sliding.select(gz, ftz);
    }
    let live = a.live;
    let counted = live & lanes;
    tally.spring_energy = tally.spring_energy + counted.select(V::splat(0.5) * a.k_t * (xx * xx + xy * xy + xz * xz), zero);
    let loss = a.c_t * (vtx * vtx + vty * vty + vtz * vtz) * dt;
    tally.tangential_damping_loss = tally.tangential_damping_loss + (counted & !sliding).select(loss, zero);
    let live_or_zero = |v: V| live.select(v, zero);
    ChunkOut {
        force: [live_or_zero(nx * a.f_n + ftx), live_or_zero(ny * a.f_n + fty), live_or_zero(nz * a.f_n + ftz)],
        lever: [
            live_or_zero(nz * fty - ny * ftz),
            live_or_zero(nx * ftz - nz * ftx),
            live_or_zero(ny * ftx - nx * fty),
        ],
        spring: [live_or_zero(xx), live_or_zero(xy), live_or_zero(xz)],
    }
}

/// Contact pass: the full law for the candidates `maybe` (strictly increasing) in lanes of
/// `N`, block by block in three phases ([`normal_phase`], [`trial_phase`], [`cap_phase`]);
/// writes `in_contact`, force, lever and spring of each and adds to `tally`. With the
/// reference's operation sequence (no fused multiply-add; correctly rounded `√` and `/`)
/// every contact's force, lever and spring have the reference's bits (up to the sign of
/// zeros). Chunks of consecutive candidates (the usual case in a dense packing) are read
/// and written with contiguous accesses, any other chunk lane by lane.
#[inline]
fn contacts<const N: usize, V: Lanes<N>>(
    sh: &Shared<V>,
    springs: &mut [Vec3],
    maybe: &[u32],
    out: &mut PairForces,
    tally: &mut TallyLanes<V>,
) {
    let len = springs.len();
    let (in_contact, fx, fy, fz) = (&mut out.in_contact[..len], &mut out.fx[..len], &mut out.fy[..len], &mut out.fz[..len]);
    let (cx, cy, cz) = (&mut out.cx[..len], &mut out.cy[..len], &mut out.cz[..len]);
    let zero = V::splat(0.0);
    let all = zero.le(zero);
    let lane_index = V::from_array(per_lane(|l| l as f64));
    let blank_normal = Normal { n: [zero; 3], v_t: [zero; 3], f_n: zero, k_t: zero, c_t: zero, limit: zero, live: zero };
    let mut normals = [blank_normal; BLOCK_CHUNKS];
    let mut trials = [Trial { f_t: [zero; 3], xi: [zero; 3], f_t_len2: zero, sliding: zero }; BLOCK_CHUNKS];
    let mut touching = [0u32; BLOCK_CHUNKS];
    let mut chunks = [Chunk { k: [0u32; N], valid: 0, run: false }; BLOCK_CHUNKS];
    for block in maybe.chunks(N * BLOCK_CHUNKS) {
        let nc = block.len().div_ceil(N);
        for (c, k) in chunks[..nc].iter_mut().zip(block.chunks(N)) {
            let valid = k.len();
            c.k = per_lane(|l| k[l.min(valid - 1)]);
            c.valid = valid;
            c.run = valid == N && (c.k[N - 1] - c.k[0]) as usize == N - 1;
        }
        let lanes = |c: &Chunk<N>| if c.valid == N { all } else { V::splat(c.valid as f64).gt(lane_index) };
        for ((c, a), t) in chunks[..nc].iter().zip(&mut normals[..nc]).zip(&mut touching[..nc]) {
            (*a, *t) = normal_phase(sh, c, lanes(c), tally);
        }
        for ((c, a), t) in chunks[..nc].iter().zip(&normals[..nc]).zip(&mut trials[..nc]) {
            let spring = if c.run {
                let k0 = c.k[0] as usize;
                let run: &[Vec3; N] = springs[k0..k0 + N].try_into().unwrap();
                *run
            } else {
                per_lane(|l| springs[c.k[l] as usize])
            };
            *t = trial_phase(a, spring, sh.dt);
        }
        for (((c, a), t), &bits) in chunks[..nc].iter().zip(&normals[..nc]).zip(&trials[..nc]).zip(&touching[..nc]) {
            let o = cap_phase(a, t, sh.dt, lanes(c), tally);
            let [f0, f1, f2] = o.force;
            let [l0, l1, l2] = o.lever;
            let cols = [f0.to_array(), f1.to_array(), f2.to_array(), l0.to_array(), l1.to_array(), l2.to_array()];
            let (s0, s1, s2) = (o.spring[0].to_array(), o.spring[1].to_array(), o.spring[2].to_array());
            if c.run {
                let run = c.k[0] as usize..c.k[0] as usize + N;
                for (l, v) in in_contact[run.clone()].iter_mut().enumerate() {
                    *v = bits >> l & 1 != 0;
                }
                for (col, v) in [&mut *fx, &mut *fy, &mut *fz, &mut *cx, &mut *cy, &mut *cz].into_iter().zip(&cols) {
                    col[run.clone()].copy_from_slice(v);
                }
                for (l, s) in springs[run].iter_mut().enumerate() {
                    *s = [s0[l], s1[l], s2[l]];
                }
            } else {
                for (l, &k) in c.k.iter().enumerate().take(c.valid) {
                    let k = k as usize;
                    in_contact[k] = bits >> l & 1 != 0;
                    springs[k] = [s0[l], s1[l], s2[l]];
                    for (col, v) in [&mut *fx, &mut *fy, &mut *fz, &mut *cx, &mut *cy, &mut *cz].into_iter().zip(&cols) {
                        col[k] = v[l];
                    }
                }
            }
        }
    }
}

/// The contact stage of [`crate::reference::pair_forces`] in lanes of `N`: same arguments
/// plus reusable `scratch`, same results.
#[allow(clippy::too_many_arguments)]
#[inline]
fn pair_forces_lanes<const N: usize, V: Lanes<N>>(
    p: &Particles,
    pair_i: &[u32],
    pair_j: &[u32],
    laws: &LawTable,
    springs: &mut [Vec3],
    dt: f64,
    scratch: &mut SimdScratch,
    out: &mut PairForces,
) -> StageTally {
    let n = p.len();
    let pairs = Pairs::new(pair_i, pair_j, n);
    let len = pair_i.len();
    assert_eq!(springs.len(), len, "pair list and springs differ in length");
    assert!(len <= u32::MAX as usize - N, "pair list too long for u32 candidate indices");
    out.resize(len);
    if scratch.maybe.len() < len + N {
        scratch.maybe.resize(len + N, 0);
    }
    let (x, y, z) = (&p.x[..n], &p.y[..n], &p.z[..n]);
    let (vx, vy, vz, wx, wy, wz) = (&p.vx[..n], &p.vy[..n], &p.vz[..n], &p.wx[..n], &p.wy[..n], &p.wz[..n]);
    let (radius, mass) = (&p.radius[..n], &p.mass[..n]);
    fill(&mut scratch.pos, (0..n).map(|k| [x[k], y[k], z[k], radius[k]]));
    let count = reject::<N, V>(&pairs, &scratch.pos, springs, &mut out.in_contact[..len], &mut scratch.maybe);
    let zero = V::splat(0.0);
    let mut t = TallyLanes { contacts: 0, normal_energy: zero, spring_energy: zero, tangential_damping_loss: zero };
    if count > 0 {
        fill(&mut scratch.vel, (0..n).map(|k| [vx[k], vy[k], vz[k], mass[k]]));
        fill(&mut scratch.spin, (0..n).map(|k| [wx[k], wy[k], wz[k], 0.0]));
        let (r0, m0) = (radius[0], mass[0]);
        let sh = Shared {
            pos: &scratch.pos,
            vel: &scratch.vel,
            spin: &scratch.spin,
            material: &p.material[..n],
            pairs,
            laws,
            single: (laws.materials == 1).then(|| LawLanes::of(|_| laws.get(0, 0))),
            sizes: Sizes {
                radius: V::splat(r0),
                mass: V::splat(m0),
                r_star: V::splat(r0 * r0 / (r0 + r0)),
                m_star: V::splat(m0 * m0 / (m0 + m0)),
            },
            dt: V::splat(dt),
        };
        contacts::<N, V>(&sh, springs, &scratch.maybe[..count], out, &mut t);
    }
    let sum = |v: V| v.to_array().iter().sum::<f64>();
    StageTally {
        contacts: t.contacts,
        normal_energy: sum(t.normal_energy),
        spring_energy: sum(t.spring_energy),
        tangential_damping_loss: sum(t.tangential_damping_loss),
    }
}

/// The contact stage of [`crate::reference::pair_forces`] (same arguments plus reusable
/// `scratch`, same results: see the module documentation) in lanes of 4 (`f64x4`: one AVX2
/// register on x86-64-v3).
#[allow(clippy::too_many_arguments)]
pub fn pair_forces_x4(
    p: &Particles,
    pair_i: &[u32],
    pair_j: &[u32],
    laws: &LawTable,
    springs: &mut [Vec3],
    dt: f64,
    scratch: &mut SimdScratch,
    out: &mut PairForces,
) -> StageTally {
    pair_forces_lanes::<4, f64x4>(p, pair_i, pair_j, laws, springs, dt, scratch, out)
}

/// [`pair_forces_x4`] in lanes of 8 (`f64x8`: one AVX-512 register on x86-64-v4, two AVX2
/// registers on x86-64-v3).
#[allow(clippy::too_many_arguments)]
pub fn pair_forces_x8(
    p: &Particles,
    pair_i: &[u32],
    pair_j: &[u32],
    laws: &LawTable,
    springs: &mut [Vec3],
    dt: f64,
    scratch: &mut SimdScratch,
    out: &mut PairForces,
) -> StageTally {
    pair_forces_lanes::<8, f64x8>(p, pair_i, pair_j, laws, springs, dt, scratch, out)
}

/// The SIMD contact stage at the lane width that pays: [`pair_forces_x4`] on both the
/// x86-64-v3 (AVX2) and x86-64-v4 (AVX-512) builds (see the module documentation).
#[allow(clippy::too_many_arguments)]
#[inline]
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
    pair_forces_x4(p, pair_i, pair_j, laws, springs, dt, scratch, out)
}
