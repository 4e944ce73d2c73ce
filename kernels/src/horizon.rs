//! Contact horizons: which listed candidate pairs cannot be touching yet, so that the contact
//! law is evaluated only where it can give a force (work proportional to live contacts).
//!
//! Each particle `k` carries a *frame velocity* `f_k` (the world takes its velocity at the last
//! list build) and its *travel* `u_k`, an upper bound on how far it has moved relative to
//! that frame since the build: `|Δx_k − f_k t| ≤ u_k` after a time `t` (triangle inequality
//! over the steps, plus a rounding allowance: [`advance_travel`]). Relative to each other the
//! two frames of a candidate `(i, j)` drift at most at its *frame speed*
//! `W ≥ |f_i − f_j|` ([`frame_speed`]), so its *reach* `T = u_i + u_j + W t` ([`reach`])
//! bounds how much its separation `r = x_i − x_j` can have changed since the build. When the
//! candidate is found apart with a gap `g = |r| − (R_i + R_j) > 0`, it gets the horizon
//! `h = T + g − margin`. While `T < h` the two centres are still more than `R_i + R_j` apart
//! — the skin lemma with the list's skin replaced by the pair's own gap (`proofs/`,
//! "horizon") — so the pair is not in contact and the reference law would give it zero force
//! and a zero spring: skipping it changes no bit.
//!
//! The frames are free; a frame per particle, its velocity at the build, makes `u ≈ 0` for
//! every ball that has not been accelerated since: a packing thrown as a whole where it is
//! undisturbed, and balls flying off together after an impact (`W ≈ 0` between them).

use core::sync::atomic::{AtomicBool, Ordering};

/// Relative rounding allowance of the horizon: `margin = HORIZON_MARGIN (R_i + R_j)` plus
/// [`TRAVEL_ROUNDING`] of the travels. It dominates the rounding of the gap (a few ulp of
/// `|r|`) and of the sums of travels by many orders of magnitude.
pub const HORIZON_MARGIN: f64 = 1e-9;

/// Relative allowance added to each travel increment and to the travel sum, `2⁻⁴⁸`: bounds the
/// rounding of `x + v Δt` (half an ulp of each coordinate) and of the additions to `u`.
pub const TRAVEL_ROUNDING: f64 = 1.0 / (1u64 << 48) as f64;

/// Horizon of a candidate that must be evaluated at the next step (in contact, or unknown).
pub const ALWAYS: f64 = f64::NEG_INFINITY;

// lemma horizon_storage: begin
/// A horizon as the list stores it: the largest `f32` not above `h` (rounded toward −∞;
/// [`ALWAYS`] stays −∞). The test [`wake`] compares a reach with this lower value, so it
/// wakes every candidate the `f64` horizon would (`proofs/`, `horizon_stored`) and rarely
/// one more, a step early, which the contact law then finds apart (zero force): no result
/// changes (one more evaluation in the impact's 20 000 steps), and the list streams 4 bytes
/// per horizon instead of 8. NaN stays NaN.
#[inline]
pub fn stored_horizon(h: f64) -> f32 {
    let stored = h as f32;
    // Where the conversion rounded up, one step toward −∞ in the bits: down for a positive
    // `f32` (+∞ to `f32::MAX`), up in magnitude for a negative one (−0 to the smallest
    // negative subnormal). Selected, not branched on: which way a horizon rounds is not
    // predictable.
    let bits = stored.to_bits();
    let below = if bits >> 31 == 0 { bits.wrapping_sub(1) } else { bits + 1 };
    f32::from_bits(if f64::from(stored) > h { below } else { bits })
}

/// A frame speed as the list stores it: the smallest `f32` not below `w` (rounded toward
/// +∞; beyond `f32::MAX` infinity). Being at least `w`, it is at least `|f_i − f_j|` as `w`
/// is, so it serves as the candidate's frame speed in the horizon lemmas (`proofs/`,
/// `horizon_stored`); [`wake`] and the world's write-back both take the reach with it.
#[inline]
pub fn stored_speed(w: f64) -> f32 {
    let stored = w as f32;
    // Where the conversion rounded down, one step toward +∞ in the bits (as in
    // [`stored_horizon`], mirrored): up for a positive `f32` (`f32::MAX` to +∞), down in
    // magnitude for a negative one (the smallest negative subnormal to −0).
    let bits = stored.to_bits();
    let above = if bits >> 31 == 0 { bits + 1 } else { bits - 1 };
    f32::from_bits(if f64::from(stored) < w { above } else { bits })
}
// lemma horizon_storage: end

