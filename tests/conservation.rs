//! Conservation laws of the whole time step (reference kernel, world, velocity Verlet), against
//! docs/model.md "Analytic checks": kinetic + elastic energy is conserved for e = 1, μ = 0; with
//! damping and friction kinetic + elastic + dissipated stays equal to the initial energy; every
//! pair interaction conserves linear momentum; angular momentum `L = Σ (m x × v + I ω)` is
//! conserved without friction and, with friction, changes exactly as the model's torques imply.
//!
//! Angular momentum with friction. The torques `T_i = R_i c`, `T_j = R_j c`, `c = −n × F_t`
//! (docs/model.md, "Conservation"; as LAMMPS/LIGGGHTS) do not conserve `L`: with `F` the
//! force on `i` and `x_i − x_j = d n`, the pair's total torque about the origin is
//! `x_i × F − x_j × F + (R_i + R_j) c = d n × F_t + (R_i + R_j) c = (R_i + R_j − d) c = δ c`.
//! Velocity Verlet (`v½ = v + F h/m`, `x' = x + Δt v½`, `v' = v½ + F' h/m`, `h = Δt/2`) gives
//! `m x' × v' = m x' × v½ + h x' × F' = m x × v½ + h x' × F'` (as `x' − x ∥ v½`)
//! `= m x × v + h (x × F + x' × F')` and `I ω' = I ω + h (T + T')`, so that exactly
//! `L(n+1) − L(n) = h (D(n) + D(n+1))` with `D = Σ_i (x_i × F_i + T_i) = Σ_pairs δ_k c_k`.

mod common;

use std::time::Instant;

use granula::kernels::material::{effective_youngs_modulus, sphere_mass};
use granula::kernels::vec3::{add, cross, dot, norm, scale, sub, Vec3};
use granula::scales::HertzCollision;
use granula::scene::{Material, WallKind};
use granula::{Scene, World};

/// splitmix64 (Steele, Lea & Flood 2014): a tiny deterministic generator for the test set-ups.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)` (53 random bits).
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }

    /// Each component uniform in `[−half_width, half_width)`.
    fn vector(&mut self, half_width: f64) -> Vec3 {
        [0; 3].map(|_| self.uniform(-half_width, half_width))
    }
}

const YOUNGS_MODULUS: f64 = 200e9;
const POISSON_RATIO: f64 = 0.3;
const DENSITY: f64 = 7800.0;
/// Mildly polydisperse balls: radius uniform in `[R_MIN, R_MAX]` (R = 1 mm ± 5 %).
const R_MIN: f64 = 0.95e-3;
const R_MAX: f64 = 1.05e-3;

/// The benchmark steel with restitution `e` and friction `mu` (walls of the same material).
fn steel(e: f64, mu: f64) -> Material {
    Material::new("steel", YOUNGS_MODULUS, POISSON_RATIO, DENSITY, e, mu)
}

/// The shortest Hertz collision of a set-up: the two smallest balls head-on at twice the
/// largest speed (shorter than any ball–wall collision, which has `R* = R`, `m* = m`).
fn fastest_collision(v_max: f64) -> HertzCollision {
    let y = effective_youngs_modulus(YOUNGS_MODULUS, POISSON_RATIO, YOUNGS_MODULUS, POISSON_RATIO);
    HertzCollision::new(R_MIN / 2.0, sphere_mass(R_MIN, DENSITY) / 2.0, y, 2.0 * v_max)
}

/// Balls per box edge (1000 balls).
const BOX_SIDE: usize = 10;
/// Lattice spacing minus the largest diameter: a dense box (volume fraction ≈ 0.45).
const BOX_GAP: f64 = 0.05e-3;
/// Each velocity component uniform in `[−BOX_SPEED, BOX_SPEED)`, m/s.
const BOX_SPEED: f64 = 2.0;
/// Each spin component (when asked) uniform in `±BOX_SPEED / R`, rad/s: surface speeds like
/// the translational ones.
const BOX_SPIN: f64 = BOX_SPEED / 1e-3;

/// A closed box of six plane walls around a jittered cubic lattice of balls.
struct ClosedBox {
    scene: Scene,
    /// The walls as (point, inward unit normal).
    planes: Vec<(Vec3, Vec3)>,
    /// [`fastest_collision`] of the initial velocities.
    collision: HertzCollision,
}

