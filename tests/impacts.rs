//! Property tests of single impacts (issue 7, item 2): random two-body collisions at the
//! default fast paths, each stepped until its contact has ended.
//!
//! * The restitution measured from a head-on impact does not depend on the speed (within the
//!   discretisation error at 200 steps per collision) and grows with the prescribed e
//!   (`damping = "exact"`, which solves for the damping that rebounds with e: in the variables
//!   of `granula::kernels::damping` every such collision is one ODE in γ_n alone).
//! * A sphere hitting a plane, or a resting sphere, at any incidence from 0° to 89.9°, with
//!   μ from 0 to 1 and any spin, never leaves with more kinetic energy (translational plus
//!   rotational, both bodies) than it came with, beyond velocity Verlet's O(Δt²) energy error
//!   (bound below). LAMMPS's wall model once gained 34 % at 76°. The restitution is drawn from
//!   [0.5, 1]: below about 0.4 the sliding reset (docs/model.md, "Deviations") does create
//!   energy in oblique contacts (`tests/properties.rs`,
//!   `strongly_damped_oblique_pass_gains_no_energy`, ignored).
//!
//! `CASES` random cases per property; a failure shrinks towards slow, head-on, spinless,
//! frictionless impacts.

use granula::kernels::vec3::{dot, norm, sub, Vec3};
use granula::scales::Scales;
use granula::scene::{Material, WallKind};
use granula::{Scene, World};
use proptest::prelude::*;

/// Random cases per property.
const CASES: u32 = 48;

/// Ball radius, m.
const R: f64 = 1e-3;

/// Steps per Hertz collision time.
const STEPS_PER_COLLISION: f64 = 200.0;

/// Relative bound on the kinetic energy gained over one collision: velocity Verlet's energy
/// error over a contact is `O((ω Δt)²)` of the collision energy with `ω Δt ≈ π/200` here,
/// 2.5e-4; the bound leaves a factor 4 for the Hertz stiffening at the peak.
const ENERGY_GAIN_BOUND: f64 = 1e-3;

fn steel(e: f64, mu: f64) -> Material {
    Material::new("steel", 200e9, 0.3, 7800.0, e, mu)
}

/// Kinetic energy, translational plus rotational, J.
fn kinetic(w: &World) -> f64 {
    let e = w.energy();
    e.kinetic_translational + e.kinetic_rotational
}

/// Runs `scene` until the contact that starts in it has ended (no contact force for a step
/// after one); panics if it never starts or ends within 50 collision times.
fn run_through_contact(scene: &Scene) -> World {
    scene.validate().expect("valid scene");
    let mut w = World::new(scene);
    let t_c = Scales::of(scene).collision.expect("a collision").duration;
    let max_steps = (50.0 * t_c / scene.dt) as u64;
    let mut touched = false;
    for _ in 0..max_steps {
        w.step();
        let contacts = w.contacts();
        if contacts.0 + contacts.1 > 0 {
            touched = true;
        } else if touched {
            return w;
        }
    }
    panic!("the contact did not start and end within {max_steps} steps (touched: {touched})");
}

/// Head-on pair at relative speed `v` with prescribed `e`: the measured restitution.
fn restitution(e: f64, v: f64) -> f64 {
    let mut scene = Scene::new(1.0, 1.0, vec![steel(e, 0.0)]);
    scene.add_particle(0, R, [R, 0.0, 0.0], [-0.5 * v, 0.0, 0.0]);
    scene.add_particle(0, R, [-R, 0.0, 0.0], [0.5 * v, 0.0, 0.0]);
    let t_c = Scales::of(&scene).collision.expect("collision").duration;
    scene.dt = t_c / STEPS_PER_COLLISION;
    scene.particles[0].position[0] += 1.5 * v * scene.dt;
    scene.particles[1].position[0] -= 1.5 * v * scene.dt;
    scene.t_end = 60.0 * t_c;
    let w = run_through_contact(&scene);
    let (a, b) = (w.slot_of(0).expect("ball 0"), w.slot_of(1).expect("ball 1"));
    (w.particles.vx[a] - w.particles.vx[b]) / v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// Independent of speed: within 1 % between two speeds 1e-2 to 1e2 m/s apart (the
    /// half-step damping's first-order error at 200 steps is about 2.3/200 relative at
    /// e = 0.05 and smaller above); monotone: a prescribed e larger by 0.05 or more rebounds
    /// faster at any two speeds.
    #[test]
    fn restitution_is_independent_of_speed_and_monotone_in_e(
        e in 0.05..0.95f64,
        de in 0.05..0.5f64,
        log_v1 in -2.0..2.0f64,
        log_v2 in -2.0..2.0f64,
    ) {
        let e2 = (e + de).min(1.0);
        let (v1, v2) = (10f64.powf(log_v1), 10f64.powf(log_v2));
        let (a1, a2) = (restitution(e, v1), restitution(e, v2));
        prop_assert!((a1 - a2).abs() <= 0.01 * e, "e = {e}: {a1} at {v1} m/s, {a2} at {v2} m/s");
        let b2 = restitution(e2, v2);
        prop_assert!(b2 > a1 && b2 > a2, "e = {e} rebounds with {a1}/{a2}, e = {e2} with {b2}");
    }
}

