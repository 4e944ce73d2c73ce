//! The SIMD contact stage against the scalar reference (issue 4, "differential proptests").
//!
//! `simd::pair_forces_x4`, `simd::pair_forces_x8` and the dispatching `simd::pair_forces`
//! follow the reference's operation sequence exactly (no fused multiply-add; `+ − × ÷ √` are
//! correctly rounded in both), so for every candidate:
//! * `in_contact` is equal;
//! * for a contact, force, lever and updated spring are **bitwise** equal, up to the sign of
//!   zeros (`==` on `f64`), and not NaN;
//! * for a non-contact, the spring is zero (its force columns are unspecified);
//! * the contact count is equal, and each energy sum of the tally differs only by summation
//!   order: both are sums of the same `n` non-negative terms `t_k` (bitwise equal per
//!   contact), and any order of recursive or pairwise summation of `n` terms has
//!   `|ŝ − s| ≤ γ_{n−1} Σ t_k ≤ γ_n s` with `γ_n = n u / (1 − n u)`, `u = 2⁻⁵³` (Higham,
//!   *Accuracy and Stability of Numerical Algorithms*, §4.2). So
//!   `|ŝ_ref − ŝ_simd| ≤ 2 γ_n s ≤ 2 γ_n / (1 − γ_n) · max(ŝ_ref, ŝ_simd)`.
//!
//! Cases (each compared for the x4, x8 and dispatching kernels):
//! * `random_candidates`: 3000 random lists of lengths 0..40 (every tail length of both lane
//!   widths; about 58 000 candidates in all: 55 % in contact with overlaps from 1e-12 R to
//!   0.3 R, 20 % within a few ulps of touching, 22 % apart, 3 % with coincident centres),
//!   2–3 materials, springs zero, below, at and beyond the Coulomb limit;
//! * `dense_packing`: 100 velocity-Verlet steps of a 3000-ball packing in a converging flow,
//!   on the world's pair list of 16 026 candidates (up to 15 824 contacts, nearly all springs
//!   loaded, about 5 000 contacts sliding), each kernel integrated in lockstep with the
//!   reference: every step compared as above, and the particles after it bitwise;
//! * `underflowing_contact`: the `k_t = 0` guard; `scratch_is_reusable`: one scratch for
//!   lists of changing length.

use granula::kernels::damping::DampingMode;
use granula::kernels::hertz_mindlin::PairLaw;
use granula::kernels::integrate::{drift, kick, spin_kick};
use granula::kernels::material::sphere_mass;
use granula::kernels::particles::{ParticleInit, Particles};
use granula::kernels::reference::{self, LawTable, PairForces, StageTally};
use granula::kernels::simd::{self, SimdScratch};
use granula::kernels::vec3::{add, dot, norm, scale, sub, Vec3};
use granula::neighbour::Csr;
use granula::packing::{fcc_block, rng, uniform, Rng};
use granula::scene::Material;
use granula::world::pair_law;
use granula::{Scene, World};
use proptest::prelude::*;

type Kernel = fn(&Particles, &[u32], &[u32], &LawTable, &mut [Vec3], f64, &mut SimdScratch, &mut PairForces) -> StageTally;

/// Every SIMD entry point, by name.
const KERNELS: [(&str, Kernel); 3] =
    [("x4", simd::pair_forces_x4), ("x8", simd::pair_forces_x8), ("dispatch", simd::pair_forces)];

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

