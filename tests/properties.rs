//! Property tests of whole trajectories (issue 7): random small scenes built with the library
//! API, stepped by the world with its default fast paths (SIMD kernel, skin list, contact
//! horizons), checked at every step against bounds derived from the model and from the
//! rounding of the code (`proofs/` has the lemmas the bounds quote). Each property states its
//! tolerance and where it comes from; none is fitted to the measured values.
//!
//! Properties: the mechanical energy of frictionless scenes never exceeds its initial value
//! by more than velocity Verlet's excess, and the dashpot loss never decreases beyond its
//! rounding; frictional contacts release no energy; linear momentum (any law) and angular
//! momentum (μ = 0) of free clusters are conserved to a rounding bound accumulated step by
//! step; mirrored, rotated and relabelled scenes give the same trajectory bit for bit until
//! a particle's pair forces are summed in an order-sensitive way, and within the
//! summation-order bound there; the Coulomb limit holds for every pair contact at every
//! step; grazing passes just inside `R_i + R_j` touch and just outside do not; diagnostics,
//! horizons, lane widths and threads change no bit. One documented failure of the model is
//! an ignored test (`strongly_damped_oblique_pass_gains_no_energy`).
//!
//! The scenes: 2 to 9 balls of R = 0.9–1.1 mm steel on the sites of a 2×2×2 cubic lattice of
//! spacing 2.35 mm (gaps of 0.15 mm or more), or on its corners and centre (spacing 2.83 mm),
//! jittered by up to ±0.03 mm per axis (so that no two touch), thrown towards the lattice
//! centre at 0.5–2 m/s plus up to ±1 m/s per axis, spinning at up to ±2000 rad/s per axis
//! (surface speeds like the translational ones), e = 1 in half of the scenes, optionally
//! inside a fixed box of six planes 0.1 mm from the outer balls. The time step resolves the
//! stiffest contact the energy allows (`Setup::new`). Cases are few (`CASES`,
//! `THREAD_CASES`) and every scene runs for 0.4 ms (about 20 000 steps, up to 15
//! collisions), so that the file takes about 10 s in `cargo test --release`. Shrinking
//! removes balls and brings the jitters, extra velocities and spins towards zero, so a
//! failure shrinks towards a small, plain scene.

use granula::kernels::material::{effective_youngs_modulus, sphere_mass};
use granula::kernels::reference::{pair_kinematics, LawTable};
use granula::kernels::simd::Width;
use granula::kernels::hertz_mindlin::hertz_mindlin;
use granula::kernels::vec3::{add, cross, dot, norm, scale, sub, Vec3};
use granula::scene::{Material, Scene, WallKind};
use granula::world::{law_table, World, WorldOptions};
use proptest::prelude::*;

/// Unit roundoff of f64, `2⁻⁵³`.
const U: f64 = f64::EPSILON / 2.0;

/// Random cases per property: each runs one or more worlds for ~20 000 steps.
const CASES: u32 = 24;

const YOUNGS_MODULUS: f64 = 200e9;
const POISSON_RATIO: f64 = 0.3;
const DENSITY: f64 = 7800.0;
/// Largest radius, m, the lattice spacing (largest diameter plus a 0.15 mm gap), m, and the
/// largest jitter per axis, m: two neighbours are at least
/// `SPACING − 2 sqrt(3) JITTER = 2.246 mm > 2 R_MAX` apart.
const R_MAX: f64 = 1.1e-3;
const SPACING: f64 = 2.0 * R_MAX + 0.15e-3;
const JITTER: f64 = 0.03e-3;
/// Each scene runs this long, s.
const DURATION: f64 = 4e-4;
/// Time steps per `1/ω` of the stiffest contact (see `Setup::new`).
const STEPS_PER_OMEGA: f64 = 50.0;
/// Smallest restitution of the frictional energy properties: below about e = 0.4 the model's
/// tangential law gains kinetic energy in oblique contacts
/// (`strongly_damped_oblique_pass_gains_no_energy`).
const MIN_FRICTIONAL_RESTITUTION: f64 = 0.5;

/// One ball of a cluster.
#[derive(Clone, Debug)]
struct Ball {
    radius: f64,
    /// Offset from the lattice site, m.
    jitter: Vec3,
    /// Speed towards the lattice centre, m/s.
    inflow: f64,
    /// Added velocity, m/s.
    extra: Vec3,
    spin: Vec3,
}

/// A random scene: balls on lattice sites `0..balls.len()`, with `centre` the last one at the
/// centre of the cube instead (the lattice then widened so that it clears the corners), one
/// material, optional box.
#[derive(Clone, Debug)]
struct Cluster {
    balls: Vec<Ball>,
    centre: bool,
    restitution: f64,
    friction: f64,
    walls: bool,
}

impl Cluster {
    /// Lattice spacing: the corners are `SPACING sqrt(3)/2` from the centre, so with a centre
    /// ball the spacing grows to keep a gap of 0.15 mm or more there too.
    fn spacing(&self) -> f64 {
        if self.centre {
            (2.0 * R_MAX + 0.15e-3 + 2.0 * 3f64.sqrt() * JITTER) / (3f64.sqrt() / 2.0)
        } else {
            SPACING
        }
    }
}

fn vec3(half_width: f64) -> impl Strategy<Value = Vec3> {
    [-half_width..half_width, -half_width..half_width, -half_width..half_width]
}

fn ball() -> impl Strategy<Value = Ball> {
    (0.9e-3..R_MAX, vec3(JITTER), 0.5..2.0, vec3(1.0), vec3(2000.0))
        .prop_map(|(radius, jitter, inflow, extra, spin)| Ball { radius, jitter, inflow, extra, spin })
}

/// Clusters of `2..=max_balls` balls (at most 8 corners and the centre) with friction drawn
/// from `friction`, restitution from `e_min` to 1 (1 in half of the scenes: there velocity
/// Verlet's excess is not masked by damping); walls if `walls` allows them (`None`: either).
fn cluster(max_balls: usize, friction: impl Strategy<Value = f64>, e_min: f64, walls: Option<bool>) -> impl Strategy<Value = Cluster> {
    let walls = match walls {
        Some(w) => Just(w).boxed(),
        None => any::<bool>().boxed(),
    };
    let restitution = prop_oneof![Just(1.0), e_min..1.0f64];
    (prop::collection::vec(ball(), 2..=max_balls), any::<bool>(), restitution, friction, walls)
        .prop_map(|(mut balls, centre, restitution, friction, walls)| {
            // Eight corners, and the centre.
            balls.truncate(if centre { 9 } else { 8 });
            Cluster { balls, centre, restitution, friction, walls }
        })
}

/// The scene of a cluster and the scales the bounds use.
struct Setup {
    scene: Scene,
    laws: LawTable,
    /// Initial energy (kinetic; no contact at the start), J.
    e0: f64,
    /// Largest contact stiffness `dF/dδ` any contact can reach, and the smallest mass.
    stiffness: f64,
    m_min: f64,
}