/// The box with restitution `e`, friction `mu`, random spins if `spin`, and
/// `Δt = t_c / steps_per_collision` of its fastest collision. Positions, radii and
/// velocities come from one fixed seed, spins from another, so every variant starts alike.
fn closed_box(e: f64, mu: f64, spin: bool, steps_per_collision: f64) -> ClosedBox {
    let mut rng = SplitMix64(0x5EED_B0C5);
    let mut spins = SplitMix64(0x5EED_5914);
    let mut scene = Scene::new(1.0, 1.0, vec![steel(e, mu)]);
    let spacing = 2.0 * R_MAX + BOX_GAP;
    // |jitter| < BOX_GAP/2 per axis keeps every lattice neighbour and every wall clear.
    let jitter = 0.4 * BOX_GAP;
    let mut v_max = 0.0f64;
    for i in 0..BOX_SIDE {
        for j in 0..BOX_SIDE {
            for k in 0..BOX_SIDE {
                let site = [i, j, k].map(|c| (c as f64 + 0.5) * spacing);
                let position = add(site, rng.vector(jitter));
                let radius = rng.uniform(R_MIN, R_MAX);
                let velocity = rng.vector(BOX_SPEED);
                v_max = v_max.max(norm(velocity));
                let id = scene.add_particle(0, radius, position, velocity);
                if spin {
                    scene.particles[id].angular_velocity = spins.vector(BOX_SPIN);
                }
            }
        }
    }
    let edge = BOX_SIDE as f64 * spacing;
    let mut planes = Vec::new();
    for axis in 0..3 {
        let mut normal = [0.0; 3];
        normal[axis] = 1.0;
        planes.push(([0.0; 3], normal));
        planes.push(([edge; 3], scale(normal, -1.0)));
    }
    for (k, &(point, normal)) in planes.iter().enumerate() {
        scene.add_wall(&format!("wall{k}"), WallKind::Plane { point, normal }, 0);
    }
    let collision = fastest_collision(v_max);
    scene.dt = collision.duration / steps_per_collision;
    scene.validate().expect("the box scene is valid");
    ClosedBox { scene, planes, collision }
}

/// Sorted keys of the live contacts (overlap > 0 at the current positions): `id_i << 32 | id_j`
/// for pairs and `id << 32 | (N + wall)` for wall contacts.
fn contact_keys(world: &World, planes: &[(Vec3, Vec3)], keys: &mut Vec<u64>) {
    keys.clear();
    let p = &world.particles;
    let n = p.len() as u64;
    let (first, second, _) = world.pair_contacts();
    for (&a, &b) in first.iter().zip(second) {
        let (a, b) = (a as usize, b as usize);
        if p.radius[a] + p.radius[b] - norm(sub(p.position(a), p.position(b))) > 0.0 {
            keys.push((p.id[a] as u64) << 32 | p.id[b] as u64);
        }
    }
    for k in 0..p.len() {
        for (w, &(point, normal)) in planes.iter().enumerate() {
            if p.radius[k] - dot(sub(p.position(k), point), normal) > 0.0 {
                keys.push((p.id[k] as u64) << 32 | (n + w as u64));
            }
        }
    }
    keys.sort_unstable();
}

/// Counts collisions (contacts that were not there at the previous step).
#[derive(Default)]
struct CollisionCounter {
    previous: Vec<u64>,
    current: Vec<u64>,
    pairs: u64,
    walls: u64,
    contact_steps: u64,
}

impl CollisionCounter {
    fn update(&mut self, world: &World, planes: &[(Vec3, Vec3)]) {
        contact_keys(world, planes, &mut self.current);
        let n = world.particles.len() as u64;
        for key in &self.current {
            if self.previous.binary_search(key).is_err() {
                if key & 0xFFFF_FFFF < n {
                    self.pairs += 1;
                } else {
                    self.walls += 1;
                }
            }
        }
        self.contact_steps += self.current.len() as u64;
        std::mem::swap(&mut self.previous, &mut self.current);
    }

    /// Collisions per ball: each pair collision involves two balls.
    fn per_ball(&self, balls: usize) -> f64 {
        (2 * self.pairs + self.walls) as f64 / balls as f64
    }
}