/// Runs the reference and each SIMD kernel on the same input (each on its own copy of the
/// springs) and checks the contract of the module documentation. Returns the reference's
/// tally and springs.
fn compare(
    p: &Particles,
    pair_i: &[u32],
    pair_j: &[u32],
    laws: &LawTable,
    springs: &[Vec3],
    dt: f64,
    scratch: &mut SimdScratch,
) -> Result<(StageTally, Vec<Vec3>, PairForces), String> {
    let mut ref_springs = springs.to_vec();
    let mut ref_out = PairForces::default();
    let ref_tally = reference::pair_forces(p, pair_i, pair_j, laws, &mut ref_springs, dt, &mut ref_out);
    for (name, kernel) in KERNELS {
        let mut s = springs.to_vec();
        // Stale values in the output must not matter.
        let mut out = PairForces::default();
        out.resize(pair_i.len());
        out.in_contact.fill(true);
        out.fx.fill(f64::NAN);
        let tally = kernel(p, pair_i, pair_j, laws, &mut s, dt, scratch, &mut out);
        if out.in_contact.len() != pair_i.len() || out.fx.len() != pair_i.len() {
            return Err(format!("{name}: output columns not resized"));
        }
        for k in 0..pair_i.len() {
            let c = ref_out.in_contact[k];
            if out.in_contact[k] != c {
                return Err(format!("{name}: candidate {k}: in_contact {} vs reference {c}", out.in_contact[k]));
            }
            if !c {
                if s[k] != [0.0; 3] {
                    return Err(format!("{name}: candidate {k} not in contact: spring {:?} not zero", s[k]));
                }
                continue;
            }
            let simd = [out.fx[k], out.fy[k], out.fz[k], out.cx[k], out.cy[k], out.cz[k], s[k][0], s[k][1], s[k][2]];
            let refv = [
                ref_out.fx[k], ref_out.fy[k], ref_out.fz[k], ref_out.cx[k], ref_out.cy[k], ref_out.cz[k],
                ref_springs[k][0], ref_springs[k][1], ref_springs[k][2],
            ];
            if simd.iter().any(|v| v.is_nan()) || simd != refv {
                return Err(format!("{name}: candidate {k}: force, lever, spring\n  simd {simd:?}\n  ref  {refv:?}"));
            }
        }
        let n = ref_tally.contacts;
        if tally.contacts != n
            || !sums_agree(tally.normal_energy, ref_tally.normal_energy, n)
            || !sums_agree(tally.spring_energy, ref_tally.spring_energy, n)
            || !sums_agree(tally.tangential_damping_loss, ref_tally.tangential_damping_loss, n)
        {
            return Err(format!("{name}: tally {tally:?}\n  reference {ref_tally:?}"));
        }
    }
    Ok((ref_tally, ref_springs, ref_out))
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
    let mut scene = Scene::new(1e-8, 1e-6, mats.clone());
    scene.damping = DampingMode::Paper;
    let laws = (0..m * m).map(|ab| pair_law(&scene, ab / m, ab % m)).collect();
    (mats, LawTable { materials: m, laws })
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
/// `μ (4/3 Y*) δ / (8 G*)` (where `|F_t| = μ k_n δ` for a spring alone), in a random
/// direction (not in the tangent plane, so the rotation acts), one time in eight along `n`.
fn candidates(g: &mut Rng, len: usize, mats: &[Material], laws: &LawTable) -> (Particles, Vec<u32>, Vec<u32>, Vec<Vec3>) {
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
            let (r, m) = (between(g, 0.5e-3, 2e-3), (uniform(g) * mats.len() as f64) as usize % mats.len());
            add_particle(g, &mut p, x, r, m)
        };
        let (ri, mi) = (p.radius[i as usize], p.material[i as usize] as usize);
        let (rj, mj) = (between(g, 0.5e-3, 2e-3), (uniform(g) * mats.len() as f64) as usize % mats.len());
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
        let coulomb = law.friction * (4.0 / 3.0 * law.youngs_modulus) * (sum - d).max(0.0) / (8.0 * law.shear_modulus);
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

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    /// Random candidate lists of every length 0..40 (every tail length of 4 and 8 lanes),
    /// mixed materials, contacts and non-contacts, springs at and beyond the Coulomb limit.
    #[test]
    fn random_candidates(len in 0usize..40, seed in any::<u64>(), dt_kind in 0u32..4) {
        let mut g = rng(seed);
        let (mats, laws) = materials(&mut g);
        let (p, pair_i, pair_j, springs) = candidates(&mut g, len, &mats, &laws);
        let dt = match dt_kind { 0 => 0.0, 1 => 1e-9, 2 => 1e-8, _ => between(&mut g, 1e-9, 1e-6) };
        let mut scratch = SimdScratch::default();
        if let Err(e) = compare(&p, &pair_i, &pair_j, &laws, &springs, dt, &mut scratch) {
            return Err(TestCaseError::fail(e));
        }
    }
}