impl Setup {
    /// The time step: no contact can hold more than the initial energy `e0` (up to the
    /// properties tested here), so no overlap exceeds `δ_max` with `8/15 Y* sqrt(R*) δ_max^(5/2)
    /// = e0`, and no contact is stiffer than `k_max = 2 Y* sqrt(R* δ_max)` (`dF/dδ` of Hertz),
    /// taken for the largest `R*` (a wall's, the largest radius). Δt is
    /// `1/(STEPS_PER_OMEGA ω)` with `ω² = k_max / m*_min`, `m*_min` half the smallest mass: at
    /// least 50 steps per `1/ω` of any contact.
    fn new(c: &Cluster) -> Setup {
        let mut scene = Scene::new(1.0, DURATION, vec![Material::new("steel", YOUNGS_MODULUS, POISSON_RATIO, DENSITY, c.restitution, c.friction)]);
        scene.skin = 0.1e-3;
        let spacing = c.spacing();
        let centre = [0.5 * spacing; 3];
        for (k, b) in c.balls.iter().enumerate() {
            let at_centre = c.centre && k + 1 == c.balls.len();
            let site = if at_centre { centre } else { [(k & 1) as f64, (k >> 1 & 1) as f64, (k >> 2 & 1) as f64].map(|s| s * spacing) };
            let position = add(site, b.jitter);
            let inward = sub(centre, position);
            // The centre ball moves by its extra velocity only.
            let velocity = if at_centre { b.extra } else { add(scale(inward, b.inflow / norm(inward)), b.extra) };
            let id = scene.add_particle(0, b.radius, position, velocity);
            scene.particles[id].angular_velocity = b.spin;
        }
        if c.walls {
            // 0.1 mm beyond the outermost possible ball surface on each side.
            let (lo, hi) = (-R_MAX - JITTER - 0.1e-3, spacing + R_MAX + JITTER + 0.1e-3);
            for d in 0..3 {
                let (mut point, mut normal) = ([0.0; 3], [0.0; 3]);
                point[d] = lo;
                normal[d] = 1.0;
                scene.add_wall(&format!("low{d}"), WallKind::Plane { point, normal }, 0);
                point[d] = hi;
                normal[d] = -1.0;
                scene.add_wall(&format!("high{d}"), WallKind::Plane { point, normal }, 0);
            }
        }
        let mut e0 = 0.0;
        let (mut m_min, mut r_max) = (f64::INFINITY, 0.0f64);
        for p in &scene.particles {
            let m = sphere_mass(p.radius, DENSITY);
            m_min = m_min.min(m);
            r_max = r_max.max(p.radius);
            e0 += 0.5 * m * dot(p.velocity, p.velocity) + 0.2 * m * p.radius * p.radius * dot(p.angular_velocity, p.angular_velocity);
        }
        let y = effective_youngs_modulus(YOUNGS_MODULUS, POISSON_RATIO, YOUNGS_MODULUS, POISSON_RATIO);
        // dF/dδ = 2 Y* sqrt(R* δ_max) grows with R* (as R*^(1/5) at fixed energy).
        let r_star = r_max;
        let peak = (15.0 * e0 / (8.0 * y * r_star.sqrt())).powf(0.4);
        let stiffness = 2.0 * y * (r_star * peak).sqrt();
        scene.dt = 1.0 / (STEPS_PER_OMEGA * (stiffness / (0.5 * m_min)).sqrt());
        scene.validate().expect("a valid scene");
        let laws = law_table(&scene);
        Setup { scene, laws, e0, stiffness, m_min }
    }

    /// Velocity Verlet's energy excess per collision, relative to the energy involved (at
    /// most `e0`), for contacts on a particle with at most `z` simultaneous contacts. For a
    /// linear contact of frequency ω, velocity Verlet conserves
    /// `H̃ = E − (ωΔt)²/4 · V` exactly, so with `x = (ωΔt)²/4`, `E ≤ H̃ / (1 − x)`: starting out
    /// of contact (`H̃ = E`) the energy exceeds its initial value by at most `x/(1 − x)` of it
    /// (for the Hertz law, with ω the frequency at the deepest overlap, a head-on collision
    /// reaches about a third of that: computed while writing this test, 0.30–0.33 for 10 to
    /// 100 steps per collision). Contact starts and ends break `H̃`'s conservation,
    /// so the excess may remain after each collision: the bound is charged per collision.
    /// Several contacts on a particle raise the frequency: by Gershgorin's theorem the
    /// largest eigenvalue of `M⁻¹K` is at most `2 z k_max / m_min`.
    fn verlet_excess(&self, z: usize) -> f64 {
        let omega2 = 2.0 * z.max(1) as f64 * self.stiffness / self.m_min;
        let x = omega2 * self.scene.dt * self.scene.dt / 4.0;
        x / (1.0 - x)
    }
}

/// Position, velocity, spin, force and torque of each particle by stable id.
fn state(w: &World) -> Vec<[f64; 15]> {
    let p = &w.particles;
    let mut s = vec![[0.0; 15]; p.len()];
    for k in 0..p.len() {
        s[p.id[k] as usize] = [
            p.x[k], p.y[k], p.z[k], p.vx[k], p.vy[k], p.vz[k], p.wx[k], p.wy[k], p.wz[k], p.fx[k], p.fy[k], p.fz[k], p.tx[k], p.ty[k], p.tz[k],
        ];
    }
    s
}

fn row(s: &[f64; 15], at: usize) -> Vec3 {
    [s[at], s[at + 1], s[at + 2]]
}

const X: usize = 0;
const V: usize = 3;
const W: usize = 6;
const F: usize = 9;
const T: usize = 12;

/// The in-contact pairs of the last force evaluation: stable ids `(i, j)` and the force on `i`.
fn contacts_by_id(w: &World) -> Vec<(usize, usize, Vec3)> {
    let (first, second, f) = w.pair_contacts();
    let id = &w.particles.id;
    (0..first.len())
        .filter(|&k| f.in_contact[k])
        .map(|k| (id[first[k] as usize] as usize, id[second[k] as usize] as usize, [f.fx[k], f.fy[k], f.fz[k]]))
        .collect()
}

/// `(1 + u)^(m−1) − 1`, the rounding constant of a sum of `m` terms started at +0
/// (`newton_sum_step`), bounded by `1.01 (m − 1) u` for `m u ≤ 0.01`.
fn sum_constant(m: usize) -> f64 {
    1.01 * m.saturating_sub(1) as f64 * U
}

/// Per particle (by id): the number of in-contact pair partners `M` and the sum of the pair
/// force magnitudes `Σ |P|`; their sums are within `c(M) Σ |P|` of the exact sums per
/// component (`newton_total_csr`, per slot).
fn partners(n: usize, pairs: &[(usize, usize, Vec3)]) -> Vec<(usize, f64)> {
    let mut out = vec![(0usize, 0.0f64); n];
    for &(i, j, f) in pairs {
        for k in [i, j] {
            out[k].0 += 1;
            out[k].1 += norm(f);
        }
    }
    out
}

/// Mechanical energy `K + Σ 2/5 k_n δ²` (kinetic plus the Hertz potential of every pair and
/// plane-wall contact; the tangential springs are left out: see `frictionless_energy_never_increases`).
fn mechanical_energy(w: &World, s: &Setup) -> f64 {
    let p = &w.particles;
    let mut e = 0.0;
    for k in 0..p.len() {
        e += 0.5 * p.mass[k] * dot(p.velocity(k), p.velocity(k)) + 0.5 / p.inv_inertia[k] * dot(p.angular_velocity(k), p.angular_velocity(k));
    }
    let y = s.laws.get(0, 0).youngs_modulus;
    let (first, second, f) = w.pair_contacts();
    for k in 0..first.len() {
        let (i, j) = (first[k] as usize, second[k] as usize);
        let overlap = p.radius[i] + p.radius[j] - norm(sub(p.position(i), p.position(j)));
        if f.in_contact[k] && overlap > 0.0 {
            let r_star = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
            e += 0.4 * (4.0 / 3.0 * y * (r_star * overlap).sqrt()) * overlap * overlap;
        }
    }
    for (k, overlap) in wall_overlaps(w, &s.scene) {
        e += 0.4 * (4.0 / 3.0 * y * (p.radius[k] * overlap).sqrt()) * overlap * overlap;
    }
    e
}

