//! The contact pass in lanes: rejection (for
//! [`Candidates::Listed`](super::Candidates::Listed)), then the law in three phases (see the
//! module documentation of [`crate::simd`]); [`super::dispatch`] runs it.

pub(super) use super::dispatch::pair_forces_variant;
use super::lanes::{per_lane, Lanes, Near};
use super::spheres::{Quantity, Source};
use super::springs::SpringStore;
use super::PairForcesMut;
use crate::hertz_mindlin::PairLaw;
use crate::reference::LawTable;
use crate::vec3::Vec3;
use core::mem::MaybeUninit;
use wide::f64x4;

/// The compile-time form of a [`Variant`](super::Variant): which terms of the law the
/// contact pass evaluates (see [`Variant`](super::Variant) for why leaving out the others is
/// exact).
pub(super) trait Switches {
    /// The Coulomb cap `F_t (μ F_n/√|F_t|²)`; without it (every `μ = 0`) a sliding lane's
    /// `F_t` is 0.
    const FRICTION: bool;
    /// The dashpots `c_n`, `c_t`; without them (every `γ_n = γ_t = 0`) they are 0.
    const DAMPING: bool;
    /// One law for every pair, hoisted out of the loop (every law of the table bitwise equal).
    const SINGLE_MATERIAL: bool;
    /// The tally's energy sums ([`Tally::Energies`](super::Tally::Energies)); without them
    /// they stay 0 and only the contacts are counted. The forces, levers and springs do not
    /// depend on it.
    const ENERGIES: bool;
}

/// The [`Switches`] `FRICTION`, `DAMPING`, `SINGLE_MATERIAL`, `ENERGIES`.
pub(super) struct Switch<const FRICTION: bool, const DAMPING: bool, const SINGLE_MATERIAL: bool, const ENERGIES: bool>;

impl<const F: bool, const D: bool, const S: bool, const E: bool> Switches for Switch<F, D, S, E> {
    const FRICTION: bool = F;
    const DAMPING: bool = D;
    const SINGLE_MATERIAL: bool = S;
    const ENERGIES: bool = E;
}

/// A pair list checked once, when it is built, to refer only to slots of its spheres, so
/// that the spheres of listed particles are read without a bounds check per lane (the
/// checks are a fifth of the instructions of the rejection pass otherwise).
pub(super) struct Pairs<'a, S> {
    i: &'a [u32],
    j: &'a [u32],
    /// Every entry of `i` and `j` is below `spheres.slots()`.
    spheres: &'a S,
    /// `spheres.slots()`.
    slots: usize,
}

impl<'a, S: Source> Pairs<'a, S> {
    /// The list `(i[k], j[k])` on `spheres`; panics unless both columns have the same length
    /// and every entry is a slot of `spheres` (as the reference would panic on indexing).
    #[inline]
    pub(super) fn new(i: &'a [u32], j: &'a [u32], spheres: &'a S) -> Self {
        assert_eq!(i.len(), j.len(), "pair list columns differ in length");
        let (top, slots) = (i.iter().chain(j).fold(0u32, |m, &s| m.max(s)), spheres.slots());
        assert!(i.is_empty() || (top as usize) < slots, "pair list refers to slot {top} of {slots}");
        Pairs { i, j, spheres, slots }
    }

    /// The first spheres' slots of candidates `k[l]`, and the run they lie in if the spheres
    /// are read faster by runs ([`Lanes::near`]).
    #[inline(always)]
    fn first_slots<const N: usize, V: Lanes<N>>(&self, k: &[u32; N]) -> ([u32; N], Option<Near>) {
        let idx: [u32; N] = per_lane(|l| self.i[k[l] as usize]);
        (idx, if S::NEAR_RUNS { V::near(&idx, self.slots) } else { None })
    }