/// e = 1, μ = 0: no dissipation, so kinetic + elastic energy (Hertz `2/5 k_n δ²` per contact)
/// is conserved up to the velocity-Verlet error, which stays bounded. Δt = t_c/50 of the
/// fastest collision, 10 000 steps.
#[test]
fn elastic_frictionless_box_conserves_energy() {
    const STEPS: u64 = 10_000;
    let setup = closed_box(1.0, 0.0, false, 50.0);
    let scene = &setup.scene;
    let started = Instant::now();
    let mut world = World::new(scene);
    let e0 = world.energy().total();
    let mut counter = CollisionCounter::default();
    counter.update(&world, &setup.planes);
    let mut worst = 0.0f64;
    for _ in 0..STEPS {
        world.step();
        let e = world.energy();
        let conserved = e.kinetic_translational + e.kinetic_rotational + e.elastic;
        worst = worst.max(((conserved - e0) / e0).abs());
        counter.update(&world, &setup.planes);
    }
    let e = world.energy();
    let final_error = (e.kinetic_translational + e.kinetic_rotational + e.elastic - e0) / e0;
    println!(
        "elastic box: {} balls, t_c = {:.3e} s at {:.2} m/s, dt = {:.3e} s = t_c/50, {STEPS} steps ({:.2?}); \
         {} pair + {} wall collisions = {:.1} per ball, {:.1} contacts on average; \
         max |ΔE|/E0 = {worst:.3e}, final {final_error:.3e}",
        scene.particles.len(),
        setup.collision.duration,
        setup.collision.speed,
        scene.dt,
        started.elapsed(),
        counter.pairs,
        counter.walls,
        counter.per_ball(scene.particles.len()),
        counter.contact_steps as f64 / STEPS as f64,
    );
    // With γ = 0 and μ = 0 nothing is dissipated: the ledger measures the work of the
    // stored forces split as `F·n − k_n δ` (dashpot) and `F − (F·n) n` (tangential), which
    // are zero up to the rounding of those differences (a few ulps of each contact force,
    // times a displacement), far below 1e-12 E0.
    for (what, d) in [("damping", e.dissipated_damping), ("friction", e.dissipated_friction)] {
        assert!(d.abs() <= 1e-12 * e0, "elastic box booked {d:e} J of {what} loss");
    }
    // The test is only meaningful if the balls really collide, many times each.
    assert!(counter.per_ball(scene.particles.len()) >= 10.0, "too few collisions per ball");
    // Issue 2's tolerance; the bounded Verlet energy error at t_c/50 is well inside it.
    assert!(worst <= 1e-4, "kinetic + elastic energy drifted by {worst:.3e} of E0 (> 1e-4)");
}

/// Worst `|kinetic + elastic + dissipated − E0| / E0` over `steps` steps of `setup`, with the
/// final energies.
fn energy_balance(setup: &ClosedBox, steps: u64) -> (f64, granula::world::Energy) {
    let mut world = World::new(&setup.scene);
    let e0 = world.energy().total();
    let mut worst = 0.0f64;
    for _ in 0..steps {
        world.step();
        worst = worst.max(((world.energy().total() - e0) / e0).abs());
    }
    (worst, world.energy())
}

/// e = 0.7 (exact damping), μ = 0.3, random spins: kinetic + elastic + dissipated (dashpots +
/// Coulomb slip) must stay equal to the initial energy within 1e-3 of it, at Δt = t_c/50 and
/// t_c/100 over the same 0.8 ms (so that the Δt-dependence of the closure is visible).
///
/// What limits the closure: the world measures the dashpot and tangential losses as the work
/// of each force evaluation on the full-step velocities with trapezoid weights, which is
/// exactly what velocity Verlet applies to the kinetic energy; the energy of springs dropped
/// when a contact ends and the change of `½ k_t |ξ|²` with δ at fixed ξ are booked in
/// `dissipated_friction` (checked exactly by
/// `frictionless_oblique_wall_impact_books_no_tangential_energy`). What is left is the Verlet
/// error of the Hertz potential itself (its change against the trapezoidal work of its force),
/// second order in Δt: measured 1.36e-4 E0 at t_c/50 and 3.4e-5 E0 at t_c/100. (Booking the
/// work with the half-step velocity, as an earlier version did, was first order: 1.2e-2 and
/// 6.0e-3 E0.)
#[test]
fn damped_frictional_box_closes_energy_balance() {
    let coarse = closed_box(0.7, 0.3, true, 50.0);
    let fine = closed_box(0.7, 0.3, true, 100.0);
    let started = Instant::now();
    let runs = [(50.0, energy_balance(&coarse, 10_000)), (100.0, energy_balance(&fine, 20_000))];
    for (steps_per_collision, (worst, e)) in &runs {
        println!(
            "damped box, dt = t_c/{steps_per_collision}: max |balance − E0|/E0 = {worst:.3e}; final kinetic {:.4e} + {:.4e} J, \
             elastic {:.3e} J, dissipated damping {:.4e} J, friction {:.4e} J",
            e.kinetic_translational, e.kinetic_rotational, e.elastic, e.dissipated_damping, e.dissipated_friction
        );
    }
    println!("damped box: both runs in {:.2?}", started.elapsed());
    for (steps_per_collision, (worst, _)) in &runs {
        // Issue 2's tolerance for the balance.
        assert!(
            *worst <= 1e-3,
            "energy balance off by {worst:.3e} of E0 (> 1e-3) at dt = t_c/{steps_per_collision}; \
             t_c/50: {:.3e}, t_c/100: {:.3e}",
            runs[0].1 .0,
            runs[1].1 .0
        );
    }
}