// lemma horizon_formulas: begin
/// Adds this step's displacement bound to each particle's travel, after the drift
/// `x += v Δt` with the same velocities `v`: [`advanced_travel`] of every particle, with its
/// frame velocity from the columns `frame`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn advance_travel(travel: &mut [f64], x: &[f64], y: &[f64], z: &[f64], vx: &[f64], vy: &[f64], vz: &[f64], frame: [&[f64]; 3], dt: f64) {
    let n = travel.len();
    let (x, y, z, vx, vy, vz) = (&x[..n], &y[..n], &z[..n], &vx[..n], &vy[..n], &vz[..n]);
    let [fx, fy, fz] = frame.map(|c| &c[..n]);
    let step = travel_step(dt);
    for k in 0..n {
        travel[k] = advanced_travel(travel[k], [x[k], y[k], z[k]], [vx[k], vy[k], vz[k]], [fx[k], fy[k], fz[k]], step);
    }
}

/// The frame speed of a candidate whose particles have the frame velocities `a` and `b`:
/// `|a − b| (1 + ε)` with `ε = TRAVEL_ROUNDING`, which is at least the exact `|a − b|` (the
/// factor exceeds the few roundings of the difference, squares, sum and root: `proofs/`,
/// `horizon_frame_rounding`).
#[inline]
pub fn frame_speed(a: [f64; 3], b: [f64; 3]) -> f64 {
    let (dx, dy, dz) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    (dx * dx + dy * dy + dz * dz).sqrt() * (1.0 + TRAVEL_ROUNDING)
}

/// The time since the build after `steps` steps of `dt`, `fl(steps Δt)` (within half an ulp
/// of the exact time; `horizon_rounding` charges the difference of two such times to the
/// margin).
#[inline]
pub fn frame_time(steps: u64, dt: f64) -> f64 {
    steps as f64 * dt
}

/// The reach `T = u_i + u_j + W t` of a candidate with travels `u_i`, `u_j`, frame speed `W`
/// and time `t` since the build: a bound on the change of its separation since the build.
#[inline]
pub fn reach(travel_i: f64, travel_j: f64, speed: f64, time: f64) -> f64 {
    travel_i + travel_j + speed * time
}

/// The factor `Δt (1 + ε)` of [`advanced_travel`], `ε = TRAVEL_ROUNDING`.
#[inline(always)]
pub fn travel_step(dt: f64) -> f64 {
    dt * (1.0 + TRAVEL_ROUNDING)
}

/// The travel `u` of a particle after a step that drifted it to `position` with `velocity`,
/// its frame velocity being `frame` (`f`):
/// `u + (|v − f| Δt (1 + ε) + ε (|x| + |y| + |z| + u))` with `ε = TRAVEL_ROUNDING` and
/// `step = travel_step(Δt)`. The second term covers the rounding of the drift's additions
/// (≤ ½ ulp per coordinate) and of this addition.
#[inline(always)]
pub fn advanced_travel(travel: f64, position: [f64; 3], velocity: [f64; 3], frame: [f64; 3], step: f64) -> f64 {
    let ([x, y, z], [vx, vy, vz]) = (position, velocity);
    let (dx, dy, dz) = (vx - frame[0], vy - frame[1], vz - frame[2]);
    let speed = (dx * dx + dy * dy + dz * dz).sqrt();
    let extent = x.abs() + y.abs() + z.abs() + travel;
    travel + (speed * step + TRAVEL_ROUNDING * extent)
}

/// Horizon of candidate `(i, j)` found apart now: `T + g − margin`, with its reach `T`
/// ([`reach`]) and `g = √(r·r) − (R_i + R_j)`; [`ALWAYS`] unless the gap exceeds the margin.
#[inline]
pub fn horizon(distance2: f64, radius_sum: f64, travel_sum: f64) -> f64 {
    let gap = distance2.sqrt() - radius_sum;
    let margin = HORIZON_MARGIN * radius_sum + TRAVEL_ROUNDING * travel_sum;
    if gap > margin {
        travel_sum + (gap - margin)
    } else {
        ALWAYS
    }
}
// lemma horizon_formulas: end

