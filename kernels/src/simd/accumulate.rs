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
pub struct SumLine {
    force: f64x4,
    lever: f64x4,
}

/// [`crate::reference::scatter_pairs`] with the sums kept in `lines` (one per particle, all
/// zero on entry and on return): [`scatter_pairs_range`] over every slot.
pub fn scatter_pairs(p: &mut Particles, pair_i: &[u32], pair_j: &[u32], f: &PairForces, lines: &mut [SumLine]) {
    let (sums, radius) = ForceSums::of(p);
    scatter_pairs_range(0, sums, radius, pair_i, pair_j, f, 0, lines);
}

/// [`crate::reference::scatter_pairs_range`] with its sums kept in `lines` (one per slot of
/// the range, all zero on entry and on return) and copied into `sums` at the end, torques
/// multiplied by `radius` there. Every component receives the same additions in the same
/// order as in the reference (a lane-wise vector addition is the scalar one per lane), so
/// the bits are the reference's.
#[allow(clippy::too_many_arguments)]
pub fn scatter_pairs_range(lo: usize, sums: ForceSums<'_>, radius: &[f64], pair_i: &[u32], pair_j: &[u32], f: &PairForces, own: usize, lines: &mut [SumLine]) {
    let len = sums.fx.len();
    let hi = lo + len;
    let lines = &mut lines[..len];
    let n = pair_i.len();
    let (pair_j, in_contact) = (&pair_j[..n], &f.in_contact[..n]);
    let (fx, fy, fz, cx, cy, cz) = (&f.fx[..n], &f.fy[..n], &f.fz[..n], &f.cx[..n], &f.cy[..n], &f.cz[..n]);
    let force = |k: usize| f64x4::new([fx[k], fy[k], fz[k], 0.0]);
    let lever = |k: usize| f64x4::new([cx[k], cy[k], cz[k], 0.0]);
    // Pairs whose first slot lies below the range: only their second sphere can be ours.
    for k in 0..own.min(n) {
        let j = pair_j[k] as usize;
        if j < lo || j >= hi || !in_contact[k] {
            continue;
        }
        let line = &mut lines[j - lo];
        line.force -= force(k);
        line.lever += lever(k);
    }
    for k in own..n {
        let i = pair_i[k] as usize;
        if i >= hi {
            break;
        }
        if !in_contact[k] {
            continue;
        }
        let (fk, ck) = (force(k), lever(k));
        let line = &mut lines[i - lo];
        line.force += fk;
        // Both spheres turn with the same lever `c = −n × F_t` (n and F_t both flip).
        line.lever += ck;
        let j = pair_j[k] as usize;
        if j < hi {
            let line = &mut lines[j - lo];
            line.force -= fk;
            line.lever += ck;
        }
    }
    let ForceSums { fx, fy, fz, tx, ty, tz } = sums;
    let radius = &radius[..len];
    for (k, line) in lines.iter_mut().enumerate() {
        let ([f0, f1, f2, _], [c0, c1, c2, _]) = (line.force.to_array(), line.lever.to_array());
        (fx[k], fy[k], fz[k]) = (f0, f1, f2);
        (tx[k], ty[k], tz[k]) = (c0 * radius[k], c1 * radius[k], c2 * radius[k]);
        *line = SumLine::default();
    }
}