/// μ = 0 caps the tangential force at zero, so an oblique ball–wall impact (e = 0.7) must move
/// exactly like the head-on one with the tangential velocity added, and every tangential entry
/// of the books (tangential dashpot, slip, spring energy) must net to zero after the contact:
/// the energy balance of the oblique impact must equal that of the head-on one.
#[test]
fn frictionless_oblique_wall_impact_books_no_tangential_energy() {
    let r = 1e-3;
    let normal_speed = 2.0;
    let tangential_speed = 3.0;
    let y = effective_youngs_modulus(YOUNGS_MODULUS, POISSON_RATIO, YOUNGS_MODULUS, POISSON_RATIO);
    let collision = HertzCollision::new(r, sphere_mass(r, DENSITY), y, normal_speed);
    let impact = |vt: f64| {
        let mut scene = Scene::new(collision.duration / 100.0, 1.0, vec![steel(0.7, 0.0)]);
        scene.add_particle(0, r, [0.0, 0.0, r + 0.3e-6], [vt, 0.0, -normal_speed]);
        scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 0);
        let e0 = World::new(&scene).energy().total();
        let (c, world) = common::collide(&scene, [0.0, 0.0, 1.0], |w| r - w.particles.z[0], 10_000);
        assert!(c.peak_force > 0.0 && world.contacts().1 == 0, "the ball hit the wall and left it");
        (world.energy().total() - e0, e0, world)
    };
    let (head_on, _, _) = impact(0.0);
    let (oblique, e0, world) = impact(tangential_speed);
    // F_t = 0 exactly: the tangential velocity and the spin are untouched.
    assert_eq!(world.particles.vx[0], tangential_speed, "tangential velocity changed with μ = 0");
    assert_eq!(world.particles.angular_velocity(0), [0.0; 3], "spin changed with μ = 0");
    let e = world.energy();
    println!(
        "oblique μ = 0 impact: balance residual head-on {:.3e}, oblique {:.3e} of E0 (difference {:.1e}); \
         oblique books: dissipated damping {:.4e} J, friction {:.4e} J (E0 = {e0:.4e} J)",
        head_on / e0,
        oblique / e0,
        (oblique - head_on) / e0,
        e.dissipated_damping,
        e.dissipated_friction
    );
    // The normal motion is bitwise the same; what remains is the rounding of a few energy sums.
    assert!(
        (oblique - head_on).abs() <= 1e-12 * e0,
        "the tangential books of a frictionless impact do not net to zero: {:.3e} of E0",
        (oblique - head_on) / e0
    );
}

/// Balls in the free cluster.
const CLUSTER_BALLS: usize = 150;
/// Volume fraction of the initial random blob.
const CLUSTER_FRACTION: f64 = 0.3;
/// Inward speed at the blob's edge (homologous contraction `v = −V x / R_blob`), m/s.
const CLUSTER_INFLOW: f64 = 5.0;
/// Random velocity components `±1 m/s` and spin components `±2000 rad/s` on top.
const CLUSTER_JITTER: f64 = 1.0;
const CLUSTER_SPIN: f64 = 2000.0;
/// Δt = t_c/50 of the fastest collision; 10 000 steps (0.5 ms).
const CLUSTER_STEPS: u64 = 10_000;

