//! The scalar reference platform: the contact stage written plainly, one contact at a time.
//!
//! Every fast path (the SIMD kernel, specialised variants, threads) computes the same
//! quantities with the same signatures and is tested against these functions.
//!
//! The stage has two passes so that the sum of forces on a particle never depends on how
//! the contacts were evaluated: [`pair_forces`] writes one force per pair into pair-ordered
//! buffers, then [`accumulate_pairs`] sums them per particle in an order fixed by an index.

use crate::contact::{ContactKinematics, ContactModel};
use crate::particles::Particles;
pub use crate::stage::{ContactPower, ElasticEnergy, ForceSums, LawTable, PairForces, StageTally};
use crate::vec3::{cross, neg, scale, sub, Vec3};
use crate::walls::{Wall, WallShape};

/// Kinematics of the pair `(i, j)` if its spheres overlap (`δ > 0` and distinct centres).
///
/// `d = sqrt(|r|²)` is correctly rounded: `δ = R_i + R_j − d` cancels for barely touching
/// pairs, so any error in `d` is amplified there. Effective quantities are written
/// symmetrically (`R_i R_j/(R_i + R_j)`) so that swapping `i` and `j` negates the result
/// exactly.
#[inline]
pub fn pair_kinematics(p: &Particles, i: usize, j: usize) -> Option<ContactKinematics> {
    let (r, d, overlap) = pair_overlap(p, i, j)?;
    let (ri, rj) = (p.radius[i], p.radius[j]);
    let n = scale(r, 1.0 / d);
    let (mi, mj) = (p.mass[i], p.mass[j]);
    let spin = [
        ri * p.wx[i] + rj * p.wx[j],
        ri * p.wy[i] + rj * p.wy[j],
        ri * p.wz[i] + rj * p.wz[j],
    ];
    let relative_velocity = sub(sub(p.velocity(i), p.velocity(j)), cross(spin, n));
    Some(ContactKinematics {
        normal: n,
        overlap,
        radius: effective(ri, rj),
        mass: effective(mi, mj),
        relative_velocity,
    })
}

/// The centre offset `r = x_i − x_j`, distance `d = √(r·r)` and overlap `δ = R_i + R_j − d`
/// of particles `i` and `j` if they touch (`δ > 0 ∧ d > 0`): the geometry of
/// [`pair_kinematics`].
#[inline]
fn pair_overlap(p: &Particles, i: usize, j: usize) -> Option<(Vec3, f64, f64)> {
    let r = sub(p.position(i), p.position(j));
    let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    let overlap = p.radius[i] + p.radius[j] - d;
    (overlap > 0.0 && d > 0.0).then_some((r, d, overlap))
}

/// The effective value `a b/(a + b)` of two radii (`R*`) or masses (`m*`).
#[inline]
fn effective(a: f64, b: f64) -> f64 {
    a * b / (a + b)
}

/// Contact forces of every candidate pair `(pair_i[k], pair_j[k])` into `out` (resized to
/// the list), updating `springs[k]`. A pair that does not overlap gets zero force and a zero
/// spring (its contact has ended).
pub fn pair_forces<M: ContactModel>(
    p: &Particles,
    pair_i: &[u32],
    pair_j: &[u32],
    laws: &LawTable<M>,
    springs: &mut [M::History],
    dt: f64,
    out: &mut PairForces,
) -> StageTally {
    out.resize(pair_i.len());
    let mut tally = StageTally::default();
    for (k, (&i, &j)) in pair_i.iter().zip(pair_j).enumerate() {
        let (i, j) = (i as usize, j as usize);
        match pair_kinematics(p, i, j) {
            Some(kin) => {
                let law = laws.get(p.material[i], p.material[j]);
                let f = law.force(&kin, &mut springs[k], dt);
                out.set(k, true, f.force, neg(cross(kin.normal, f.tangential)));
                tally.add(&f);
            }
            None => {
                springs[k] = M::History::default();
                out.set(k, false, [0.0; 3], [0.0; 3]);
            }
        }
    }
    tally
}