/// Where the horizon test writes the candidates it wakes, in list order: each one's list
/// index and its two slots (the pair's `first` and `second` sphere), so that the contact
/// stage does not read the list again for them. Every slice has at least the length of the
/// list tested; entries past the count returned are unspecified.
#[derive(Debug)]
pub struct Woken<'a> {
    /// List indices of the woken candidates.
    pub index: &'a mut [u32],
    /// Their first slots, `pair_i[index[q]]`.
    pub first: &'a mut [u32],
    /// Their second slots, `pair_j[index[q]]`.
    pub second: &'a mut [u32],
}

/// Growable buffers for [`wake`]'s [`Woken`] outputs.
#[derive(Clone, Debug, Default)]
pub struct WokenLists {
    /// List indices of the woken candidates.
    pub index: Vec<u32>,
    /// Their first slots.
    pub first: Vec<u32>,
    /// Their second slots.
    pub second: Vec<u32>,
}

/// Writes to `woken` every candidate `k` whose horizon has been reached,
/// `u[i[k]] + u[j[k]] + speeds[k] time ≥ horizons[k]` ([`reach`], `time` from
/// [`frame_time`]), with its slots `i[k]`, `j[k]`, in list order, and returns their number
/// (the buffers are grown to the list length; entries past the count are unspecified).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn wake(travel: &[f64], pair_i: &[u32], pair_j: &[u32], horizons: &[f32], speeds: &[f32], time: f64, woken: &mut WokenLists) -> usize {
    let n = horizons.len();
    for column in [&mut woken.index, &mut woken.first, &mut woken.second] {
        if column.len() < n {
            column.resize(n, 0);
        }
    }
    let mut out = Woken { index: &mut woken.index[..n], first: &mut woken.first[..n], second: &mut woken.second[..n] };
    wake_into(travel, pair_i, pair_j, horizons, speeds, time, &mut out)
}

/// Whether the horizon test may read the travels with hardware gathers (the default).
static HARDWARE_GATHERS_ALLOWED: AtomicBool = AtomicBool::new(true);

/// Whether the fast forms of [`wake_into`] read a candidate's two travels with the CPU's
/// gather instructions (`vgatherdpd`) or with one load per lane: gathers unless the CPU is
/// AMD's (or Hygon's, the same design), or [`allow_hardware_gathers`] forbade them. On an AMD
/// EPYC of family 25 (Zen 4) the loads took less time with AVX-512 and with AVX2 where the
/// travels and the list come from beyond L2, as they do in a step (interleaved rounds per
/// form, caches flushed before each; the same time where both are in L1 and L2;
/// docs/performance.md, "Changes measured one against the other"); the run's profile there
/// had the gathers' completion as the test's hottest instructions. On the host of the earlier
/// measurements the two were not compared, so other vendors keep the gathers. Both forms read
/// the same values, so the woken candidates are the same; only speed differs.
#[inline]
pub fn hardware_gathers() -> bool {
    HARDWARE_GATHERS_ALLOWED.load(Ordering::Relaxed) && !gathers_are_slow()
}

/// Allows (the default) or forbids hardware gathers in the horizon test for the whole
/// process ([`hardware_gathers`]): for measuring one form against the other and for testing
/// that both give the same results.
pub fn allow_hardware_gathers(allowed: bool) {
    HARDWARE_GATHERS_ALLOWED.store(allowed, Ordering::Relaxed);
}

