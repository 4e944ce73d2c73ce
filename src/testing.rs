//! A toolkit for property-testing contact laws (feature `testing`, on by default): a
//! [`ContactLaw`] trait, granula's law behind it ([`HertzMindlinLaw`]), a sphere–plane impact
//! integrated with velocity Verlet exactly as the world does it ([`plane_impact`]), proptest
//! strategies of impacts ([`impact_setups`]) and invariant checkers that run a law over those
//! strategies and return the shrunk counterexample when an invariant fails
//! ([`check_no_energy_gain`], [`check_coulomb_limit`], [`check_restitution`]); and for whole
//! scenes run by the world, a strategy of small free clusters ([`small_clusters`]) and
//! checkers applied after every step ([`check_momentum`], [`check_energy`],
//! [`check_scene_coulomb`]), which take any strategy of scenes, e.g. the user's own.
//!
//! A user tests their own law by implementing [`ContactLaw`]:
//!
//! ```
//! use granula::testing::{check_no_energy_gain, impact_setups, HertzMindlinLaw};
//! let result = check_no_energy_gain(&impact_setups(0.5..=1.0, 0.0..=1.0), 32, 1e-3, |s| HertzMindlinLaw::steel(s.restitution, s.friction));
//! assert!(result.is_ok(), "{result:?}");
//! ```

// The checkers return proptest's own error, which holds the shrunk counterexample by value.
#![allow(clippy::result_large_err)]

use std::ops::RangeInclusive;

use granula_kernels::damping::DampingMode;
use granula_kernels::hertz_mindlin::{hertz_mindlin, ContactForce, ContactKinematics, PairLaw};
use granula_kernels::material::{effective_youngs_modulus, sphere_inertia, sphere_mass};
use granula_kernels::vec3::{add, cross, dot, norm, scale, sub, Vec3};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestError, TestRunner};

/// A contact law: the force on particle `i` for one step of length `dt`, updating the
/// tangential spring (the signature of [`hertz_mindlin`]).
pub trait ContactLaw {
    /// Force on `i` for the contact `c`; `spring` is the law's history, zero at first touch.
    fn force(&self, c: &ContactKinematics, spring: &mut Vec3, dt: f64) -> ContactForce;
    /// The Coulomb coefficient the law promises to respect (`|F_t| ≤ μ F_n`), if any.
    fn friction(&self) -> Option<f64>;
}

/// granula's Hertz–Mindlin law with the constants of docs/model.md ("Contact law").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzMindlinLaw(pub PairLaw);

impl HertzMindlinLaw {
    /// Steel on a steel plane (E = 200 GPa, ν = 0.3) with restitution `e` (exact damping) and
    /// friction `mu`.
    pub fn steel(e: f64, mu: f64) -> Self {
        let steel = crate::scene::Material::steel();
        HertzMindlinLaw(crate::world::material_pair_law(&steel, &steel, e, mu, DampingMode::Exact))
    }
}

impl ContactLaw for HertzMindlinLaw {
    fn force(&self, c: &ContactKinematics, spring: &mut Vec3, dt: f64) -> ContactForce {
        hertz_mindlin(&self.0, c, spring, dt)
    }
    fn friction(&self) -> Option<f64> {
        Some(self.0.friction)
    }
}

/// A sphere thrown onto the plane `z = 0` (normal +z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactSetup {
    /// Impact speed, m/s.
    pub speed: f64,
    /// Angle between the velocity and the inward normal, rad (0: head-on).
    pub incidence: f64,
    /// Angular velocity, rad/s.
    pub spin: Vec3,
    /// Restitution the law is built for (see the checkers' `law_for`).
    pub restitution: f64,
    /// Friction coefficient the law is built for.
    pub friction: f64,
    /// Sphere radius, m.
    pub radius: f64,
    /// Sphere density, kg/m³.
    pub density: f64,
}

/// Proptest strategy of impacts: speeds 0.1–100 m/s, incidence 0–89.9°, spins with surface
/// speeds up to the impact speed per axis, restitution and friction from the given ranges,
/// a 1 mm steel ball. Shrinks towards slow, head-on, spinless impacts.
pub fn impact_setups(restitution: RangeInclusive<f64>, friction: RangeInclusive<f64>) -> impl Strategy<Value = ImpactSetup> {
    (-1.0..2.0f64, 0.0..89.9f64, [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64], restitution, friction).prop_map(|(log_speed, deg, spin, e, mu)| {
        let speed = 10f64.powf(log_speed);
        let radius = 1e-3;
        ImpactSetup { speed, incidence: deg.to_radians(), spin: spin.map(|s| s * speed / radius), restitution: e, friction: mu, radius, density: 7800.0 }
    })
}