/// A ball thrown at `speed` m/s at `angle` from the normal onto a target (a plane, or a
/// resting equal ball), spinning at `spin`: the target scene, its step chosen for 200 steps
/// per collision.
fn oblique(target_is_wall: bool, speed: f64, angle: f64, spin: Vec3, e: f64, mu: f64) -> Scene {
    let mut scene = Scene::new(1.0, 1.0, vec![steel(e, mu)]);
    let (s, c) = angle.sin_cos();
    let v = [speed * s, 0.0, -speed * c];
    let id = scene.add_particle(0, R, [0.0, 0.0, R], v);
    scene.particles[id].angular_velocity = spin;
    if target_is_wall {
        scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 0);
    } else {
        // The resting ball below, offset so that the line of centres is along z at contact.
        scene.add_particle(0, R, [0.0, 0.0, -R], [0.0; 3]);
    }
    let t_c = Scales::of(&scene).collision.expect("collision").duration;
    scene.dt = t_c / STEPS_PER_COLLISION;
    // Start 1.5 normal steps away, so that the contact begins inside the run.
    let back = 1.5 * speed * c * scene.dt / c.max(1e-3);
    let dir = [v[0] / speed, 0.0, v[2] / speed];
    scene.particles[id].position = [-dir[0] * back, 0.0, R - dir[2] * back];
    scene.t_end = 60.0 * t_c;
    scene.skin = 0.1 * R;
    scene
}

fn spin_strategy() -> impl Strategy<Value = Vec3> {
    // Surface speeds up to ±1 (as a multiple of the impact speed, applied below).
    [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    #[test]
    fn oblique_impacts_never_gain_kinetic_energy(
        wall in any::<bool>(),
        angle_deg in 0.0..89.9f64,
        log_speed in -1.0..2.0f64,
        spin in spin_strategy(),
        e in 0.5..=1.0f64,
        mu in 0.0..=1.0f64,
    ) {
        let speed = 10f64.powf(log_speed);
        let spin = spin.map(|s| s * speed / R);
        let scene = oblique(wall, speed, angle_deg.to_radians(), spin, e, mu);
        let before = kinetic(&World::new(&scene));
        let w = run_through_contact(&scene);
        let after = kinetic(&w);
        prop_assert!(after.is_finite());
        prop_assert!(
            after <= before * (1.0 + ENERGY_GAIN_BOUND),
            "{} at {angle_deg:.2}°, {speed:.3} m/s, spin {spin:?}, e = {e:.3}, μ = {mu:.3}: kinetic energy {before:.6e} J -> {after:.6e} J ({:+.3e})",
            if wall { "wall" } else { "ball" },
            after / before - 1.0
        );
        // Still moving apart (the contact ended by separation, not by a numerical accident).
        let p = &w.particles;
        let a = w.slot_of(0).expect("ball 0");
        let separating = if wall {
            p.vz[a] >= 0.0
        } else {
            let b = w.slot_of(1).expect("ball 1");
            dot(sub(p.velocity(a), p.velocity(b)), sub(p.position(a), p.position(b))) >= 0.0
        };
        prop_assert!(separating, "the bodies are not separating after the contact: |v| = {}", norm(p.velocity(a)));
    }
}