/// Whether the CPU's vendor (CPUID leaf 0) is AMD or Hygon; asked once.
fn gathers_are_slow() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        static SLOW: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        *SLOW.get_or_init(|| {
            // SAFETY: CPUID leaf 0 exists on every x86-64 CPU.
            #[allow(unused_unsafe)]
            let leaf = unsafe { core::arch::x86_64::__cpuid(0) };
            let mut vendor = [0u8; 12];
            for (bytes, register) in vendor.chunks_exact_mut(4).zip([leaf.ebx, leaf.edx, leaf.ecx]) {
                bytes.copy_from_slice(&register.to_le_bytes());
            }
            &vendor == b"AuthenticAMD" || &vendor == b"HygonGenuine"
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// [`wake`] into slices of at least the list's length. With AVX2 (the pinned x86-64-v3
/// build) four candidates at a time: their travels read (gathered or loaded lane by lane:
/// [`hardware_gathers`]), the test as a lane mask, and the
/// woken indices and slots packed by a table and stored four at a time, which is
/// [`wake_reference`]'s result (the same sums, comparisons and order; `tests/simd.rs`
/// compares the two). Panics if the list refers to a slot without a travel, as the scalar
/// form's indexing does.
#[inline]
pub fn wake_into(travel: &[f64], pair_i: &[u32], pair_j: &[u32], horizons: &[f32], speeds: &[f32], time: f64, woken: &mut Woken<'_>) -> usize {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        let n = horizons.len();
        let (pair_i, pair_j, speeds) = (&pair_i[..n], &pair_j[..n], &speeds[..n]);
        let mut out = Woken { index: &mut woken.index[..n], first: &mut woken.first[..n], second: &mut woken.second[..n] };
        assert!(n == 0 || !travel.is_empty(), "pair list refers to slot {} of 0 travels", pair_i[0].max(pair_j[0]));
        // The gather takes signed 32-bit slot indices below `travel.len()`.
        if !travel.is_empty() && travel.len() <= i32::MAX as usize {
            // SAFETY: AVX2 is enabled at compile time, and AVX-512F and VL are there when
            // `wide_registers` says so; `travel` is not empty and its length fits an i32; the
            // slices have length `n`.
            let (full, count, top) = unsafe {
                match (crate::simd::wide_registers(), hardware_gathers()) {
                    (true, true) => wake_avx512::<true>(travel, pair_i, pair_j, horizons, speeds, time, &mut out),
                    (true, false) => wake_avx512::<false>(travel, pair_i, pair_j, horizons, speeds, time, &mut out),
                    (false, true) => wake_avx2::<true>(travel, pair_i, pair_j, horizons, speeds, time, &mut out),
                    (false, false) => wake_avx2::<false>(travel, pair_i, pair_j, horizons, speeds, time, &mut out),
                }
            };
            let top = pair_i[full..].iter().chain(&pair_j[full..]).fold(top, |m, &s| m.max(s));
            assert!((top as usize) < travel.len(), "pair list refers to slot {top} of {} travels", travel.len());
            return count + wake_reference_from(full, count, travel, pair_i, pair_j, horizons, speeds, time, &mut out);
        }
    }
    wake_reference(travel, pair_i, pair_j, horizons, speeds, time, woken)
}

/// The scalar form of [`wake_into`], one candidate at a time (the oracle of its tests).
#[inline]
pub fn wake_reference(travel: &[f64], pair_i: &[u32], pair_j: &[u32], horizons: &[f32], speeds: &[f32], time: f64, woken: &mut Woken<'_>) -> usize {
    let n = horizons.len();
    let (pair_i, pair_j, speeds) = (&pair_i[..n], &pair_j[..n], &speeds[..n]);
    let mut out = Woken { index: &mut woken.index[..n], first: &mut woken.first[..n], second: &mut woken.second[..n] };
    wake_reference_from(0, 0, travel, pair_i, pair_j, horizons, speeds, time, &mut out)
}

// lemma wake_test: begin
/// [`wake_reference`] from candidate `first` on, with `start` candidates before it already
/// in `woken`; returns the number it adds.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn wake_reference_from(first: usize, start: usize, travel: &[f64], pair_i: &[u32], pair_j: &[u32], horizons: &[f32], speeds: &[f32], time: f64, woken: &mut Woken<'_>) -> usize {
    let n = horizons.len();
    let mut count = start;
    let (out, out_i, out_j) = (&mut *woken.index, &mut *woken.first, &mut *woken.second);
    for k in first..n {
        let sum = reach(travel[pair_i[k] as usize], travel[pair_j[k] as usize], f64::from(speeds[k]), time);
        // Branch-free compaction: which candidates wake is not predictable.
        out[count] = k as u32;
        (out_i[count], out_j[count]) = (pair_i[k], pair_j[k]);
        count += usize::from(sum >= f64::from(horizons[k]));
    }
    count - start
}
// lemma wake_test: end

/// Lane offsets of the set bits of a 4-bit mask, lowest first (the rest padded with 0).
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
const PACKED_LANES: [[u32; 4]; 16] = {
    let mut table = [[0u32; 4]; 16];
    let mut mask = 0;
    while mask < 16 {
        let (mut lane, mut at) = (0, 0);
        while lane < 4 {
            if mask >> lane & 1 != 0 {
                table[mask][at] = lane as u32;
                at += 1;
            }
            lane += 1;
        }
        mask += 1;
    }
    table
};