/// What one impact did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactOutcome {
    /// Kinetic energy (translational and rotational) before and after, J.
    pub kinetic_before: f64,
    /// See `kinetic_before`.
    pub kinetic_after: f64,
    /// Normal rebound speed over normal approach speed.
    pub normal_restitution: f64,
    /// Largest `|F_t| / (μ F_n) − 1` over the contact's steps (≤ 0 when the cap holds).
    pub coulomb_excess: f64,
    /// Steps in contact.
    pub contact_steps: u64,
    /// The time step used, s: 1/200 of the Hertz collision time at the impact speed.
    pub dt: f64,
}

/// Integrates the impact of `setup` with `law` (velocity Verlet as [`crate::World::step`]:
/// half kick, drift, force with the half-step velocities, half kick) at 200 steps per
/// collision time at the impact speed, until the contact has ended.
pub fn plane_impact(law: &dyn ContactLaw, setup: &ImpactSetup) -> ImpactOutcome {
    let r = setup.radius;
    let m = sphere_mass(r, setup.density);
    let inertia = sphere_inertia(m, r);
    let y = effective_youngs_modulus(200e9, 0.3, 200e9, 0.3);
    let t_c = crate::scales::HertzCollision::new(r, m, y, setup.speed).duration;
    let dt = t_c / 200.0;
    let (s, c) = setup.incidence.sin_cos();
    let mut v = [setup.speed * s, 0.0, -setup.speed * c];
    let mut w = setup.spin;
    // Start 1.5 normal steps above the plane.
    let mut x = [0.0, 0.0, r + 1.5 * setup.speed * c.max(1e-3) * dt];
    let n = [0.0, 0.0, 1.0];
    let kinetic = |v: Vec3, w: Vec3| 0.5 * m * dot(v, v) + 0.5 * inertia * dot(w, w);
    let kinetic_before = kinetic(v, w);
    let v_in = v[2];
    let mut spring = [0.0; 3];
    let (mut f, mut torque) = ([0.0; 3], [0.0; 3]);
    let (mut touched, mut steps, mut coulomb_excess) = (false, 0u64, f64::NEG_INFINITY);
    let h = 0.5 * dt;
    for _ in 0..(100.0 * t_c / dt) as u64 {
        v = add(v, scale(f, h / m));
        w = add(w, scale(torque, h / inertia));
        x = add(x, scale(v, dt));
        let overlap = r - x[2];
        if overlap > 0.0 {
            let c = ContactKinematics { normal: n, overlap, radius: r, mass: m, relative_velocity: sub(v, cross(scale(w, r), n)) };
            let out = law.force(&c, &mut spring, dt);
            f = out.force;
            torque = scale(cross(n, out.tangential), -r);
            if let Some(mu) = law.friction() {
                if out.normal > 0.0 {
                    coulomb_excess = coulomb_excess.max(norm(out.tangential) / (mu * out.normal) - 1.0);
                }
            }
            touched = true;
            steps += 1;
        } else {
            spring = [0.0; 3];
            (f, torque) = ([0.0; 3], [0.0; 3]);
        }
        v = add(v, scale(f, h / m));
        w = add(w, scale(torque, h / inertia));
        if touched && overlap <= 0.0 {
            break;
        }
    }
    ImpactOutcome { kinetic_before, kinetic_after: kinetic(v, w), normal_restitution: v[2] / -v_in, coulomb_excess, contact_steps: steps, dt }
}

/// A runner of `cases` cases drawn from a fixed seed: every run of a checker tests the same
/// cases, so a failure in CI is reproduced by running the test again.
fn runner(cases: u32) -> TestRunner {
    let config = Config { cases, failure_persistence: None, ..Config::default() };
    let rng = proptest::test_runner::TestRng::deterministic_rng(config.rng_algorithm);
    TestRunner::new_with_rng(config, rng)
}