    /// `quantity` of the first spheres whose slots and run [`Self::first_slots`] gave.
    #[inline(always)]
    fn gather_first<const N: usize, V: Lanes<N>>(&self, quantity: Quantity, slots: &([u32; N], Option<Near>)) -> [V; 4] {
        // SAFETY: every entry of `self.i` is below `self.spheres.slots()` (checked in
        // `Pairs::new`), and a run from `Lanes::near` ends within `self.slots`, which is that.
        unsafe {
            match slots.1 {
                Some(near) => self.spheres.near_columns(quantity, near),
                None => self.spheres.columns(quantity, &slots.0),
            }
        }
    }

    /// `quantity` of the first (`second = false`) or second particle of candidates `k[l]`,
    /// as four columns.
    #[inline(always)]
    fn gather<const N: usize, V: Lanes<N>>(&self, quantity: Quantity, second: bool, k: &[u32; N]) -> [V; 4] {
        let side = if second { self.j } else { self.i };
        let idx: [u32; N] = per_lane(|l| side[k[l] as usize]);
        // SAFETY: every entry of `side` is below `self.spheres.slots()` (checked in
        // `Pairs::new`; `i`, `j` and `spheres` are shared borrows, so unchanged since).
        unsafe { self.spheres.columns(quantity, &idx) }
    }

