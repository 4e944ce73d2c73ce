//! The accumulation of pair forces into particles with each particle's sums in one cache
//! line: [`crate::reference::scatter_pairs_range`]'s sums, bit for bit, for speed.

use wide::f64x4;

use crate::particles::Particles;
use crate::reference::{ForceSums, PairForces};

/// One particle's running sums in one 64-byte line: `[F_x, F_y, F_z, 0]` and the sum of
/// levers `[c_x, c_y, c_z, 0]` (the torque before the factor `R`). A pair then updates two
/// lines, one per sphere, instead of twelve entries of six columns: the second spheres lie
/// anywhere in the slot order, and each of their updates touches one line instead of six.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
struct SumLine {
    force: f64x4,
    lever: f64x4,
}

/// Working memory of [`scatter_pairs_range`] for one slot range (one per thread): a 64-byte
/// line of force and lever sums per slot, and a bit per slot that is set when a contact adds
/// to it. A line holds its slot's sums only while its bit is set; a clear bit means zero sums
/// whatever the line holds, so the lines are never cleared and a slot's first contact writes
/// its line without reading it. Between calls every bit is clear; nothing is allocated once
/// it has grown to the longest range seen.
#[derive(Clone, Debug, Default)]
pub struct SumScratch {
    lines: Vec<SumLine>,
    touched: Vec<u64>,
}

impl SumScratch {
    /// Whether every bit is clear (as between calls).
    pub fn is_clear(&self) -> bool {
        self.touched.iter().all(|&w| w == 0)
    }
}

/// The sums of slot `s`: its line if its bit is set, else zero (the line is then stale). The
/// line's address is selected, not branched on, and the zero line is in L1, so an untouched
/// slot costs no read of its line: the first contact of a slot in a step is a store, not a
/// load that misses (the lines of a step's earlier slots are evicted by the pair forces
/// streaming through the cache).
#[inline(always)]
fn sums_of(lines: &[SumLine], touched: &[u64], s: usize, zero: &SumLine) -> SumLine {
    let line: *const SumLine = &lines[s];
    let source = if touched[s >> 6] >> (s & 63) & 1 != 0 { line } else { zero };
    // SAFETY: `source` is one of two valid references just taken.
    unsafe { *source }
}

/// Subtracts `force` from and adds `lever` to the sums of slot `s` (a pair's second sphere),
/// and marks the slot touched.
#[inline(always)]
fn add_to_second(lines: &mut [SumLine], touched: &mut [u64], s: usize, force: f64x4, lever: f64x4, zero: &SumLine) {
    let line = sums_of(lines, touched, s, zero);
    lines[s] = SumLine { force: line.force - force, lever: line.lever + lever };
    touched[s >> 6] |= 1u64 << (s & 63);
}

/// [`crate::reference::scatter_pairs`] with the sums kept in `scratch`:
/// [`scatter_pairs_range`] over every slot.
pub fn scatter_pairs(p: &mut Particles, pair_i: &[u32], pair_j: &[u32], f: &PairForces, scratch: &mut SumScratch) {
    let (sums, radius) = ForceSums::of(p);
    scatter_pairs_range(0, sums, radius, pair_i, pair_j, f, 0, scratch);
}