/// Runs `check` on `cases` impacts drawn from `setups` with the law `law_for(setup)`;
/// returns the shrunk failing case.
fn check<L: ContactLaw>(
    setups: &impl Strategy<Value = ImpactSetup>,
    cases: u32,
    law_for: impl Fn(&ImpactSetup) -> L,
    check: impl Fn(&ImpactSetup, &ImpactOutcome) -> Result<(), String>,
) -> Result<(), TestError<ImpactSetup>> {
    let mut runner = runner(cases);
    runner.run(setups, |setup| {
        let outcome = plane_impact(&law_for(&setup), &setup);
        check(&setup, &outcome).map_err(TestCaseError::fail)
    })
}

/// The sphere never leaves with more kinetic energy than it came with, beyond `bound`
/// relative (velocity Verlet's error over a contact at 200 steps is about 2.5e-4).
pub fn check_no_energy_gain<L: ContactLaw>(
    setups: &impl Strategy<Value = ImpactSetup>,
    cases: u32,
    bound: f64,
    law_for: impl Fn(&ImpactSetup) -> L,
) -> Result<(), TestError<ImpactSetup>> {
    check(setups, cases, law_for, |_, o| {
        if o.kinetic_after.is_finite() && o.kinetic_after <= o.kinetic_before * (1.0 + bound) {
            Ok(())
        } else {
            Err(format!("kinetic energy {:.6e} J -> {:.6e} J ({:+.3e})", o.kinetic_before, o.kinetic_after, o.kinetic_after / o.kinetic_before - 1.0))
        }
    })
}

/// `|F_t| ≤ μ F_n (1 + bound)` at every step of every contact.
pub fn check_coulomb_limit<L: ContactLaw>(
    setups: &impl Strategy<Value = ImpactSetup>,
    cases: u32,
    bound: f64,
    law_for: impl Fn(&ImpactSetup) -> L,
) -> Result<(), TestError<ImpactSetup>> {
    check(setups, cases, law_for, |_, o| if o.coulomb_excess <= bound { Ok(()) } else { Err(format!("|F_t| exceeded μ F_n by {:.3e}", o.coulomb_excess)) })
}

/// The normal rebound of head-on-ish impacts matches the setup's restitution within
/// `tolerance` relative.
pub fn check_restitution<L: ContactLaw>(
    setups: &impl Strategy<Value = ImpactSetup>,
    cases: u32,
    tolerance: f64,
    law_for: impl Fn(&ImpactSetup) -> L,
) -> Result<(), TestError<ImpactSetup>> {
    check(setups, cases, law_for, |s, o| {
        if (o.normal_restitution - s.restitution).abs() <= tolerance * s.restitution {
            Ok(())
        } else {
            Err(format!("normal restitution {} for e = {}", o.normal_restitution, s.restitution))
        }
    })
}

/// Proptest strategy of small free clusters: 2 to `max_balls` steel balls of radius
/// 0.8–1.2 mm on a jittered line along x with gaps of 5–50 µm, thrown together (each ball
/// towards the cluster's centre at 0.2–5 m/s, plus up to ±0.5 m/s sideways), spinning at up
/// to ±1000 rad/s per axis, with restitution and friction drawn from the ranges; no walls,
/// no gravity; Δt the recommended step; long enough for the collisions (5 µs per ball).
pub fn small_clusters(max_balls: usize, restitution: RangeInclusive<f64>, friction: RangeInclusive<f64>) -> impl Strategy<Value = crate::Scene> {
    let ball = (0.8e-3..1.2e-3f64, 5e-6..50e-6f64, 0.2..5.0f64, [-0.5..0.5f64, -0.5..0.5f64], [-1000.0..1000.0f64, -1000.0..1000.0f64, -1000.0..1000.0f64]);
    (proptest::collection::vec(ball, 2..=max_balls.max(2)), restitution, friction).prop_map(|(balls, e, mu)| {
        let mut scene = crate::Scene::new(1.0, 1.0, vec![crate::scene::Material::new("steel", 200e9, 0.3, 7800.0, e, mu)]);
        let mut x = 0.0;
        let mut centres = Vec::new();
        for (k, &(r, gap, _, _, _)) in balls.iter().enumerate() {
            if k > 0 {
                x += balls[k - 1].0 + gap + r;
            }
            centres.push(x);
        }
        let middle = 0.5 * x;
        for (&(r, _, speed, side, spin), &cx) in balls.iter().zip(&centres) {
            let towards = if cx < middle { speed } else { -speed };
            let id = scene.add_particle(0, r, [cx, 0.0, 0.0], [towards, side[0], side[1]]);
            scene.particles[id].angular_velocity = spin;
        }
        scene.skin = 0.1e-3;
        scene.dt = crate::scales::Scales::of(&scene).recommended_dt;
        scene.t_end = 5e-6 * balls.len() as f64;
        scene
    })
}