/// `(slot, overlap)` of every particle–plane contact.
fn wall_overlaps(w: &World, scene: &Scene) -> Vec<(usize, f64)> {
    let p = &w.particles;
    let mut out = Vec::new();
    for wall in &scene.walls {
        if let WallKind::Plane { point, normal } = wall.kind {
            for k in 0..p.len() {
                let overlap = p.radius[k] - dot(sub(p.position(k), point), normal);
                if overlap > 0.0 {
                    out.push((k, overlap));
                }
            }
        }
    }
    out
}

/// Tracks contact starts (pairs and walls, by stable id) and the most contacts any particle
/// had at once.
#[derive(Default)]
struct Collisions {
    touching: Vec<(usize, usize)>,
    started: usize,
    z_max: usize,
}

impl Collisions {
    fn update(&mut self, w: &World, scene: &Scene) {
        let id = &w.particles.id;
        let mut now: Vec<(usize, usize)> = contacts_by_id(w).iter().map(|&(i, j, _)| (i.min(j), i.max(j))).collect();
        let n = w.particles.len();
        // Walls as partners n, n+1, ...: (id, n + wall index).
        for (wall_index, wall) in scene.walls.iter().enumerate() {
            if let WallKind::Plane { point, normal } = wall.kind {
                for (k, &id) in id.iter().enumerate() {
                    if w.particles.radius[k] - dot(sub(w.particles.position(k), point), normal) > 0.0 {
                        now.push((id as usize, n + wall_index));
                    }
                }
            }
        }
        let mut per_particle = vec![0usize; n];
        for &(a, b) in &now {
            per_particle[a] += 1;
            if b < n {
                per_particle[b] += 1;
            }
        }
        self.z_max = self.z_max.max(per_particle.into_iter().max().unwrap_or(0));
        self.started += now.iter().filter(|c| !self.touching.contains(c)).count();
        self.touching = now;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// μ = 0, any 0 < e ≤ 1, fixed walls, no gravity: the mechanical energy `K + V_n`
    /// (kinetic plus Hertz normal potential) never exceeds its initial value by more than
    /// velocity Verlet's excess, `Setup::verlet_excess` per collision begun (plus one), and
    /// the dashpot loss `dissipated_damping` never decreases by more than its own rounding
    /// and turning-point allowance (see `damping_decrease_bound`).
    ///
    /// Why not `K + Energy::elastic`: with damping, the model's reset spring of a sliding
    /// contact holds `ξ = −c_t v_t / k_t`, and `elastic` counts its energy
    /// `½ k_t |ξ|² = ½ γ_t² m* |v_t|²`, which with μ = 0 never acts (the next trial force slides
    /// again and is zeroed) and is returned to `dissipated_friction` when the contact ends:
    /// `K + elastic` then exceeds `e0` by up to 18 % (e = 0.37, balanced by a negative
    /// `dissipated_friction`), without any energy gained by the particles. And why μ = 0:
    /// with friction the incremental spring at fixed ξ with `k_t ∝ sqrt(δ)` feeds
    /// `½ |ξ|² dk_t` into the particles while δ grows (Mindlin's law with a varying normal
    /// load is not conservative): `K + V_n` then exceeds `e0` during contacts by up to 0.6 %
    /// (measured), far beyond velocity Verlet's excess. What friction must not do is leave
    /// the particles with more energy after the contacts: `frictional_contacts_release_no_energy`.
    #[test]
    fn frictionless_energy_never_increases(c in cluster(9, Just(0.0), 0.1, None)) {
        let s = Setup::new(&c);
        let mut w = World::new(&s.scene);
        let mut collisions = Collisions::default();
        let mut damping = w.energy().dissipated_damping;
        let mut decrease_allowance = damping_decrease_bound(&w, &s);
        let (mut worst, mut worst_fall) = (0.0f64, 0.0f64);
        for step in 0..s.scene.steps() {
            w.step();
            collisions.update(&w, &s.scene);
            let e = mechanical_energy(&w, &s);
            let excess = (collisions.started + 1) as f64 * s.verlet_excess(collisions.z_max);
            prop_assert!(e <= s.e0 * (1.0 + excess), "step {step}: K + V_n = {e:e} J exceeds e0 = {:e} J by more than {excess:e} of it ({} collisions)", s.e0, collisions.started);
            worst = worst.max((e / s.e0 - 1.0) / excess);
            let next = damping_decrease_bound(&w, &s);
            let now = w.energy().dissipated_damping;
            // The trapezoid adds ½ (d_n + d_(n+1)) per step: half of each step's allowance.
            let allowed = 0.5 * (decrease_allowance + next);
            prop_assert!(now >= damping - allowed, "step {step}: dissipated_damping fell from {damping:e} to {now:e} J (allowed {allowed:e} J)");
            if now < damping {
                worst_fall = worst_fall.max((damping - now) / allowed);
            }
            (damping, decrease_allowance) = (now, next);
        }
        println!(
            "{} balls, e = {:.2}, walls {}: {} collisions, z_max {}, largest excess {worst:.2e} of the bound, largest fall of dissipated_damping {worst_fall:.2e} of its allowance, dissipated {:.1} %",
            c.balls.len(), c.restitution, c.walls, collisions.started, collisions.z_max, 100.0 * w.energy().dissipated_damping / s.e0
        );
    }
}

/// How far one step's dashpot-loss term `d = −(f·n − k_n δ) v_n Δt` of the energy ledger
/// (`reference::pair_power` and `wall_power` on the full-step velocities) can fall below 0
/// for μ = 0, summed over the contacts. The force was computed with the half-step velocity:
/// `f·n − k_n δ = −c_n v_n½ + ρ` (unclipped) or `−k_n δ + ρ` (clipped at `F_n = 0`, which needs
/// `v_n½ > 0`), where ρ is the rounding of `f = fl(n F_n)` and of the ledger's `f·n`: with
/// `|n|² = 1 ± 14u` and three roundings, `|ρ| ≤ 20u F_n`. So `d < 0` only (a) at a turning
/// point, `v_n½ v_n < 0`, where `|v_n½ v_n| ≤ Δv²/4` (`Δv` the change of the normal relative
/// velocity over the second half kick, at most `h (|F_i|/m_i + |F_j|/m_j)` as μ = 0 leaves no
/// torque), by at most `c_n Δv²/4 · Δt`; (b) clipped with `v_n < 0`, `|v_n| ≤ Δv`, by at most
/// `k_n δ Δv Δt`; (c) by the rounding, at most `20u F_n |v_n| Δt` with
/// `F_n ≤ k_n δ + c_n (|v_n| + Δv)`. A wall is a partner of infinite mass.
fn damping_decrease_bound(w: &World, s: &Setup) -> f64 {
    let p = &w.particles;
    let law = s.laws.get(0, 0);
    let dt = s.scene.dt;
    let h = 0.5 * dt;
    let term = |overlap: f64, r_star: f64, m_star: f64, v_n: f64, dv: f64| {
        let k_n = 4.0 / 3.0 * law.youngs_modulus * (r_star * overlap).sqrt();
        let c_n = law.gamma_n.abs() * (k_n * m_star).sqrt();
        let f_n = k_n * overlap + c_n * (v_n.abs() + dv);
        (c_n * dv * dv / 4.0 + k_n * overlap * dv + 20.0 * U * f_n * v_n.abs()) * dt
    };
    let mut total = 0.0;
    let (first, second, f) = w.pair_contacts();
    for k in 0..first.len() {
        let (i, j) = (first[k] as usize, second[k] as usize);
        let r = sub(p.position(i), p.position(j));
        let overlap = p.radius[i] + p.radius[j] - norm(r);
        if !f.in_contact[k] || overlap <= 0.0 {
            continue;
        }
        let n = scale(r, 1.0 / norm(r));
        let v_n = dot(sub(p.velocity(i), p.velocity(j)), n);
        let dv = h * (norm(p.force(i)) * p.inv_mass[i] + norm(p.force(j)) * p.inv_mass[j]);
        let r_star = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
        let m_star = p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]);
        total += term(overlap, r_star, m_star, v_n, dv);
    }
    for wall in &s.scene.walls {
        if let WallKind::Plane { point, normal } = wall.kind {
            for k in 0..p.len() {
                let overlap = p.radius[k] - dot(sub(p.position(k), point), normal);
                if overlap > 0.0 {
                    let dv = h * norm(p.force(k)) * p.inv_mass[k];
                    total += term(overlap, p.radius[k], p.mass[k], dot(p.velocity(k), normal), dv);
                }
            }
        }
    }
    // The sums above are rounded too, and the allowance only needs to be an upper bound:
    // 1 % more covers their few-ulp rounding many times over.
    1.01 * total
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// μ up to 1, 0.5 ≤ e ≤ 1, spinning balls, fixed walls: whenever no contact is active,
    /// the kinetic energy (translational and rotational) is at most its initial value plus
    /// velocity Verlet's excess per collision (`Setup::verlet_excess`; the tangential law
    /// gets no allowance: a net gain from it over a contact is what this property excludes,
    /// the "sphere never leaves with more kinetic energy than it came with" of issue 7).
    /// Not below e = 0.5: with strong damping the model's law does gain energy in oblique
    /// frictional contacts (`strongly_damped_oblique_pass_gains_no_energy`, ignored).
    #[test]
    fn frictional_contacts_release_no_energy(c in cluster(9, 0.0..=1.0f64, MIN_FRICTIONAL_RESTITUTION, None)) {
        let s = Setup::new(&c);
        let mut w = World::new(&s.scene);
        let mut collisions = Collisions::default();
        let mut worst = 0.0f64;
        for step in 0..s.scene.steps() {
            w.step();
            collisions.update(&w, &s.scene);
            if !collisions.touching.is_empty() {
                continue;
            }
            let e = w.energy();
            let kinetic = e.kinetic_translational + e.kinetic_rotational;
            let excess = (collisions.started + 1) as f64 * s.verlet_excess(collisions.z_max);
            prop_assert!(kinetic <= s.e0 * (1.0 + excess), "step {step}: K = {kinetic:e} J with no contact exceeds e0 = {:e} J by more than {excess:e} of it ({} collisions)", s.e0, collisions.started);
            worst = worst.max((kinetic / s.e0 - 1.0) / excess);
        }
        println!(
            "{} balls, e = {:.2}, mu = {:.2}, walls {}: {} collisions, largest excess {worst:.2e} of the bound, final K {:.3} e0",
            c.balls.len(), c.restitution, c.friction, c.walls, collisions.started, { let e = w.energy(); (e.kinetic_translational + e.kinetic_rotational) / s.e0 }
        );
    }
}