/// Sets each particle's force and torque to the sum of its pair forces:
/// `F_k = Σ ±F_p`, `T_k = Σ R_k c_p` over the entries `entries[offsets[k]..offsets[k+1]]`
/// of slot `k` (entry `e`: pair `e >> 1`, `+` if the particle is the pair's first, `−` if
/// second), in the order of the entries, skipping candidates not in contact. The index fixes
/// the order of the additions, so the sums do not depend on how or in which order the pair
/// forces were computed (a skipped candidate would have added ±0, which changes no sum that
/// started at +0).
pub fn accumulate_pairs(p: &mut Particles, offsets: &[u32], entries: &[u32], f: &PairForces) {
    for k in 0..p.len() {
        let (mut fx, mut fy, mut fz) = (0.0f64, 0.0f64, 0.0f64);
        let (mut cx, mut cy, mut cz) = (0.0f64, 0.0f64, 0.0f64);
        for &e in &entries[offsets[k] as usize..offsets[k + 1] as usize] {
            let q = (e >> 1) as usize;
            if !f.in_contact[q] {
                continue;
            }
            if e & 1 == 0 {
                fx += f.fx[q];
                fy += f.fy[q];
                fz += f.fz[q];
            } else {
                fx -= f.fx[q];
                fy -= f.fy[q];
                fz -= f.fz[q];
            }
            cx += f.cx[q];
            cy += f.cy[q];
            cz += f.cz[q];
        }
        let r = p.radius[k];
        p.fx[k] = fx;
        p.fy[k] = fy;
        p.fz[k] = fz;
        p.tx[k] = r * cx;
        p.ty[k] = r * cy;
        p.tz[k] = r * cz;
    }
}

/// Sets each particle's force and torque to the sum of the pair forces `f` of the candidates
/// `(pair_i[k], pair_j[k])` in contact, adding them in list order (`+F` to the first, `−F` to
/// the second, `R c` to both). For a list sorted by `(first, second)` this is, particle by
/// particle, the partner order of [`accumulate_pairs`], so both give the same bits; this one
/// reads only the candidates given (for example those the horizons woke).
pub fn scatter_pairs(p: &mut Particles, pair_i: &[u32], pair_j: &[u32], f: &PairForces) {
    let (sums, radius) = ForceSums::of(p);
    scatter_pairs_range(0, sums, radius, pair_i, pair_j, f, 0);
}

// lemma scatter_pairs_range: begin
/// [`scatter_pairs`] for the particle slots `lo .. lo + sums.fx.len()` only (radii
/// `radius` of those slots), so that disjoint slot ranges can be summed by different
/// threads with the bits of one serial pass. The list must be sorted by `first` with
/// `first < second`, and `own` must be the first entry with `pair_i[own] ≥ lo`.
///
/// A slot `k` of the range receives, in list order, the pairs `(a, k)` with `a < lo` (all
/// before `own`: the list is sorted by first), then those with `lo ≤ a < k`, then the pairs
/// `(k, b)`, all at or after `own`: exactly the order in which the serial pass adds them.
#[allow(clippy::too_many_arguments)]
pub fn scatter_pairs_range(lo: usize, sums: ForceSums<'_>, radius: &[f64], pair_i: &[u32], pair_j: &[u32], f: &PairForces, own: usize) {
    let len = sums.fx.len();
    let hi = lo + len;
    let ForceSums { fx, fy, fz, tx, ty, tz } = sums;
    for c in [&mut *fx, &mut *fy, &mut *fz, &mut *tx, &mut *ty, &mut *tz] {
        c.fill(0.0);
    }
    let n = pair_i.len();
    let (pair_j, in_contact) = (&pair_j[..n], &f.in_contact[..n]);
    // Pairs whose first slot lies below the range: only their second sphere can be ours.
    // (The slot test first: it is false for most of them and predictable, `in_contact` is not.)
    for k in 0..own.min(n) {
        let j = pair_j[k] as usize;
        if j < lo || j >= hi || !in_contact[k] {
            continue;
        }
        let j = j - lo;
        fx[j] -= f.fx[k];
        fy[j] -= f.fy[k];
        fz[j] -= f.fz[k];
        tx[j] += f.cx[k];
        ty[j] += f.cy[k];
        tz[j] += f.cz[k];
    }
    for k in own..n {
        let i = pair_i[k] as usize;
        if i >= hi {
            break;
        }
        if !in_contact[k] {
            continue;
        }
        let i = i - lo;
        fx[i] += f.fx[k];
        fy[i] += f.fy[k];
        fz[i] += f.fz[k];
        // Both spheres turn with the same lever `c = −n × F_t` (n and F_t both flip).
        tx[i] += f.cx[k];
        ty[i] += f.cy[k];
        tz[i] += f.cz[k];
        let j = pair_j[k] as usize;
        if j < hi {
            let j = j - lo;
            fx[j] -= f.fx[k];
            fy[j] -= f.fy[k];
            fz[j] -= f.fz[k];
            tx[j] += f.cx[k];
            ty[j] += f.cy[k];
            tz[j] += f.cz[k];
        }
    }
    let radius = &radius[..len];
    for k in 0..len {
        tx[k] *= radius[k];
        ty[k] *= radius[k];
        tz[k] *= radius[k];
    }
}
// lemma scatter_pairs_range: end