/// A free cluster (no walls, no gravity) centred on the origin: non-overlapping balls placed at
/// random in a sphere, contracting towards its centre, with random spins.
fn free_cluster(e: f64, mu: f64) -> Scene {
    let mut rng = SplitMix64(0xC1A5_7E25);
    let mean_volume = 4.0 / 3.0 * std::f64::consts::PI * (0.5 * (R_MIN + R_MAX)).powi(3);
    let blob = (CLUSTER_BALLS as f64 * mean_volume / CLUSTER_FRACTION * 3.0 / (4.0 * std::f64::consts::PI)).cbrt();
    let mut scene = Scene::new(1.0, 1.0, vec![steel(e, mu)]);
    let mut attempts = 0;
    while scene.particles.len() < CLUSTER_BALLS {
        attempts += 1;
        assert!(attempts < 1_000_000, "could not place the cluster's balls");
        let radius = rng.uniform(R_MIN, R_MAX);
        let x = rng.vector(blob);
        if norm(x) + radius > blob
            || scene.particles.iter().any(|p| norm(sub(p.position, x)) < p.radius + radius + 0.02e-3)
        {
            continue;
        }
        let velocity = add(scale(x, -CLUSTER_INFLOW / blob), rng.vector(CLUSTER_JITTER));
        let id = scene.add_particle(0, radius, x, velocity);
        scene.particles[id].angular_velocity = rng.vector(CLUSTER_SPIN);
    }
    let v_max = scene.particles.iter().map(|p| norm(p.velocity)).fold(0.0, f64::max);
    scene.dt = fastest_collision(v_max).duration / 50.0;
    scene.validate().expect("the cluster scene is valid");
    scene
}

/// `P = Σ m v` and the scale `Σ m |v|`.
fn linear_momentum(world: &World) -> (Vec3, f64) {
    let p = &world.particles;
    let (mut total, mut scale_sum) = ([0.0; 3], 0.0);
    for k in 0..p.len() {
        total = add(total, scale(p.velocity(k), p.mass[k]));
        scale_sum += p.mass[k] * norm(p.velocity(k));
    }
    (total, scale_sum)
}

/// `L = Σ (m x × v + I ω)`, the scale `Σ (|m x × v| + |I ω|)`, and the size of the rounded
/// terms `Σ (m |x| |v| + I |ω|)`.
fn angular_momentum(world: &World) -> (Vec3, f64, f64) {
    let p = &world.particles;
    let (mut total, mut scale_sum, mut terms) = ([0.0; 3], 0.0, 0.0);
    for k in 0..p.len() {
        let orbital = scale(cross(p.position(k), p.velocity(k)), p.mass[k]);
        let spin = scale(p.angular_velocity(k), 1.0 / p.inv_inertia[k]);
        total = add(total, add(orbital, spin));
        scale_sum += norm(orbital) + norm(spin);
        terms += p.mass[k] * norm(p.position(k)) * norm(p.velocity(k)) + norm(spin);
    }
    (total, scale_sum, terms)
}

/// The torque defect `D = Σ_pairs δ_k c_k` of the last force evaluation (module doc).
fn torque_defect(world: &World) -> Vec3 {
    let p = &world.particles;
    let (first, second, forces) = world.pair_contacts();
    let mut defect = [0.0; 3];
    for (k, (&i, &j)) in first.iter().zip(second).enumerate() {
        // Listed candidates that do not touch carry no force (their columns are unspecified).
        if !forces.in_contact[k] {
            continue;
        }
        let (i, j) = (i as usize, j as usize);
        let overlap = p.radius[i] + p.radius[j] - norm(sub(p.position(i), p.position(j)));
        defect = add(defect, scale([forces.cx[k], forces.cy[k], forces.cz[k]], overlap));
    }
    defect
}

/// Friction and damping: every pair force acts equally and oppositely, so `P` is conserved up
/// to rounding.
#[test]
fn free_cluster_conserves_linear_momentum() {
    let scene = free_cluster(0.7, 0.3);
    let mut world = World::new(&scene);
    let (p0, momentum_scale) = linear_momentum(&world);
    let e0 = world.energy().total();
    let mut counter = CollisionCounter::default();
    counter.update(&world, &[]);
    let mut worst = 0.0f64;
    for _ in 0..CLUSTER_STEPS {
        world.step();
        counter.update(&world, &[]);
        worst = worst.max(norm(sub(linear_momentum(&world).0, p0)) / momentum_scale);
    }
    let e = world.energy();
    println!(
        "free cluster, μ = 0.3, e = 0.7: {} balls, dt = {:.3e} s, {CLUSTER_STEPS} steps, {} collisions ({:.1} per ball), \
         {:.0} % of E0 dissipated; max |P − P0| / Σ m|v| = {worst:.3e}",
        scene.particles.len(),
        scene.dt,
        counter.pairs,
        counter.per_ball(scene.particles.len()),
        100.0 * (e.dissipated_damping + e.dissipated_friction) / e0
    );
    assert!(counter.per_ball(scene.particles.len()) >= 2.0, "too few collisions for a momentum test");
    // Issue 2's tolerance; the force and kick roundings are ~1e-16 of the momenta.
    assert!(worst <= 1e-12, "linear momentum changed by {worst:.3e} of Σ m|v| (> 1e-12)");
}