/// Per particle by id: mass, |x|, |v|, |F|, |T|, and the in-contact pair forces by id.
struct Snapshot {
    state: Vec<[f64; 15]>,
    mass: Vec<f64>,
    inertia: Vec<f64>,
    pairs: Vec<(usize, usize, Vec3)>,
}

impl Snapshot {
    fn of(w: &World) -> Snapshot {
        let p = &w.particles;
        let n = p.len();
        let (mut mass, mut inertia) = (vec![0.0; n], vec![0.0; n]);
        for k in 0..n {
            mass[p.id[k] as usize] = p.mass[k];
            inertia[p.id[k] as usize] = 1.0 / p.inv_inertia[k];
        }
        Snapshot { state: state(w), mass, inertia, pairs: contacts_by_id(w) }
    }

    /// `Σ m v` summed in id order, and its rounding bound `1.01 N u Σ m |v|` (one product and
    /// N − 1 additions per component; as a vector, the norm of the componentwise bounds).
    fn momentum(&self) -> (Vec3, f64) {
        let (mut total, mut size) = ([0.0; 3], 0.0);
        for (s, &m) in self.state.iter().zip(&self.mass) {
            total = add(total, scale(row(s, V), m));
            size += m * norm(row(s, V));
        }
        (total, 1.01 * self.state.len() as f64 * U * size)
    }

    /// `L = Σ (m x × v + I ω)` summed in id order, and its rounding bound: each orbital term
    /// has two products and a difference per component and the product by m
    /// (`≤ 3.02u sqrt(2) m |x| |v|`), each spin term two roundings (`I = 1/inv_inertia`, `I ω`),
    /// and the 2N − 1 additions `1.01 (2N) u` of the magnitudes: `(5u + 2.02 N u) Σ (m|x||v| + I|ω|)`.
    fn angular_momentum(&self) -> (Vec3, f64) {
        let (mut total, mut size) = ([0.0; 3], 0.0);
        for ((s, &m), &i) in self.state.iter().zip(&self.mass).zip(&self.inertia) {
            let (x, v, w) = (row(s, X), row(s, V), row(s, W));
            total = add(total, add(scale(cross(x, v), m), scale(w, i)));
            size += m * norm(x) * norm(v) + i * norm(w);
        }
        (total, (5.0 + 2.02 * self.state.len() as f64) * U * size)
    }
}

/// Rounding bound on the change of linear momentum over one step from `a` to `b`
/// (velocity Verlet: half kick with F(a), drift, half kick with F(b)). Per particle, a half
/// kick `v' = fl(v + fl(fl(F · inv_m) h))` changes `m v` by `F h` up to
/// `((1+u)³ − 1) |F| h + u/(1−u) m |v'|` (the rounding of `inv_m = fl(1/m)`, of the two products
/// and of the addition): `3.01u h |F| + 1.01u m |v'|`. The forces themselves add up to
/// `|Σ F| ≤ 2 c(M) Σ_pairs |P|` (`newton_total_csr`, with `accumulation_range_order` for the
/// world's accumulation; M the most partners of a particle). The half-step velocity is at
/// most `|v| + 1.01 h |F| / m`.
fn momentum_step_bound(a: &Snapshot, b: &Snapshot, h: f64) -> f64 {
    let newton = |s: &Snapshot| {
        let per = partners(s.state.len(), &s.pairs);
        let m = per.iter().map(|p| p.0).max().unwrap_or(0);
        2.0 * sum_constant(m) * s.pairs.iter().map(|p| norm(p.2)).sum::<f64>()
    };
    let mut bound = h * (newton(a) + newton(b));
    for k in 0..a.state.len() {
        let m = a.mass[k];
        let (fa, fb) = (norm(row(&a.state[k], F)), norm(row(&b.state[k], F)));
        let half = norm(row(&a.state[k], V)) + 1.01 * h * fa / m;
        bound += 3.01 * U * h * (fa + fb) + 1.01 * U * m * (half + norm(row(&b.state[k], V)));
    }
    bound
}