/// The candidates `0 .. 4⌊n/4⌋` of [`wake_into`] four at a time: returns where it stopped,
/// how many woke and the largest slot of those candidates. Per lane
/// `fl(fl(u_i + u_j) + fl(W t)) ≥ h` as in [`wake_reference`] (an ordered comparison: false
/// for NaN, as Rust's `>=`); the woken candidates' indices and slots are packed to the front
/// of a vector each and all four lanes stored at `count..` of `woken`'s columns (`count ≤ k`,
/// so in bounds; the lanes past the woken ones are overwritten later or lie past the count).
/// The travels are read with two hardware gathers where `GATHER`, else with one load per
/// lane (the same values). The slots are clamped to the last travel before either, so
/// nothing is read out of bounds whatever the list holds; the
/// results are [`wake_reference`]'s only if the largest slot returned is a travel's, which the
/// caller checks (in the same pass as the test: no separate pass over the list).
///
/// # Safety
/// AVX2 must be available, `1 ≤ travel.len() ≤ i32::MAX`, and `pair_i`, `pair_j`, `speeds`
/// and the three columns of `woken` must have the length of `horizons`.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[inline]
#[allow(clippy::too_many_arguments)]
unsafe fn wake_avx2<const GATHER: bool>(travel: &[f64], pair_i: &[u32], pair_j: &[u32], horizons: &[f32], speeds: &[f32], time: f64, woken: &mut Woken<'_>) -> (usize, usize, u32) {
    use core::arch::x86_64::*;
    let n = horizons.len();
    let full = n - n % 4;
    let mut count = 0;
    let base = travel.as_ptr();
    // SAFETY: AVX2 is available (the caller's contract).
    let (time, last, mut top) = unsafe { (_mm256_set1_pd(time), _mm_set1_epi32((travel.len() - 1) as i32), _mm_setzero_si128()) };
    for k in (0..full).step_by(4) {
        // SAFETY (every intrinsic below): `k + 4 ≤ n` for the loads and `count + 4 ≤ k + 4 ≤ n`
        // for the store; the slots read are clamped to `travel.len() − 1`, which fits an
        // i32 (the caller's contract).
        unsafe {
            let (i, j) = (_mm_loadu_si128(pair_i.as_ptr().add(k).cast()), _mm_loadu_si128(pair_j.as_ptr().add(k).cast()));
            top = _mm_max_epu32(top, _mm_max_epu32(i, j));
            let (ci, cj) = (_mm_min_epu32(i, last), _mm_min_epu32(j, last));
            let travels = if GATHER {
                _mm256_add_pd(_mm256_i32gather_pd::<8>(base, ci), _mm256_i32gather_pd::<8>(base, cj))
            } else {
                let load = |c: __m128i| {
                    let s: [u32; 4] = core::mem::transmute(c);
                    _mm256_setr_pd(*base.add(s[0] as usize), *base.add(s[1] as usize), *base.add(s[2] as usize), *base.add(s[3] as usize))
                };
                _mm256_add_pd(load(ci), load(cj))
            };
            let speed = _mm256_cvtps_pd(_mm_loadu_ps(speeds.as_ptr().add(k)));
            let sum = _mm256_add_pd(travels, _mm256_mul_pd(speed, time));
            let reached = _mm256_cmp_pd::<_CMP_GE_OQ>(sum, _mm256_cvtps_pd(_mm_loadu_ps(horizons.as_ptr().add(k))));
            let mask = _mm256_movemask_pd(reached) as usize;
            let lanes = _mm_loadu_si128(PACKED_LANES[mask].as_ptr().cast());
            let index = _mm_add_epi32(lanes, _mm_set1_epi32(k as i32));
            _mm_storeu_si128(woken.index.as_mut_ptr().add(count).cast(), index);
            // The same packing of the slots: `vpermilps` picks lane `lanes[l]` into lane `l`.
            let packed = |v: __m128i| _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(v), lanes));
            _mm_storeu_si128(woken.first.as_mut_ptr().add(count).cast(), packed(i));
            _mm_storeu_si128(woken.second.as_mut_ptr().add(count).cast(), packed(j));
            count += mask.count_ones() as usize;
        }
    }
    // SAFETY: `top` is a vector of four u32 lanes.
    let lanes: [u32; 4] = unsafe { core::mem::transmute(top) };
    (full, count, lanes.into_iter().fold(0, u32::max))
}