    /// [`Self::gather`] for the candidates `c N .. c N + N`.
    #[inline(always)]
    fn gather_chunk<const N: usize, V: Lanes<N>>(&self, quantity: Quantity, second: bool, c: usize) -> [V; 4] {
        let side = if second { self.j } else { self.i };
        let idx: &[u32; N] = side[c * N..c * N + N].try_into().unwrap();
        // SAFETY: as in `gather`.
        unsafe { self.spheres.columns(quantity, idx) }
    }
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

// lemma all_zero: begin
/// Whether every entry of `x` is `±0` (in vectors of four; `x.len()` is a multiple of 4).
#[inline(always)]
pub(super) fn all_zero(x: &[f64]) -> bool {
    let any = x.chunks_exact(4).fold(f64x4::splat(0.0), |a, c| a | f64x4::from(c));
    any.simd_ne(f64x4::splat(0.0)).to_bitmask() == 0
}
// lemma all_zero: end

// lemma reject: begin
/// Rejection pass over the candidates `k`: `in_contact[k] = false` for all, spring `k` = 0 for
/// every candidate that cannot touch ([`may_touch`]; the springs of a chunk are written only
/// if one is not zero already, which spares the memory traffic of rewriting the zero
/// springs of a sparse packing), and the indices of the others appended to `maybe` in list
/// order (`maybe` needs room for `pairs.len() + N` entries); returns their number.
#[inline(always)]
pub(super) fn reject<const N: usize, V: Lanes<N>, S: Source, T: SpringStore + ?Sized>(
    pairs: &Pairs<S>,
    springs: &mut T,
    in_contact: &mut [bool],
    maybe: &mut [u32],
) -> usize {
    let len = pairs.i.len();
    let full = len - len % N;
    let all = (1u32 << N) - 1;
    let mut count = 0;
    for (c, ic) in in_contact[..full].chunks_exact_mut(N).enumerate() {
        let k0 = c * N;
        let k: [u32; N] = per_lane(|l| (k0 + l) as u32);
        let pos = Quantity::Position;
        let mask = may_touch::<N, V>(pairs.gather_chunk(pos, false, c), pairs.gather_chunk(pos, true, c));
        ic.fill(false);
        if mask == all {
            maybe[count..count + N].copy_from_slice(&k);
            count += N;
        } else if mask == 0 {
            springs.clear_run::<N>(k0);
        } else {
            // Branch-free: a random mix of lanes would mispredict per lane.
            for (l, &kl) in k.iter().enumerate() {
                let bit = mask >> l & 1;
                maybe[count] = k[l];
                count += bit as usize;
                let keep = 0u64.wrapping_sub(u64::from(bit));
                let s = springs.get(kl as usize);
                springs.set(kl as usize, s.map(|x| f64::from_bits(x.to_bits() & keep)));
            }
        }
    }
    if full < len {
        // The tail: lanes past the end repeat the last candidate (in bounds, never stored).
        let k: [u32; N] = per_lane(|l| (full + l).min(len - 1) as u32);
        let pos = Quantity::Position;
        let mask = may_touch::<N, V>(pairs.gather(pos, false, &k), pairs.gather(pos, true, &k));
        for (l, k) in (full..len).enumerate() {
            in_contact[k] = false;
            maybe[count] = k as u32;
            if mask >> l & 1 == 0 {
                springs.set(k, [0.0; 3]);
            } else {
                count += 1;
            }
        }
    }
    count
}
// lemma reject: end

/// Pair constants in lanes, with the stiffness factors of [`crate::hertz_mindlin::hertz_mindlin`]
/// folded in: the reference's `4.0 / 3.0 * Y* * s` is `(fl(4/3) Y*) s`, so `fl(fl(4/3) Y*)`
/// computed once gives the same `k_n` (likewise `8 G*`).
#[derive(Clone, Copy)]
pub(super) struct LawLanes<V> {
    /// `(4/3) Y*`.
    normal_stiffness: V,
    /// `8 G*`.
    shear_stiffness: V,
    gamma_n: V,
    gamma_t: V,
    friction: V,
}

impl<V> LawLanes<V> {
    /// The constants of `law(l)` in lane `l`.
    #[inline(always)]
    pub(super) fn of<'a, const N: usize>(law: impl Fn(usize) -> &'a PairLaw) -> Self
    where
        V: Lanes<N>,
    {
        let col = |f: fn(&PairLaw) -> f64| V::from_array(per_lane(|l| f(law(l))));
        LawLanes {
            normal_stiffness: col(|l| 4.0 / 3.0 * l.youngs_modulus),
            shear_stiffness: col(|l| 8.0 * l.shear_modulus),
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
    /// `k_t`, `c_t` (0 without damping).
    k_t: V,
    c_t: V,
    /// `μ F_n` (0 without friction).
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
/// spheres have exactly these get `R*`, `m*` without the two divisions (the same bits),
/// every lane of a [`Source::UNIFORM`] source without a test.
#[derive(Clone, Copy)]
pub(super) struct Sizes<V> {
    pub(super) radius: V,
    pub(super) mass: V,
    pub(super) r_star: V,
    pub(super) m_star: V,
}

/// Sums of the energy terms, lane by lane, and the contact count.
pub(super) struct TallyLanes<V> {
    pub(super) contacts: usize,
    pub(super) normal_energy: V,
    pub(super) spring_energy: V,
    pub(super) tangential_damping_loss: V,
}

/// Read-only inputs of the contact pass.
pub(super) struct Shared<'a, V, S> {
    pub(super) pairs: Pairs<'a, S>,
    pub(super) laws: &'a LawTable,
    /// The law of every pair, for a single-material variant.
    pub(super) single: Option<LawLanes<V>>,
    pub(super) sizes: Sizes<V>,
    pub(super) dt: V,
}

/// Phase 1 of [`contacts`]: the kinematics of [`crate::reference::pair_kinematics`] and the
/// normal part of [`crate::hertz_mindlin::hertz_mindlin`] in lanes, with the reference's
/// operation sequence. Per lane, with `r = x_i − x_j`, `d = √(r·r)`, `δ = (R_i + R_j) − d`,
/// contact iff `δ > 0 ∧ d > 0`:
/// `n = r (1/d)`, `v_rel = (v_i − v_j) − (R_i ω_i + R_j ω_j) × n`, `R* = R_i R_j/(R_i + R_j)`,
/// `m* = m_i m_j/(m_i + m_j)`; `s = √(R* δ)`, `k_n = (4/3 Y*) s`, `k_t = (8 G*) s`,
/// `c_n = γ_n √(k_n m*)`, `c_t = γ_t √(k_t m*)`, `v_n = v_rel·n`,
/// `F_n = max(k_n δ − c_n v_n, 0)`, `v_t = v_rel − n v_n`, `μ F_n`. Adds the contacts and (with
/// [`Switches::ENERGIES`]) the normal energy `((0.4 k_n) δ) δ` of the lanes in `lanes` to
/// `tally`; returns the touching lanes as bits.
///
/// Without damping `c_n = c_t = 0` are not computed: the general kernel's
/// `c_n = (±0) √(k_n m*)` is `±0` (the root is finite), so `c_n v_n = ±0` and
/// `k_n δ − (±0) = k_n δ` unless it is a zero itself; then the `max` returns `+0` either way.
/// Without friction `μ F_n = 0` is not computed (its square `+0` is all [`trial_phase`] uses).
#[inline(always)]
fn normal_phase<const N: usize, V: Lanes<N>, K: Switches, S: Source>(
    sh: &Shared<V, S>,
    c: &Chunk<N>,
    lanes: V,
    tally: &mut TallyLanes<V>,
) -> (Normal<V>, u32) {
    let zero = V::splat(0.0);
    let pairs = &sh.pairs;
    let law = match sh.single {
        Some(law) if K::SINGLE_MATERIAL => law,
        _ => LawLanes::of(|l| {
            let k = c.k[l] as usize;
            sh.laws.get(pairs.spheres.material(pairs.i[k] as usize), pairs.spheres.material(pairs.j[k] as usize))
        }),
    };
    let (pos, vel, spin) = (Quantity::Position, Quantity::Velocity, Quantity::Spin);
    let first = pairs.first_slots::<N, V>(&c.k);
    let [xi, yi, zi, ri] = pairs.gather_first::<N, V>(pos, &first);
    let [xj, yj, zj, rj] = pairs.gather::<N, V>(pos, true, &c.k);
    let [vxi, vyi, vzi, mi] = pairs.gather_first::<N, V>(vel, &first);
    let [vxj, vyj, vzj, mj] = pairs.gather::<N, V>(vel, true, &c.k);
    let [wxi, wyi, wzi, _] = pairs.gather_first::<N, V>(spin, &first);
    let [wxj, wyj, wzj, _] = pairs.gather::<N, V>(spin, true, &c.k);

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
    // A uniform source's radii and masses are slot 0's splatted: no test to make. (No closure
    // for the test: one not inlined into the AVX-512 copy makes its lane operations calls.)
    let (radius, mass) = if S::UNIFORM || (ri.eq(z.radius) & rj.eq(z.radius) & mi.eq(z.mass) & mj.eq(z.mass)).bitmask() == (1 << N) - 1 {
        (z.r_star, z.m_star)
    } else {
        (ri * rj / (ri + rj), mi * mj / (mi + mj))
    };

    let s = (radius * overlap).sqrt();
    let k_n = law.normal_stiffness * s;
    let k_t = law.shear_stiffness * s;
    // lemma live_lanes: begin
    let live = touching & k_t.gt(zero);
    // lemma live_lanes: end
    let v_n = vrx * nx + vry * ny + vrz * nz;
    let (f_n, c_t) = if K::DAMPING {
        let c_n = law.gamma_n * (k_n * mass).sqrt();
        ((k_n * overlap - c_n * v_n).max(zero), law.gamma_t * (k_t * mass).sqrt())
    } else {
        ((k_n * overlap).max(zero), zero)
    };
    let touching_bits = (touching & lanes).bitmask();
    tally.contacts += touching_bits.count_ones() as usize;
    if K::ENERGIES {
        tally.normal_energy = tally.normal_energy + (live & lanes).select(V::splat(0.4) * k_n * overlap * overlap, zero);
    }
    let normal = Normal {
        n: [nx, ny, nz],
        v_t: [vrx - nx * v_n, vry - ny * v_n, vrz - nz * v_n],
        f_n,
        k_t,
        c_t,
        limit: if K::FRICTION { law.friction * f_n } else { zero },
        live,
    };
    (normal, touching.bitmask())
}

/// Phase 2 of [`contacts`]: the spring `ξ` rotated into the tangent plane keeping its
/// length, `p = ξ − n (ξ·n)`, `ξ' = p √(|ξ|²/|p|²)` if `|p|² > 0` else `0` (the square root
/// and division skipped when no lane needs them), advanced, `trial = ξ' + v_t Δt`, and the
/// trial force `F_t = trial (−k_t) − v_t c_t`, sliding where `|F_t|² > (μ F_n)²`.
///
/// Every variant rotates and advances the spring: even with `μ = 0` whether a lane slides
/// (`|F_t|² > 0`) and what it then keeps depend on the trial. Without damping
/// `F_t = trial (−k_t)`: the general kernel subtracts `v_t (±0) = ±0`, which changes no
/// nonzero value.
#[inline(always)]
fn trial_phase<const N: usize, V: Lanes<N>, K: Switches>(a: &Normal<V>, spring: [Vec3; N], dt: V) -> Trial<V> {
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
    let f_t = if K::DAMPING {
        [tx * neg_kt - vtx * a.c_t, ty * neg_kt - vty * a.c_t, tz * neg_kt - vtz * a.c_t]
    } else {
        [tx * neg_kt, ty * neg_kt, tz * neg_kt]
    };
    let f_t_len2 = f_t[0] * f_t[0] + f_t[1] * f_t[1] + f_t[2] * f_t[2];
    let limit2 = if K::FRICTION { a.limit * a.limit } else { zero };
    Trial { f_t, xi: [tx, ty, tz], f_t_len2, sliding: f_t_len2.gt(limit2) & a.live }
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
/// exactly, up to the sign of zero); with [`Switches::ENERGIES`] adds the spring energy
/// `(0.5 k_t) |ξ|²` and, where sticking, the dashpot loss `(c_t |v_t|²) Δt` of the lanes in
/// `lanes` to `tally`. Where `k_t ≤ 0` (`R* δ`
/// underflowed) force, lever and spring are zero, as in the reference.
///
/// Without friction a sliding lane has `F_t = 0` and `ξ = (v_t c_t)(−1/k_t)` (without
/// damping too, `ξ = 0`): the general kernel's factor `μ F_n/√|F_t|²` is `±0/√|F_t|² = ±0`
/// (`√|F_t|² > 0`), so its `F_t` is `±0`, and `±0 + v_t c_t = v_t c_t` unless that
/// is a zero itself. Without damping the spring reset is `F_t (−1/k_t)` and there is no
/// dashpot loss (the general kernel's `(±0 |v_t|²) Δt = ±0` leaves a sum that started at
/// `+0` unchanged).
#[inline(always)]
fn cap_phase<const N: usize, V: Lanes<N>, K: Switches>(a: &Normal<V>, t: &Trial<V>, dt: V, lanes: V, tally: &mut TallyLanes<V>) -> ChunkOut<V> {
    let zero = V::splat(0.0);
    let [nx, ny, nz] = a.n;
    let [vtx, vty, vtz] = a.v_t;
    let [mut ftx, mut fty, mut ftz] = t.f_t;
    let [mut xx, mut xy, mut xz] = t.xi;
    let sliding = t.sliding;
    if sliding.bitmask() != 0 {
        // The capped force `g` (0 without friction) and the numerator `g + v_t c_t` of the
        // reset spring `(g + v_t c_t)(−1/k_t)`; `None` where that spring is 0 (no friction,
        // no damping).
        let ([gx, gy, gz], reset) = if K::FRICTION {
            let f = a.limit / t.f_t_len2.sqrt();
            let g = [ftx * f, fty * f, ftz * f];
            (g, if K::DAMPING { Some([g[0] + vtx * a.c_t, g[1] + vty * a.c_t, g[2] + vtz * a.c_t]) } else { Some(g) })
        } else {
            ([zero; 3], K::DAMPING.then(|| [vtx * a.c_t, vty * a.c_t, vtz * a.c_t]))
        };
        let [rx, ry, rz] = match reset {
            Some([rx, ry, rz]) => {
                let inv = V::splat(-1.0) / a.k_t;
                [rx * inv, ry * inv, rz * inv]
            }
            None => [zero; 3],
        };
        (xx, xy, xz) = (sliding.select(rx, xx), sliding.select(ry, xy), sliding.select(rz, xz));
        (ftx, fty, ftz) = (sliding.select(gx, ftx), sliding.select(gy, fty), sliding.select(gz, ftz));
    }
    let live = a.live;
    if K::ENERGIES {
        let counted = live & lanes;
        tally.spring_energy = tally.spring_energy + counted.select(V::splat(0.5) * a.k_t * (xx * xx + xy * xy + xz * xz), zero);
        if K::DAMPING {
            let loss = a.c_t * (vtx * vtx + vty * vty + vtz * vtz) * dt;
            tally.tangential_damping_loss = tally.tangential_damping_loss + (counted & !sliding).select(loss, zero);
        }
    }
    // lemma live_or_zero: begin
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
    // lemma live_or_zero: end
}

/// The touching bits of up to eight lanes as bytes: byte `l` is bit `l` of `bits` (0 or 1).
/// Four bits spread to four bytes in one multiplication (bit `l` of `b · 0x00204081` is bit
/// `l` of `b` shifted by `7 l`, so lands at `8 l`; the shifted copies do not overlap for
/// `b < 16`, hence no carries).
#[inline(always)]
fn flag_bytes(bits: u32) -> u64 {
    let spread = |b: u32| u64::from(((b & 15) * 0x0020_4081) & 0x0101_0101);
    spread(bits) | spread(bits >> 4) << 32
}

/// The candidates the contact pass runs the law on, in list order.
#[derive(Clone, Copy)]
pub(super) enum Scheduled<'a> {
    /// Those listed (strictly increasing), after [`reject`].
    Listed(&'a [u32]),
    /// Every candidate `0..n` ([`Candidates::Touching`](super::Candidates::Touching)): no list to write and read back.
    All(usize),
}

impl Scheduled<'_> {
    /// Number of candidates scheduled.
    #[inline(always)]
    pub(super) fn len(self) -> usize {
        match self {
            Scheduled::Listed(maybe) => maybe.len(),
            Scheduled::All(n) => n,
        }
    }
}

/// Contact pass: the full law for the `scheduled` candidates in lanes of
/// `N`, block by block in three phases ([`normal_phase`], [`trial_phase`], [`cap_phase`]);
/// writes `in_contact`, force, lever and spring of each and adds to `tally`. With the
/// reference's operation sequence (no fused multiply-add; correctly rounded `√` and `/`)
/// every contact's force, lever and spring have the reference's bits (up to the sign of
/// zeros). Chunks of consecutive candidates (the usual case in a dense packing) are read
/// and written with contiguous accesses, any other chunk lane by lane.
#[inline(always)]
pub(super) fn contacts<const N: usize, V: Lanes<N>, K: Switches, S: Source, T: SpringStore + ?Sized>(
    sh: &Shared<V, S>,
    springs: &mut T,
    scheduled: Scheduled,
    out: &mut PairForcesMut,
    tally: &mut TallyLanes<V>,
) {
    let len = springs.len();
    let PairForcesMut { in_contact, fx, fy, fz, cx, cy, cz } = out;
    let (in_contact, fx, fy, fz) = (&mut in_contact[..len], &mut fx[..len], &mut fy[..len], &mut fz[..len]);
    let (cx, cy, cz) = (&mut cx[..len], &mut cy[..len], &mut cz[..len]);
    let zero = V::splat(0.0);
    let all = zero.le(zero);
    let lane_index = V::from_array(per_lane(|l| l as f64));
    // A block's intermediates, each written by its phase before the next phase reads it:
    // left uninitialised, since filling them was a 10 kB memset per call (the world calls
    // once per block of awake candidates).
    let mut normals = [MaybeUninit::<Normal<V>>::uninit(); BLOCK_CHUNKS];
    let mut trials = [MaybeUninit::<Trial<V>>::uninit(); BLOCK_CHUNKS];
    let mut touching = [0u32; BLOCK_CHUNKS];
    let mut chunks = [Chunk { k: [0u32; N], valid: 0, run: false }; BLOCK_CHUNKS];
    let count = scheduled.len();
    for start in (0..count).step_by(N * BLOCK_CHUNKS) {
        let end = count.min(start + N * BLOCK_CHUNKS);
        let nc = (end - start).div_ceil(N);
        // lemma chunk_lanes: begin
        for (n, c) in chunks[..nc].iter_mut().enumerate() {
            let first = start + n * N;
            let valid = N.min(end - first);
            // Lanes past `valid` repeat the last candidate (`proofs/lanes_padding.smt2`).
            let lane = |l: usize| first + l.min(valid - 1);
            c.k = match scheduled {
                Scheduled::Listed(maybe) => per_lane(|l| maybe[lane(l)]),
                Scheduled::All(_) => per_lane(|l| lane(l) as u32),
            };
            c.valid = valid;
            c.run = valid == N && (c.k[N - 1] - c.k[0]) as usize == N - 1;
        }
        let lanes = |c: &Chunk<N>| if c.valid == N { all } else { V::splat(c.valid as f64).gt(lane_index) };
        // lemma chunk_lanes: end
        for ((c, a), t) in chunks[..nc].iter().zip(&mut normals[..nc]).zip(&mut touching[..nc]) {
            let (normal, bits) = normal_phase::<N, V, K, S>(sh, c, lanes(c), tally);
            a.write(normal);
            *t = bits;
        }
        for ((c, a), t) in chunks[..nc].iter().zip(&normals[..nc]).zip(&mut trials[..nc]) {
            // SAFETY: the first loop wrote `normals[..nc]`.
            let a = unsafe { a.assume_init_ref() };
            let spring = if c.run { springs.run::<N>(c.k[0] as usize) } else { per_lane(|l| springs.get(c.k[l] as usize)) };
            t.write(trial_phase::<N, V, K>(a, spring, sh.dt));
        }
        for (((c, a), t), &bits) in chunks[..nc].iter().zip(&normals[..nc]).zip(&trials[..nc]).zip(&touching[..nc]) {
            // SAFETY: the first two loops wrote `normals[..nc]` and `trials[..nc]`.
            let (a, t) = unsafe { (a.assume_init_ref(), t.assume_init_ref()) };
            let o = cap_phase::<N, V, K>(a, t, sh.dt, lanes(c), tally);
            let [f0, f1, f2] = o.force;
            let [l0, l1, l2] = o.lever;
            let cols = [f0.to_array(), f1.to_array(), f2.to_array(), l0.to_array(), l1.to_array(), l2.to_array()];
            let (s0, s1, s2) = (o.spring[0].to_array(), o.spring[1].to_array(), o.spring[2].to_array());
            if c.run {
                let run = c.k[0] as usize..c.k[0] as usize + N;
                const { assert!(N <= 8, "flag_bytes spreads at most eight lanes") };
                let flags = &mut in_contact[run.clone()];
                // SAFETY: `flags` is `N ≤ 8` bools, and every byte written is 0 or 1.
                unsafe { flags.as_mut_ptr().cast::<u8>().copy_from_nonoverlapping(flag_bytes(bits).to_le_bytes().as_ptr(), N) };
                for (col, v) in [&mut *fx, &mut *fy, &mut *fz, &mut *cx, &mut *cy, &mut *cz].into_iter().zip(&cols) {
                    col[run.clone()].copy_from_slice(v);
                }
                springs.set_run::<N>(run.start, per_lane(|l| [s0[l], s1[l], s2[l]]));
            } else {
                for (l, &k) in c.k.iter().enumerate().take(c.valid) {
                    let k = k as usize;
                    in_contact[k] = bits >> l & 1 != 0;
                    springs.set(k, [s0[l], s1[l], s2[l]]);
                    for (col, v) in [&mut *fx, &mut *fy, &mut *fz, &mut *cx, &mut *cy, &mut *cz].into_iter().zip(&cols) {
                        col[k] = v[l];
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::flag_bytes;

    #[test]
    fn flag_bytes_spread_each_lane_bit_to_its_byte() {
        for bits in 0u32..256 {
            let expected: [u8; 8] = core::array::from_fn(|l| (bits >> l & 1) as u8);
            assert_eq!(flag_bytes(bits).to_le_bytes(), expected, "bits {bits:#010b}");
        }
    }
}