/// Rounding bound on the change of angular momentum over one step (μ = 0: central forces,
/// no torque: the frictionless kernel zeroes a sliding `F_t`, and a contact that does not
/// slide with μ = 0 has `|F_t|² = 0`, components below 1.5e-162 N, whose torques are far below
/// every term here). Exactly, with the rounded kicks and drift
/// (`v½ = v + hF/m + e1`, `x' = x + Δt v½ + e_x`, `v'' = v½ + hF'/m + e2`):
/// `ΔL = h Σ x × F + h Σ x' × F' + Σ m (x × e1 + e_x × v½ + x' × e2)`, with the
/// kick errors as in `momentum_step_bound` and the drift error
/// `|e_x| ≤ u |v½| Δt + 1.01u |x'|` (`fl(x + fl(v½ Δt))`). `Σ_k x_k × F_k` is
/// `Σ_pairs r_p × P_p` plus `Σ_k x_k × (F_k − exact sum)`: the second at most
/// `Σ_k |x_k| c(M_k) Σ_(p∋k) |P_p|` (`newton_total_csr` per slot); the first vanishes in exact
/// arithmetic for a central force, and the kernel's `P = fl(n F_n)` with `n = fl(r_c fl(1/d))`
/// and `r_c = fl(x_i − x_j)` is parallel to `r` up to `|r × P| ≤ 6u |r| |P|` (two roundings
/// per component of `n F_n` and one of `r_c`).
fn angular_step_bound(a: &Snapshot, b: &Snapshot, h: f64) -> f64 {
    let torque_sum = |s: &Snapshot| -> f64 {
        let per = partners(s.state.len(), &s.pairs);
        let central: f64 = s.pairs.iter().map(|&(i, j, f)| 6.0 * U * norm(sub(row(&s.state[i], X), row(&s.state[j], X))) * norm(f)).sum();
        let sums: f64 = (0..s.state.len()).map(|k| norm(row(&s.state[k], X)) * sum_constant(per[k].0) * per[k].1).sum();
        central + sums
    };
    let mut bound = h * (torque_sum(a) + torque_sum(b));
    for k in 0..a.state.len() {
        let m = a.mass[k];
        let (xa, xb) = (norm(row(&a.state[k], X)), norm(row(&b.state[k], X)));
        let (fa, fb) = (norm(row(&a.state[k], F)), norm(row(&b.state[k], F)));
        let vb = norm(row(&b.state[k], V));
        let half = norm(row(&a.state[k], V)) + 1.01 * h * fa / m;
        let e1 = 3.01 * U * h * fa / m + 1.01 * U * half;
        let e2 = 3.01 * U * h * fb / m + 1.01 * U * vb;
        let ex = U * half * 2.0 * h + 1.01 * U * xb;
        bound += m * (xa * e1 + ex * half + xb * e2);
    }
    bound
}

/// A free cluster: no walls.
fn free_cluster(friction: impl Strategy<Value = f64>) -> impl Strategy<Value = Cluster> {
    cluster(9, friction, 0.1, Some(false))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// Linear momentum of a free cluster (friction and damping included: every pair force acts
    /// equally and oppositely) changes by no more than the accumulated rounding bound of the
    /// steps (`momentum_step_bound`) plus the rounding of the two measurements.
    #[test]
    fn free_cluster_conserves_linear_momentum(c in free_cluster(0.0..=1.0f64)) {
        let s = Setup::new(&c);
        let h = 0.5 * s.scene.dt;
        let mut w = World::new(&s.scene);
        let mut before = Snapshot::of(&w);
        let (p0, m0) = before.momentum();
        let (mut allowed, mut worst) = (0.0, 0.0f64);
        for step in 0..s.scene.steps() {
            w.step();
            let after = Snapshot::of(&w);
            allowed += momentum_step_bound(&before, &after, h);
            let (p, m) = after.momentum();
            // 1 + 1e-10 covers the rounding of accumulating `allowed` over ≤ 10⁵ steps.
            let bound = (allowed + m0 + m) * (1.0 + 1e-10);
            let change = norm(sub(p, p0));
            prop_assert!(change <= bound, "step {step}: |P − P0| = {change:e} kg m/s exceeds the rounding bound {bound:e}");
            worst = worst.max(change / bound);
            before = after;
        }
        println!("{} balls, mu = {:.2}: largest |P − P0| {worst:.2e} of the rounding bound", c.balls.len(), c.friction);
    }

    /// Angular momentum `Σ (m x × v + I ω)` of a frictionless free cluster changes by no more
    /// than the accumulated rounding bound (`angular_step_bound`). With friction the model's
    /// torques (lever `R_i`) give each contact the net torque `δ (−n × F_t)`, so L is not
    /// conserved by the model (tests/conservation.rs checks that defect): μ = 0 here.
    #[test]
    fn frictionless_free_cluster_conserves_angular_momentum(c in free_cluster(Just(0.0))) {
        let s = Setup::new(&c);
        let h = 0.5 * s.scene.dt;
        let mut w = World::new(&s.scene);
        let mut before = Snapshot::of(&w);
        let (l0, m0) = before.angular_momentum();
        let (mut allowed, mut worst) = (0.0, 0.0f64);
        for step in 0..s.scene.steps() {
            w.step();
            let after = Snapshot::of(&w);
            allowed += angular_step_bound(&before, &after, h);
            let (l, m) = after.angular_momentum();
            let bound = (allowed + m0 + m) * (1.0 + 1e-10);
            let change = norm(sub(l, l0));
            prop_assert!(change <= bound, "step {step}: |L − L0| = {change:e} kg m²/s exceeds the rounding bound {bound:e}");
            worst = worst.max(change / bound);
            before = after;
        }
        println!("{} balls: largest |L − L0| {worst:.2e} of the rounding bound, |L0| = {:.3e}", c.balls.len(), norm(l0));
    }
}

/// The exact transformations of a scene that the dynamics must commute with.
#[derive(Clone, Copy, Debug)]
enum Symmetry {
    /// `x → −x`: positions, velocities, forces and wall normals flip their x component,
    /// angular velocities and torques (pseudovectors) their y and z components.
    MirrorX,
    /// 90° about z, `(x, y, z) → (−y, x, z)` for vectors and pseudovectors alike. Negations
    /// and swaps are exact, and the code's sums of three components, `(a_x + a_y) + a_z`,
    /// only swap their first two terms, which addition does exactly (a rotation about x
    /// would reorder `(a_x + a_y) + a_z` into `(a_x + a_z) + a_y`: not bitwise).
    RotateZ,
    /// The same particles in another order (other stable ids).
    Relabel,
}

impl Symmetry {
    fn vector(self, v: Vec3) -> Vec3 {
        match self {
            Symmetry::MirrorX => [-v[0], v[1], v[2]],
            Symmetry::RotateZ => [-v[1], v[0], v[2]],
            Symmetry::Relabel => v,
        }
    }

    fn pseudovector(self, w: Vec3) -> Vec3 {
        match self {
            Symmetry::MirrorX => [w[0], -w[1], -w[2]],
            _ => self.vector(w),
        }
    }

    /// A state row transformed.
    fn row(self, s: &[f64; 15]) -> [f64; 15] {
        let mut out = [0.0; 15];
        for (at, pseudo) in [(X, false), (V, false), (W, true), (F, false), (T, true)] {
            let v = row(s, at);
            let v = if pseudo { self.pseudovector(v) } else { self.vector(v) };
            out[at..at + 3].copy_from_slice(&v);
        }
        out
    }
}