/// Per-wall material and state used by the wall stage.
#[derive(Clone, Debug, PartialEq)]
pub struct WallBody {
    /// The wall's shape.
    pub shape: Wall,
    /// Index of the wall's material in the law table.
    pub material: u16,
    /// Velocity of the wall surface, m/s (zero for a fixed wall).
    pub velocity: Vec3,
}

/// Kinematics of particle `k` against a wall, if they overlap: the pair kinematics with
/// `R_j, m_j → ∞` (`R* = R_k`, `m* = m_k`) and `v_rel = v_k − v_wall − R_k ω_k × n`.
#[inline]
pub fn wall_kinematics(p: &Particles, k: usize, wall: &WallBody) -> Option<(ContactKinematics, u8)> {
    let sp = wall.shape.surface(p.position(k))?;
    let r = p.radius[k];
    let overlap = sp.overlap(r);
    if !(overlap > 0.0) {
        return None;
    }
    let n = sp.normal;
    let spin = scale(p.angular_velocity(k), r);
    let relative_velocity = sub(sub(p.velocity(k), wall.velocity), cross(spin, n));
    Some((
        ContactKinematics { normal: n, overlap, radius: r, mass: p.mass[k], relative_velocity },
        sp.part,
    ))
}

/// Forces of the wall contact candidates `(contact_particle[k], contact_wall[k])`, added to
/// the particles in list order and written to `out[k]` (force on the particle and torque
/// lever `c`); the opposite force on each wall part is added to
/// `wall_force[part_offset[wall] + part]`.
#[allow(clippy::too_many_arguments)]
pub fn wall_forces<M: ContactModel>(
    p: &mut Particles,
    contact_particle: &[u32],
    contact_wall: &[u32],
    walls: &[WallBody],
    part_offset: &[usize],
    laws: &LawTable<M>,
    springs: &mut [M::History],
    dt: f64,
    wall_force: &mut [Vec3],
    out: &mut PairForces,
) -> StageTally {
    out.resize(contact_particle.len());
    let mut tally = StageTally::default();
    for (k, (&pk, &w)) in contact_particle.iter().zip(contact_wall).enumerate() {
        let (pk, w) = (pk as usize, w as usize);
        let wall = &walls[w];
        match wall_kinematics(p, pk, wall) {
            Some((kin, part)) => {
                let law = laws.get(p.material[pk], wall.material);
                let f = law.force(&kin, &mut springs[k], dt);
                let c = neg(cross(kin.normal, f.tangential));
                let r = p.radius[pk];
                p.fx[pk] += f.force[0];
                p.fy[pk] += f.force[1];
                p.fz[pk] += f.force[2];
                p.tx[pk] += r * c[0];
                p.ty[pk] += r * c[1];
                p.tz[pk] += r * c[2];
                out.set(k, true, f.force, c);
                let slot = &mut wall_force[part_offset[w] + part as usize];
                slot[0] -= f.force[0];
                slot[1] -= f.force[1];
                slot[2] -= f.force[2];
                tally.add(&f);
            }
            None => {
                springs[k] = M::History::default();
                out.set(k, false, [0.0; 3], [0.0; 3]);
            }
        }
    }
    tally
}