/// [`crate::reference::scatter_pairs_range`] with its sums kept in `scratch` (a line per
/// slot of the range) and copied into `sums` at the end, torques multiplied by `radius`
/// there. Every component receives the same additions in the same order as in the reference
/// (a lane-wise vector addition is the scalar one per lane), so the bits are the
/// reference's. A slot that no contact added to gets the reference's value without its line
/// being read: force `+0` and torque `0 R` (which is `+0` for any positive radius), written
/// 64 slots at a time before the touched ones of those 64 are read by their bits (not at all
/// where all 64 are touched), so a range where few particles touch (a packing that has broken
/// up) costs little more than writing its columns.
#[allow(clippy::too_many_arguments)]
pub fn scatter_pairs_range(lo: usize, sums: ForceSums<'_>, radius: &[f64], pair_i: &[u32], pair_j: &[u32], f: &PairForces, own: usize, scratch: &mut SumScratch) {
    let len = sums.fx.len();
    let hi = lo + len;
    if scratch.lines.len() < len {
        scratch.lines.resize(len, SumLine::default());
    }
    let words = len.div_ceil(64);
    if scratch.touched.len() < words {
        scratch.touched.resize(words, 0);
    }
    let (lines, touched) = (&mut scratch.lines[..len], &mut scratch.touched[..words]);
    let zero = SumLine::default();
    let n = pair_i.len();
    let (pair_j, in_contact) = (&pair_j[..n], &f.in_contact[..n]);
    let (fx, fy, fz, cx, cy, cz) = (&f.fx[..n], &f.fy[..n], &f.fz[..n], &f.cx[..n], &f.cy[..n], &f.cz[..n]);
    let force = |k: usize| f64x4::from([fx[k], fy[k], fz[k], 0.0]);
    let lever = |k: usize| f64x4::from([cx[k], cy[k], cz[k], 0.0]);
    // Pairs whose first slot lies below the range: only their second sphere can be ours.
    for k in 0..own.min(n) {
        let j = pair_j[k] as usize;
        if j < lo || j >= hi || !in_contact[k] {
            continue;
        }
        add_to_second(lines, touched, j - lo, force(k), lever(k), &zero);
    }
    // The sums of the first slot of the latest contact are held in registers while the
    // contacts of that slot follow one another (a sorted list gives each first slot one
    // run): the same additions in the same order as through its line, without a store and
    // reload between them. Only a pair of that slot with itself could touch the line
    // meanwhile; it subtracts from the held sums instead.
    const NONE: usize = usize::MAX;
    let (mut held, mut held_force, mut held_lever) = (NONE, f64x4::splat(0.0), f64x4::splat(0.0));
    for k in own..n {
        let i = pair_i[k] as usize;
        if i >= hi {
            break;
        }
        if !in_contact[k] {
            continue;
        }
        if i - lo != held {
            // A new first slot: its line into registers (the last one's back first).
            if held != NONE {
                lines[held] = SumLine { force: held_force, lever: held_lever };
            }
            held = i - lo;
            let line = sums_of(lines, touched, held, &zero);
            (held_force, held_lever) = (line.force, line.lever);
            touched[held >> 6] |= 1u64 << (held & 63);
        }
        let (fk, ck) = (force(k), lever(k));
        held_force += fk;
        // Both spheres turn with the same lever `c = −n × F_t` (n and F_t both flip).
        held_lever += ck;
        let j = pair_j[k] as usize;
        if j < hi {
            if j - lo == held {
                // A pair of a slot with itself: the reference subtracts from the same sums.
                held_force -= fk;
                held_lever += ck;
            } else {
                add_to_second(lines, touched, j - lo, fk, ck, &zero);
            }
        }
    }
    if held != NONE {
        lines[held] = SumLine { force: held_force, lever: held_lever };
    }
    let ForceSums { fx, fy, fz, tx, ty, tz } = sums;
    let radius = &radius[..len];
    let (fx, fy, fz, tx, ty, tz) = (&mut fx[..len], &mut fy[..len], &mut fz[..len], &mut tx[..len], &mut ty[..len], &mut tz[..len]);
    for (w, bits) in touched.iter_mut().enumerate() {
        let r = w * 64..(w * 64 + 64).min(len);
        // A word with every slot touched writes each entry once.
        if *bits != u64::MAX {
            for c in [&mut *fx, &mut *fy, &mut *fz] {
                c[r.clone()].fill(0.0);
            }
            for c in [&mut *tx, &mut *ty, &mut *tz] {
                for (t, &radius) in c[r.clone()].iter_mut().zip(&radius[r.clone()]) {
                    *t = 0.0 * radius;
                }
            }
        }
        // Then the touched slots, lowest first.
        while *bits != 0 {
            let k = r.start + bits.trailing_zeros() as usize;
            *bits &= *bits - 1;
            let line = &lines[k];
            let ([f0, f1, f2, _], [c0, c1, c2, _]) = (line.force.to_array(), line.lever.to_array());
            (fx[k], fy[k], fz[k]) = (f0, f1, f2);
            (tx[k], ty[k], tz[k]) = (c0 * radius[k], c1 * radius[k], c2 * radius[k]);
        }
    }
}