/// [`wake_avx2`] eight candidates at a time with AVX-512: the same sums and comparison per
/// lane, so the same woken candidates; the mask comes out of the comparison as bits and
/// the woken indices and slots are packed by `vpcompressd` instead of a table; without
/// gathers, eight first slots within eight slots of the first read their travels as one
/// load and a permutation (the same values). Taken where
/// [`crate::simd::wide_registers`] finds AVX-512F and AVX-512VL at run time (the default
/// x86-64-v3 build included).
///
/// # Safety
/// AVX-512F and AVX-512VL must be available, and the contract of [`wake_avx2`] holds.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[target_feature(enable = "avx512f,avx512vl")]
#[allow(clippy::too_many_arguments)]
unsafe fn wake_avx512<const GATHER: bool>(travel: &[f64], pair_i: &[u32], pair_j: &[u32], horizons: &[f32], speeds: &[f32], time: f64, woken: &mut Woken<'_>) -> (usize, usize, u32) {
    use core::arch::x86_64::*;
    let n = horizons.len();
    let full = n - n % 8;
    let mut count = 0;
    let base = travel.as_ptr();
    let (time, last, mut top) = (_mm512_set1_pd(time), _mm256_set1_epi32((travel.len() - 1) as i32), _mm256_setzero_si256());
    let lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    for k in (0..full).step_by(8) {
        // SAFETY (every intrinsic below): `k + 8 ≤ n` for the loads and `count + 8 ≤ k + 8 ≤ n`
        // for the store; the slots read are clamped to `travel.len() − 1`, which fits an
        // i32 (the caller's contract).
        unsafe {
            let (i, j) = (_mm256_loadu_si256(pair_i.as_ptr().add(k).cast()), _mm256_loadu_si256(pair_j.as_ptr().add(k).cast()));
            top = _mm256_max_epu32(top, _mm256_max_epu32(i, j));
            let (ci, cj) = (_mm256_min_epu32(i, last), _mm256_min_epu32(j, last));
            let travels = if GATHER {
                _mm512_add_pd(_mm512_i32gather_pd::<8>(ci, base), _mm512_i32gather_pd::<8>(cj, base))
            } else {
                let load = |c: __m256i| {
                    let s: [u32; 8] = core::mem::transmute(c);
                    _mm512_setr_pd(
                        *base.add(s[0] as usize),
                        *base.add(s[1] as usize),
                        *base.add(s[2] as usize),
                        *base.add(s[3] as usize),
                        *base.add(s[4] as usize),
                        *base.add(s[5] as usize),
                        *base.add(s[6] as usize),
                        *base.add(s[7] as usize),
                    )
                };
                // The first slots of a sorted list's eight candidates usually lie within the
                // eight travels from the first one's: then one load of those and a lane
                // permutation by each lane's offset (unsigned: a slot below the first wraps
                // to a large offset) instead of eight loads.
                let start = _mm256_extract_epi32::<0>(ci) as u32 as usize;
                let offsets = _mm256_sub_epi32(ci, _mm256_set1_epi32(start as i32));
                let first = if _mm256_cmpgt_epu32_mask(offsets, _mm256_set1_epi32(7)) == 0 && start + 8 <= travel.len() {
                    _mm512_permutexvar_pd(_mm512_cvtepu32_epi64(offsets), _mm512_loadu_pd(base.add(start)))
                } else {
                    load(ci)
                };
                _mm512_add_pd(first, load(cj))
            };
            let speed = _mm512_cvtps_pd(_mm256_loadu_ps(speeds.as_ptr().add(k)));
            let sum = _mm512_add_pd(travels, _mm512_mul_pd(speed, time));
            let reached = _mm512_cmp_pd_mask::<_CMP_GE_OQ>(sum, _mm512_cvtps_pd(_mm256_loadu_ps(horizons.as_ptr().add(k))));
            let index = _mm256_maskz_compress_epi32(reached, _mm256_add_epi32(lanes, _mm256_set1_epi32(k as i32)));
            _mm256_storeu_si256(woken.index.as_mut_ptr().add(count).cast(), index);
            _mm256_storeu_si256(woken.first.as_mut_ptr().add(count).cast(), _mm256_maskz_compress_epi32(reached, i));
            _mm256_storeu_si256(woken.second.as_mut_ptr().add(count).cast(), _mm256_maskz_compress_epi32(reached, j));
            count += reached.count_ones() as usize;
        }
    }
    // SAFETY: `top` is a vector of eight u32 lanes.
    let lanes: [u32; 8] = unsafe { core::mem::transmute(top) };
    (full, count, lanes.into_iter().fold(0, u32::max))
}