/// The elastic energies of the `candidates` `(i, j, ξ)` (slots and tangential spring) that
/// touch at the current positions, summed in the order given: after a force evaluation on
/// these positions, with the springs it left, the sum of [`ContactModel::force`]'s `normal_energy`
/// and `spring_energy` over its contacts (the terms of the [`StageTally`] sums, added in
/// this order instead). A candidate apart adds nothing.
pub fn pair_elastic_energy<M: ContactModel>(p: &Particles, laws: &LawTable<M>, candidates: impl IntoIterator<Item = (u32, u32, M::History)>) -> ElasticEnergy {
    let mut total = ElasticEnergy::default();
    for (i, j, spring) in candidates {
        let (i, j) = (i as usize, j as usize);
        // The geometry of `pair_kinematics` without its normal and velocities.
        if let Some((_, _, overlap)) = pair_overlap(p, i, j) {
            let (normal, spring) = laws.get(p.material[i], p.material[j]).elastic_energy(effective(p.radius[i], p.radius[j]), overlap, &spring);
            total = ElasticEnergy { normal: total.normal + normal, spring: total.spring + spring };
        }
    }
    total
}

/// Splits a stored contact force into its dashpot and tangential powers at `kin`'s
/// velocity: the normal force beyond the Hertz spring `k_n δ` is the dashpot's.
#[inline]
fn contact_power<M: ContactModel>(law: &M, kin: &ContactKinematics, force: Vec3) -> ContactPower {
    let n = kin.normal;
    let elastic_normal = law.elastic_normal_force(kin.radius, kin.overlap);
    let f_n = force[0] * n[0] + force[1] * n[1] + force[2] * n[2];
    let v_n = kin.relative_velocity[0] * n[0] + kin.relative_velocity[1] * n[1] + kin.relative_velocity[2] * n[2];
    let f_t = sub(force, scale(n, f_n));
    ContactPower {
        normal_damping: (f_n - elastic_normal) * v_n,
        tangential: f_t[0] * kin.relative_velocity[0] + f_t[1] * kin.relative_velocity[1] + f_t[2] * kin.relative_velocity[2],
    }
}

/// [`ContactPower`] of the pair forces `f` (from [`pair_forces`] at the current positions)
/// on the current velocities. In velocity Verlet the kinetic energy changes by exactly
/// `Σ F_n·v_n Δt` (full-step velocities, half weight at the ends), so evaluating the power
/// after the second half kick measures the work that the forces did.
pub fn pair_power<M: ContactModel>(p: &Particles, pair_i: &[u32], pair_j: &[u32], laws: &LawTable<M>, f: &PairForces) -> ContactPower {
    let mut total = ContactPower::default();
    for (k, (&i, &j)) in pair_i.iter().zip(pair_j).enumerate() {
        // Candidates not in contact carry no force: skip them before any geometry.
        if !f.in_contact[k] {
            continue;
        }
        let (i, j) = (i as usize, j as usize);
        if let Some(kin) = pair_kinematics(p, i, j) {
            let law = laws.get(p.material[i], p.material[j]);
            total = total.plus(&contact_power(law, &kin, [f.fx[k], f.fy[k], f.fz[k]]));
        }
    }
    total
}

/// [`ContactPower`] of the wall contact forces `f` (from [`wall_forces`]) on the current
/// velocities.
pub fn wall_power<M: ContactModel>(
    p: &Particles,
    contact_particle: &[u32],
    contact_wall: &[u32],
    walls: &[WallBody],
    laws: &LawTable<M>,
    f: &PairForces,
) -> ContactPower {
    let mut total = ContactPower::default();
    for (k, (&pk, &w)) in contact_particle.iter().zip(contact_wall).enumerate() {
        if !f.in_contact[k] {
            continue;
        }
        let (pk, wall) = (pk as usize, &walls[w as usize]);
        if let Some((kin, _)) = wall_kinematics(p, pk, wall) {
            let law = laws.get(p.material[pk], wall.material);
            total = total.plus(&contact_power(law, &kin, [f.fx[k], f.fy[k], f.fz[k]]));
        }
    }
    total
}