/// Runs `scenes` drawn from a strategy through `check(world)` after every step.
fn check_scenes(
    scenes: &impl Strategy<Value = crate::Scene>,
    cases: u32,
    check: impl Fn(&crate::World, &crate::World) -> Result<(), String>,
) -> Result<(), TestError<crate::Scene>> {
    let mut runner = runner(cases);
    runner.run(scenes, |scene| {
        scene.validate().map_err(|e| TestCaseError::reject(e.to_string()))?;
        let initial = crate::World::new(&scene);
        let mut world = initial.clone();
        for _ in 0..scene.steps() {
            world.step();
            check(&initial, &world).map_err(|m| TestCaseError::fail(format!("step {}: {m}", world.steps())))?;
        }
        Ok(())
    })
}

/// Linear momentum `Σ m v` of a free scene (no walls, no gravity) stays within `bound` times
/// `Σ m |v|` of its initial value at every step.
pub fn check_momentum(scenes: &impl Strategy<Value = crate::Scene>, cases: u32, bound: f64) -> Result<(), TestError<crate::Scene>> {
    let momentum = |w: &crate::World| {
        let p = &w.particles;
        let mut total = [0.0; 3];
        let mut scale_sum = 0.0;
        for k in 0..p.len() {
            let v = p.velocity(k);
            total = add(total, scale(v, p.mass[k]));
            scale_sum += p.mass[k] * norm(v);
        }
        (total, scale_sum)
    };
    check_scenes(scenes, cases, |initial, w| {
        let ((p0, s0), (p1, _)) = (momentum(initial), momentum(w));
        let drift = norm(sub(p1, p0));
        if drift <= bound * s0 { Ok(()) } else { Err(format!("momentum moved by {drift:.3e} kg m/s ({:.3e} of Σ m|v|)", drift / s0)) }
    })
}

/// Whenever no contact is active, the kinetic energy (translational and rotational) is not
/// above the initial mechanical energy `E_kin + E_normal` by more than `bound` relative. (At
/// contact-free steps no energy can hide in a spring, so nothing is left to interpretation:
/// what a contact gave back is all kinetic.)
pub fn check_energy(scenes: &impl Strategy<Value = crate::Scene>, cases: u32, bound: f64) -> Result<(), TestError<crate::Scene>> {
    check_scenes(scenes, cases, |initial, w| {
        let e0 = {
            let e = initial.energy();
            e.kinetic_translational + e.kinetic_rotational + (e.elastic - e.spring)
        };
        let (pairs, walls) = w.contacts();
        if pairs + walls > 0 {
            return Ok(());
        }
        let e = w.energy();
        let kinetic = e.kinetic_translational + e.kinetic_rotational;
        if kinetic <= e0 * (1.0 + bound) { Ok(()) } else { Err(format!("kinetic energy {kinetic:.6e} J after contacts, {e0:.6e} J at the start")) }
    })
}

/// `|F_t| ≤ μ F_n (1 + bound)` for every pair contact at every step (`F_t` from the lever
/// `c = −n × F_t`, `|c| = |F_t|`; `F_n = F·n`).
pub fn check_scene_coulomb(scenes: &impl Strategy<Value = crate::Scene>, cases: u32, bound: f64) -> Result<(), TestError<crate::Scene>> {
    check_scenes(scenes, cases, |_, w| {
        let (first, second, f) = w.pair_contacts();
        let p = &w.particles;
        let mu = w.law_friction();
        for (k, (&i, &j)) in first.iter().zip(second).enumerate() {
            if !f.in_contact[k] {
                continue;
            }
            let r = sub(p.position(i as usize), p.position(j as usize));
            let n = scale(r, 1.0 / norm(r));
            let f_n = dot([f.fx[k], f.fy[k], f.fz[k]], n);
            let f_t = norm([f.cx[k], f.cy[k], f.cz[k]]);
            if f_t > mu * f_n * (1.0 + bound) + f64::MIN_POSITIVE {
                return Err(format!("pair ({}, {}): |F_t| = {f_t:.6e} N > μ F_n = {:.6e} N", p.id[i as usize], p.id[j as usize], mu * f_n));
            }
        }
        Ok(())
    })
}