/// μ = 0 (damping e = 0.7 kept: the dashpot is central too): every pair force is central and
/// there is no torque, so `L` is conserved up to rounding.
#[test]
fn frictionless_free_cluster_conserves_angular_momentum() {
    let scene = free_cluster(0.7, 0.0);
    let mut world = World::new(&scene);
    let (l0, l_scale, _) = angular_momentum(&world);
    let mut counter = CollisionCounter::default();
    counter.update(&world, &[]);
    let mut worst = 0.0f64;
    for _ in 0..CLUSTER_STEPS {
        world.step();
        counter.update(&world, &[]);
        worst = worst.max(norm(sub(angular_momentum(&world).0, l0)) / l_scale);
    }
    println!(
        "free cluster, μ = 0: {} collisions, |L0| = {:.4e} kg m²/s, scale {l_scale:.4e}; max |L − L0| / scale = {worst:.3e}",
        counter.pairs,
        norm(l0)
    );
    assert!(counter.per_ball(scene.particles.len()) >= 2.0, "too few collisions for a momentum test");
    // Issue 2's tolerance, relative to Σ |m x × v| + |I ω|.
    assert!(worst <= 1e-12, "angular momentum changed by {worst:.3e} of its scale (> 1e-12)");
}

/// μ = 0.3, e = 0.7: each step must satisfy `L(n+1) − L(n) = h (D(n) + D(n+1))` (module doc) to
/// rounding, which shows that the torques are the model's and the integrator is velocity Verlet;
/// the accumulated change `L − L0 = Σ h (D + D')` is the model's angular-momentum defect
/// (docs/model.md, "Conservation").
#[test]
fn frictional_free_cluster_angular_momentum_follows_torque_defect() {
    let scene = free_cluster(0.7, 0.3);
    let h = 0.5 * scene.dt;
    let mut world = World::new(&scene);
    let (l0, l_scale, _) = angular_momentum(&world);
    let (mut l, mut defect) = (l0, torque_defect(&world));
    let (mut worst_ratio, mut worst_defect) = (0.0f64, 0.0f64);
    let mut rounding_sum = 0.0;
    for _ in 0..CLUSTER_STEPS {
        let terms_before = angular_momentum(&world).2;
        world.step();
        let (l_next, _, terms_after) = angular_momentum(&world);
        let defect_next = torque_defect(&world);
        let mismatch = norm(sub(sub(l_next, l), scale(add(defect, defect_next), h)));
        // Recursive summation of N terms rounds by at most ≈ N ε of their magnitudes (twice: L
        // and L'), and the kicks and drift round each term by a few ε.
        let rounding = (2 * CLUSTER_BALLS + 8) as f64 * f64::EPSILON * terms_before.max(terms_after);
        worst_ratio = worst_ratio.max(mismatch / rounding);
        rounding_sum += rounding;
        worst_defect = worst_defect.max(norm(sub(l_next, l0)));
        (l, defect) = (l_next, defect_next);
    }
    let drift = norm(sub(l, l0));
    println!(
        "free cluster, μ = 0.3: |L0| = {:.4e}, scale Σ|m x×v|+|Iω| = {l_scale:.4e} kg m²/s; torque defect: \
         max |L − L0| = {worst_defect:.3e} = {:.3e} |L0| = {:.3e} of the scale, final {:.3e} |L0|; \
         worst per-step mismatch {worst_ratio:.3e} of the rounding bound (accumulated bound {:.3e} |L0|)",
        norm(l0),
        worst_defect / norm(l0),
        worst_defect / l_scale,
        drift / norm(l0),
        rounding_sum / norm(l0)
    );
    assert!(worst_ratio <= 1.0, "L(n+1) − L(n) differs from h (D(n) + D(n+1)) by {worst_ratio:.3e} rounding bounds");
    // The identity is only a check of the torques if the defect is resolved above rounding.
    assert!(drift >= 100.0 * rounding_sum, "the torque defect is not resolved above rounding");
}