/// `scene` transformed by `symmetry`; particle `q` of the new scene is particle `order[q]`
/// of the old one (the identity unless relabelling).
fn transformed(scene: &Scene, symmetry: Symmetry, order: &[usize]) -> Scene {
    let mut out = scene.clone();
    out.particles = order.iter().map(|&k| scene.particles[k]).collect();
    for p in &mut out.particles {
        p.position = symmetry.vector(p.position);
        p.velocity = symmetry.vector(p.velocity);
        p.angular_velocity = symmetry.pseudovector(p.angular_velocity);
    }
    for w in &mut out.walls {
        if let WallKind::Plane { point, normal } = w.kind {
            w.kind = WallKind::Plane { point: symmetry.vector(point), normal: symmetry.vector(normal) };
        }
    }
    out.validate().expect("a transformed valid scene is valid");
    out
}

/// Value equality of every entry (bitwise up to the sign of zero: a negated `+0` is `−0`
/// where the transformed run may compute `+0`; no operation downstream distinguishes them,
/// `lanes_zero_sum`).
fn same(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x == y)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// A scene and its mirror image, its rotation by 90° about z, or a relabelling give the
    /// same trajectory: value-equal positions, velocities, spins, forces and torques (by
    /// stable id, transformed) after every step, and value-equal (transformed) wall forces
    /// for the mirror and the rotation. Every pair force is exactly antisymmetric and
    /// transforms exactly; what can differ is the storage order (Morton slots, and for a
    /// relabelling the cell order ties), hence the order in which a particle's pair forces are
    /// summed, and a sum of at most two terms after `+0` does not depend on it
    /// (`0 + a + b = 0 + b + a`). Relabelling also changes the rounding of the initial mean
    /// velocity, the frame of the contact horizons, which must change no bit
    /// (`horizon_rounding`). So the comparison is bitwise until the first force evaluation
    /// in which some particle has three or more pair contacts; at that step the positions
    /// must still be equal and each force and torque within the summation-order bound
    /// `2 c(M) Σ |P|` (both sums within `c(M) Σ |P|` of the exact one, `newton_total_csr`),
    /// plus the roundings after it (the wall terms added and, for the torque, the product by
    /// R): `4.04u (walls + 2)` of the magnitudes. The comparison stops there: from then on
    /// the trajectories may differ by rounding, amplified by the contact dynamics.
    #[test]
    fn symmetric_scenes_give_symmetric_trajectories(
        c in cluster(9, 0.0..=1.0f64, 0.1, None),
        symmetry in prop_oneof![Just(Symmetry::MirrorX), Just(Symmetry::RotateZ), Just(Symmetry::Relabel)],
        shuffle in any::<u64>(),
    ) {
        let s = Setup::new(&c);
        let n = s.scene.particles.len();
        // Relabelling: a shuffle from the seed (the identity for the other symmetries).
        let mut order: Vec<usize> = (0..n).collect();
        if let Symmetry::Relabel = symmetry {
            let mut g = shuffle | 1;
            for k in (1..n).rev() {
                g ^= g << 13;
                g ^= g >> 7;
                g ^= g << 17;
                order.swap(k, (g % (k as u64 + 1)) as usize);
            }
        }
        let mut new_id = vec![0; n];
        for (q, &k) in order.iter().enumerate() {
            new_id[k] = q;
        }
        let other = transformed(&s.scene, symmetry, &order);
        let (mut a, mut b) = (World::new(&s.scene), World::new(&other));
        let (mut bitwise_steps, mut order_sensitive) = (0, false);
        for step in 0..s.scene.steps() {
            a.step();
            b.step();
            let (sa, sb) = (state(&a), state(&b));
            let pairs = contacts_by_id(&a);
            let per = partners(n, &pairs);
            if per.iter().any(|p| p.0 >= 3) {
                // The first order-sensitive evaluation: same positions, forces within the bound.
                let walls = wall_overlaps(&a, &s.scene);
                let (first, second, f) = a.pair_contacts();
                let mut levers = vec![0.0; n];
                for k in 0..first.len() {
                    if f.in_contact[k] {
                        for slot in [first[k], second[k]] {
                            levers[a.particles.id[slot as usize] as usize] += norm([f.cx[k], f.cy[k], f.cz[k]]);
                        }
                    }
                }
                for k in 0..n {
                    let (x, y) = (symmetry.row(&sa[k]), sb[new_id[k]]);
                    // The positions were drifted before the forces (the second half kick after
                    // them already uses the forces that may differ).
                    prop_assert!(same(&x[X..X + 3], &y[X..X + 3]), "step {step}: particle {k}'s position differs before the order-sensitive sum");
                    let touching_walls = walls.iter().filter(|w| a.particles.id[w.0] as usize == k).count() as f64;
                    let c_m = sum_constant(per[k].0);
                    let (fa, fb) = (row(&x, F), row(&y, F));
                    let force_bound = 2.0 * c_m * per[k].1 + 4.04 * U * (touching_walls + 2.0) * norm(fa).max(norm(fb));
                    prop_assert!(norm(sub(fa, fb)) <= force_bound, "step {step}: particle {k}'s forces differ by {:e} N > {force_bound:e} N", norm(sub(fa, fb)));
                    let (ta, tb) = (row(&x, T), row(&y, T));
                    let radius = s.scene.particles[k].radius;
                    let torque_bound = radius * 2.0 * c_m * levers[k] * (1.0 + 2.0 * U) + 4.04 * U * (touching_walls + 2.0) * norm(ta).max(norm(tb)).max(radius * levers[k]);
                    prop_assert!(norm(sub(ta, tb)) <= torque_bound, "step {step}: particle {k}'s torques differ by {:e} N m > {torque_bound:e} N m", norm(sub(ta, tb)));
                }
                order_sensitive = true;
                break;
            }
            for k in 0..n {
                prop_assert!(same(&symmetry.row(&sa[k]), &sb[new_id[k]]), "{symmetry:?}, step {step}: particle {k} differs: {:?} vs {:?}", symmetry.row(&sa[k]), sb[new_id[k]]);
            }
            if !matches!(symmetry, Symmetry::Relabel) {
                // The wall sums run over the particles in id order: the same in both runs.
                let fa: Vec<f64> = a.wall_forces().iter().flat_map(|&f| symmetry.vector(f)).collect();
                let fb: Vec<f64> = b.wall_forces().iter().flatten().copied().collect();
                prop_assert!(same(&fa, &fb), "{symmetry:?}, step {step}: wall forces differ");
            }
            bitwise_steps += 1;
        }
        println!(
            "{symmetry:?}, {n} balls, centre {}, mu = {:.2}, walls {}: {bitwise_steps} of {} steps compared bitwise{}",
            c.centre, c.friction, c.walls, s.scene.steps(), if order_sensitive { ", then an order-sensitive sum within its bound" } else { "" }
        );
    }
}