/// The same scratch serves lists of changing length and content (no stale state).
#[test]
fn scratch_is_reusable() {
    let mut g = rng(11);
    let mut scratch = SimdScratch::default();
    for len in [37, 0, 5, 80, 1, 16, 33] {
        let (mats, laws) = materials(&mut g);
        let (p, pair_i, pair_j, springs) = candidates(&mut g, len, &mats, &laws);
        compare(&p, &pair_i, &pair_j, &laws, &springs, 1e-8, &mut scratch).unwrap();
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
    let (tally, s, out) = compare(&p, &pair_i, &pair_j, &laws, &springs, 1e-8, &mut SimdScratch::default()).unwrap();
    assert_eq!(tally.contacts, 9);
    assert!(s.iter().all(|s| *s == [0.0; 3]) && out.fx.iter().all(|f| *f == 0.0));
}

/// A 3000-ball FCC packing (gap 0.5 %, jitter 0.2 %) in a converging flow (strain rate
/// 1800/s, so neighbours approach at about 5 m/s) with ±2 m/s noise and spins of up to
/// 2·10⁴ rad/s, stepped 600 steps by the world so that contacts exist and slide; then 100
/// more velocity-Verlet steps on the world's pair list with each SIMD kernel and with the
/// reference in lockstep (each with its own particles and springs, the springs starting
/// from zero), comparing every step as in [`compare`] and the particles after it bitwise.
#[test]
fn dense_packing() {
    let r = 1e-3;
    let mut scene = Scene::new(1e-8, 1e-6, vec![Material::steel()]);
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
    let mut states: Vec<(Particles, Vec<Vec3>)> = KERNELS.iter().map(|_| reference_state.clone()).collect();
    let mut scratch = SimdScratch::default();
    let (mut max_contacts, mut max_sliding, mut max_loaded) = (0, 0, 0);
    let mut out = PairForces::default();
    for step in 0..steps {
        let (rp, rs) = &mut reference_state;
        advance(rp, &mut |p| {
            // Every kernel agrees with the reference on this state (before it advances).
            let (tally, _, _) =
                compare(p, &first, &second, &laws, rs, dt, &mut scratch).unwrap_or_else(|e| panic!("step {step}: {e}"));
            max_contacts = max_contacts.max(tally.contacts);
            reference::pair_forces(p, &first, &second, &laws, rs, dt, &mut out);
            reference::accumulate_pairs(p, &csr.offsets, &csr.entries, &out);
            // Sliding contacts: |F_t| = |n × F_t| = |c| at the Coulomb limit μ F_n.
            let sliding = (0..first.len())
                .filter(|&k| {
                    let (i, j) = (first[k] as usize, second[k] as usize);
                    let r = sub(p.position(i), p.position(j));
                    let n = scale(r, 1.0 / norm(r));
                    let f_n = dot([out.fx[k], out.fy[k], out.fz[k]], n);
                    out.in_contact[k] && f_n > 0.0 && norm([out.cx[k], out.cy[k], out.cz[k]]) >= mu * f_n * (1.0 - 1e-9)
                })
                .count();
            max_sliding = max_sliding.max(sliding);
        });
        max_loaded = max_loaded.max(rs.iter().filter(|s| **s != [0.0; 3]).count());
        for ((name, kernel), (p, s)) in KERNELS.iter().zip(states.iter_mut()) {
            advance(p, &mut |p| {
                kernel(p, &first, &second, &laws, s, dt, &mut scratch, &mut out);
                reference::accumulate_pairs(p, &csr.offsets, &csr.entries, &out);
            });
            assert!(*s == reference_state.1, "{name}: springs differ after step {step}");
            assert!(*p == reference_state.0, "{name}: particles differ after step {step}");
        }
    }
    eprintln!(
        "dense packing: {} candidates; at most {max_contacts} contacts, {max_loaded} loaded springs, {max_sliding} sliding",
        first.len()
    );
    assert!(2 * max_contacts > first.len(), "too few contacts");
    assert!(2 * max_loaded > first.len() && 10 * max_sliding > max_contacts, "too few loaded or sliding springs");
}