/// The half-step velocities and spins (by stable id) that the force evaluation of the next
/// step will use: the first half kick `v + (F inv_m + g) h`, `ω + T inv_I h` of
/// `integrate::kick` / `spin_kick`, with the same operations (g = 0), so the same bits.
fn half_step(w: &World, h: f64) -> Vec<(Vec3, Vec3)> {
    let p = &w.particles;
    let mut out = vec![([0.0; 3], [0.0; 3]); p.len()];
    for k in 0..p.len() {
        let kick = |v: f64, f: f64| v + (f * p.inv_mass[k] + 0.0) * h;
        let spin = |w: f64, t: f64| w + t * p.inv_inertia[k] * h;
        out[p.id[k] as usize] = (
            [kick(p.vx[k], p.fx[k]), kick(p.vy[k], p.fy[k]), kick(p.vz[k], p.fz[k])],
            [spin(p.wx[k], p.tx[k]), spin(p.wy[k], p.ty[k]), spin(p.wz[k], p.tz[k])],
        );
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// The Coulomb limit holds at every step for every pair contact of random frictional,
    /// spinning clusters. The stored force is `f = fl(fl(n F_n) + F_t)`; the test recomputes
    /// the kernel's `F_n` bit for bit (`reference::pair_kinematics` on the positions of the
    /// evaluation with the half-step velocities replayed by `half_step`, then
    /// `hertz_mindlin(..).normal`, which does not depend on the spring) and takes
    /// `e = fl(f − fl(n F_n))`. Bound: the rounded cap gives `|F_t| ≤ fl(μ F_n) (1 + 5u)`
    /// (`coulomb_cap_rounding`, both branches); `|e − F_t| ≤ u/(1−u) (|e| + |f|)` (one rounding
    /// in the kernel's addition, one in the test's subtraction); the test's norms are within
    /// 4u (`horizon_distance_rounding`) and its products within u. Altogether
    /// `|e| ≤ fl(μ F_n) (1 + 12.2u) + 1.02u |f|`, checked as `(1 + 16u)` and `2u |f|` to cover the
    /// rounding of the right-hand side itself. Walls are left out: their contact forces are
    /// not visible from outside the world.
    #[test]
    fn coulomb_limit_holds_at_every_step(c in free_cluster(0.05..=1.0f64)) {
        let s = Setup::new(&c);
        let dt = s.scene.dt;
        let h = 0.5 * dt;
        let mut w = World::new(&s.scene);
        let (mut contacts, mut sliding, mut worst) = (0usize, 0usize, 0.0f64);
        for step in 0..s.scene.steps() {
            let half = half_step(&w, h);
            w.step();
            let mut replay = w.particles.clone();
            for k in 0..replay.len() {
                let (v, om) = half[replay.id[k] as usize];
                (replay.vx[k], replay.vy[k], replay.vz[k]) = (v[0], v[1], v[2]);
                (replay.wx[k], replay.wy[k], replay.wz[k]) = (om[0], om[1], om[2]);
            }
            let (first, second, f) = w.pair_contacts();
            for k in 0..first.len() {
                if !f.in_contact[k] {
                    continue;
                }
                let (i, j) = (first[k] as usize, second[k] as usize);
                let kin = pair_kinematics(&replay, i, j);
                prop_assert!(kin.is_some(), "step {step}: candidate {k} in contact, but the replayed kinematics say apart");
                let kin = kin.unwrap();
                let law = s.laws.get(replay.material[i], replay.material[j]);
                let f_n = hertz_mindlin(law, &kin, &mut [0.0; 3], dt).normal;
                let force = [f.fx[k], f.fy[k], f.fz[k]];
                let e = sub(force, scale(kin.normal, f_n));
                let limit = law.friction * f_n;
                let bound = limit * (1.0 + 16.0 * U) + 2.0 * U * norm(force);
                prop_assert!(norm(e) <= bound, "step {step}: |F_t| = {:e} N exceeds μ F_n = {limit:e} N (bound {bound:e} N)", norm(e));
                contacts += 1;
                if norm(e) > limit * (1.0 - 1e-9) {
                    sliding += 1;
                    worst = worst.max((norm(e) - limit) / (limit * U));
                }
            }
        }
        println!("{} balls, mu = {:.2}: {contacts} contact evaluations, {sliding} at the limit, largest |F_t| − μF_n = {worst:.2} u μF_n", c.balls.len(), c.friction);
    }
}

/// Two balls passing each other with impact parameter `b` (the distance of their straight
/// paths) just below or above `R_i + R_j`.
#[derive(Clone, Debug)]
struct Pass {
    radii: [f64; 2],
    speed: f64,
    /// `b = (1 + offset)(R_i + R_j)`.
    offset: f64,
    /// Direction of the relative velocity (normalised in `scene`), and of the offset (made
    /// perpendicular to it).
    direction: Vec3,
    side: Vec3,
    spins: [Vec3; 2],
    restitution: f64,
    friction: f64,
}

fn pass(below: bool) -> impl Strategy<Value = Pass> {
    let offset = if below { (-1e-2..-1e-4f64).boxed() } else { (1e-6..1e-2f64).boxed() };
    let direction = [0.2..1.0f64, -1.0..1.0f64, -1.0..1.0f64];
    let side = [-1.0..1.0f64, 0.2..1.0f64, -1.0..1.0f64];
    let restitution = prop_oneof![Just(1.0), MIN_FRICTIONAL_RESTITUTION..1.0f64];
    (([0.9e-3..R_MAX, 0.9e-3..R_MAX], 0.5..5.0f64, offset), direction, side, [vec3(3000.0), vec3(3000.0)], restitution, 0.0..=1.0f64)
        .prop_map(|((radii, speed, offset), direction, side, spins, restitution, friction)| Pass { radii, speed, offset, direction, side, spins, restitution, friction })
}

impl Pass {
    /// The scene: ball 0 at rest-frame origin moving along `direction`, ball 1 moving the other
    /// way, both starting 0.2 mm (plus the overlap chord) before closest approach. Δt resolves
    /// the shallow contact: a tenth of the time the straight paths spend closer than
    /// `R_i + R_j`, `2 sqrt(S² − b²)/v`, or of `1/ω` of the deepest possible contact; with
    /// `b > S` the same Δt as with `−offset`.
    fn scene(&self) -> (Scene, f64) {
        let mut scene = Scene::new(1.0, 1.0, vec![Material::new("steel", YOUNGS_MODULUS, POISSON_RATIO, DENSITY, self.restitution, self.friction)]);
        scene.skin = 0.1e-3;
        let d = scale(self.direction, 1.0 / norm(self.direction));
        let side = sub(self.side, scale(d, dot(self.side, d)));
        let side = scale(side, 1.0 / norm(side));
        let s = self.radii[0] + self.radii[1];
        let b = (1.0 + self.offset) * s;
        let chord = 2.0 * (s * s - (1.0 - self.offset.abs()).powi(2) * s * s).sqrt();
        let lead = 0.2e-3 + chord;
        let v = 0.5 * self.speed;
        // Closest approach at t = lead / speed, midway.
        let a = scene.add_particle(0, self.radii[0], scale(d, -0.5 * lead), scale(d, v));
        let c = scene.add_particle(0, self.radii[1], add(scale(d, 0.5 * lead), scale(side, b)), scale(d, -v));
        scene.particles[a].angular_velocity = self.spins[0];
        scene.particles[c].angular_velocity = self.spins[1];
        let y = effective_youngs_modulus(YOUNGS_MODULUS, POISSON_RATIO, YOUNGS_MODULUS, POISSON_RATIO);
        let (m0, m1) = (sphere_mass(self.radii[0], DENSITY), sphere_mass(self.radii[1], DENSITY));
        let (r_star, m_star) = (self.radii[0] * self.radii[1] / s, m0 * m1 / (m0 + m1));
        // The normal approach speed is at most the relative speed (plus the spins' surface speeds
        // do not enter the normal direction).
        let peak = (15.0 * m_star * self.speed * self.speed / (16.0 * y * r_star.sqrt())).powf(0.4);
        let omega = (2.0 * y * (r_star * peak).sqrt() / m_star).sqrt();
        scene.dt = (chord / self.speed).min(1.0 / omega) / 10.0;
        scene.t_end = 2.0 * lead / self.speed;
        scene.validate().expect("a valid scene");
        let e0 = scene.particles.iter().zip([m0, m1]).map(|(p, m)| 0.5 * m * dot(p.velocity, p.velocity) + 0.2 * m * p.radius * p.radius * dot(p.angular_velocity, p.angular_velocity)).sum();
        (scene, e0)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// Paths closer than `R_i + R_j` by 0.01 % to 1 %: the contact is found (the skin list and
    /// the horizons must not skip a grazing pair), the balls leave with no more kinetic
    /// energy than they came with (Verlet's excess for one collision, `x/(1 − x)` with
    /// `x = (ωΔt)²/4 ≤ 2.5e-3` for the scene's ω and Δt ≤ 1/(10 ω), `Setup::verlet_excess`;
    /// e ≥ 0.5, see `MIN_FRICTIONAL_RESTITUTION`), and the
    /// run is bitwise the same with the horizons off.
    #[test]
    fn grazing_pass_below_contact_distance_touches(p in pass(true)) {
        let (scene, e0) = p.scene();
        let mut w = World::new(&scene);
        let mut off = World::with_options(&scene, WorldOptions { horizons: false, ..WorldOptions::default() });
        let mut touched = 0;
        for step in 0..scene.steps() {
            w.step();
            off.step();
            touched += w.contacts().0;
            prop_assert!(same(&state(&w).concat(), &state(&off).concat()), "step {step}: the horizons changed the trajectory");
        }
        prop_assert!(touched > 0, "the balls passed {:.2e} of R_i + R_j inside each other without a contact", -p.offset);
        prop_assert_eq!(w.contacts().0, 0, "the run ended in contact");
        let e = w.energy();
        let kinetic = e.kinetic_translational + e.kinetic_rotational;
        let x = 0.25 * 0.01;
        prop_assert!(kinetic <= e0 * (1.0 + x / (1.0 - x)), "kinetic energy {kinetic:e} J after the pass exceeds e0 = {e0:e} J");
    }

    /// Paths farther than `R_i + R_j` by 1e-6 to 1 %: no contact at any step, so no force, and
    /// velocities and spins keep their bits (a kick by a zero force adds `±0`).
    #[test]
    fn grazing_pass_above_contact_distance_misses(p in pass(false)) {
        let (scene, _) = p.scene();
        let mut w = World::new(&scene);
        let initial = state(&w);
        for step in 0..scene.steps() {
            w.step();
            prop_assert_eq!(w.contacts().0, 0, "step {}: contact at {:.2e} of R_i + R_j outside", step, p.offset);
            for (now, before) in state(&w).iter().zip(&initial) {
                prop_assert!(same(&now[V..F + 3], &before[V..F + 3]), "step {step}: a ball's velocity, spin or force changed");
            }
        }
    }
}

/// Bits of every particle's state by stable id and of the wall forces, after each step.
fn trajectory(scene: &Scene, options: WorldOptions) -> Vec<u64> {
    let mut w = World::with_options(scene, options);
    let mut bits = Vec::new();
    for _ in 0..scene.steps() {
        w.step();
        bits.extend(state(&w).iter().flatten().map(|x| x.to_bits()));
        bits.extend(w.wall_forces().iter().flatten().map(|x| x.to_bits()));
    }
    bits
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// Diagnostics are read-only and the fast paths exact: the energy ledger off, the contact
    /// horizons off (`horizon_safety`, `horizon_rounding`), or 8 lanes give the same bits as
    /// the default run, for every particle and wall force at every step. No tolerance: none
    /// of them may change an operation of the trajectory.
    #[test]
    fn diagnostics_change_no_bit(c in cluster(9, 0.0..=1.0f64, 0.1, None)) {
        let s = Setup::new(&c);
        let base = WorldOptions::default();
        let reference = trajectory(&s.scene, base);
        for (what, options) in [
            ("energy ledger off", WorldOptions { energy_ledger: false, ..base }),
            ("horizons off", WorldOptions { horizons: false, ..base }),
            ("8 lanes, ledger and horizons off", WorldOptions { lanes: Width::X8, energy_ledger: false, horizons: false, ..base }),
        ] {
            let bits = trajectory(&s.scene, options);
            prop_assert!(bits == reference, "{what}: the trajectory differs from the default run");
        }
    }
}

proptest! {
    // Fewer cases: a threaded step of these small scenes is mostly pool hand-offs
    // (tests/threads.rs checks threads on a dense impact of 5000 balls).
    #![proptest_config(ProptestConfig::with_cases(THREAD_CASES))]

    /// 2 or 3 threads give the same bits as one: the accumulation is split into slot ranges
    /// that add each slot's pairs in the serial order (`accumulation_range_order`).
    #[test]
    fn threads_change_no_bit(c in cluster(9, 0.0..=1.0f64, 0.1, None)) {
        let s = Setup::new(&c);
        let base = WorldOptions::default();
        let reference = trajectory(&s.scene, base);
        for threads in [2, 3] {
            let bits = trajectory(&s.scene, WorldOptions { threads, ..base });
            prop_assert!(bits == reference, "{threads} threads: the trajectory differs from one thread");
        }
    }
}

/// Cases of `threads_change_no_bit`.
const THREAD_CASES: u32 = 6;

/// Issue 7's "a sphere never leaves a contact with more kinetic energy than it came with"
/// fails for the model's law with strong damping (docs/model.md, "Deviations"): two 0.9 mm
/// steel balls passing at 0.5 m/s with impact parameter 0.9 (R_i + R_j), μ = 1, e = 0.1
/// (exact damping), no spin, leave with 5.7 % more kinetic energy at this test's Δt, 10.4 % at Δt/4
/// and 11.3 % at Δt/16 (at 4.45 m/s and b = 0.9999 (R_i + R_j): 0.86 %, rising to 0.99 %): the gain
/// persists as Δt → 0, so it is the law, not the integration. A search over μ, b and speed found
/// gains up to 0.08 % at e = 0.2, 0.03 % at e = 0.3 and none from e = 0.4 on. The energy ledger
/// still balances (total within 1e-4 of e0): the sliding spring reset `ξ = −(F_t + c_t v_t)/k_t`
/// stores the dashpot part `c_t v_t / k_t` without any work done, up to 15 e0 of spring energy in
/// this pass, booked as up to −20 e0 of `dissipated_friction` against 8.8 e0 of dashpot loss, and
/// part of it acts on the balls. Ignored until the law is changed; `cargo test --release --test
/// properties -- --ignored` shows it failing.
#[test]
#[ignore = "known: the sliding spring reset gains energy in strongly damped oblique contacts (e < 0.4)"]
fn strongly_damped_oblique_pass_gains_no_energy() {
    let p = Pass {
        radii: [0.9e-3, 0.9e-3],
        speed: 0.5,
        offset: -0.1,
        direction: [1.0, 0.0, 0.0],
        side: [0.0, 1.0, 0.0],
        spins: [[0.0; 3]; 2],
        restitution: 0.1,
        friction: 1.0,
    };
    let (scene, e0) = p.scene();
    let mut w = World::new(&scene);
    for _ in 0..scene.steps() {
        w.step();
    }
    assert_eq!(w.contacts().0, 0, "the balls must have separated");
    let e = w.energy();
    let kinetic = e.kinetic_translational + e.kinetic_rotational;
    let x = 0.25 * 0.01;
    assert!(kinetic <= e0 * (1.0 + x / (1.0 - x)), "the pass gained {:.2} % kinetic energy", 100.0 * (kinetic / e0 - 1.0));
}
