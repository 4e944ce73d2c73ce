//! A toolkit for property-testing contact laws (feature `testing`, on by default): a
//! [`ContactLaw`] trait, granula's law behind it ([`HertzMindlinLaw`]), a sphere–plane impact
//! integrated with velocity Verlet exactly as the world does it ([`plane_impact`]), proptest
//! strategies of impacts ([`impact_setups`]) and invariant checkers that run a law over those
//! strategies and return the shrunk counterexample when an invariant fails
//! ([`check_no_energy_gain`], [`check_coulomb_limit`], [`check_restitution`]).
//!
//! A user tests their own law by implementing [`ContactLaw`]:
//!
//! ```
//! use granula::testing::{check_no_energy_gain, impact_setups, HertzMindlinLaw};
//! let result = check_no_energy_gain(&impact_setups(0.5..=1.0, 0.0..=1.0), 32, 1e-3, |s| HertzMindlinLaw::steel(s.restitution, s.friction));
//! assert!(result.is_ok(), "{result:?}");
//! ```

use std::ops::RangeInclusive;

use granula_kernels::damping::{damping_coefficients, DampingMode};
use granula_kernels::hertz_mindlin::{hertz_mindlin, ContactForce, ContactKinematics, PairLaw};
use granula_kernels::material::{effective_shear_modulus, effective_youngs_modulus, sphere_inertia, sphere_mass};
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

/// granula's Hertz–Mindlin law with MODEL.md's constants.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzMindlinLaw(pub PairLaw);

impl HertzMindlinLaw {
    /// Steel on a steel plane (E = 200 GPa, ν = 0.3) with restitution `e` (exact damping) and
    /// friction `mu`.
    pub fn steel(e: f64, mu: f64) -> Self {
        let (gamma_n, gamma_t) = damping_coefficients(DampingMode::Exact, e);
        HertzMindlinLaw(PairLaw {
            youngs_modulus: effective_youngs_modulus(200e9, 0.3, 200e9, 0.3),
            shear_modulus: effective_shear_modulus(200e9, 0.3, 200e9, 0.3),
            gamma_n,
            gamma_t,
            friction: mu,
        })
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
    let t_c = 2.868 * (m * m / (r * y * y * setup.speed)).powf(0.2);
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

/// Runs `check` on `cases` impacts drawn from `setups` with the law `law_for(setup)`;
/// returns the shrunk failing case.
fn check<L: ContactLaw>(
    setups: &impl Strategy<Value = ImpactSetup>,
    cases: u32,
    law_for: impl Fn(&ImpactSetup) -> L,
    check: impl Fn(&ImpactSetup, &ImpactOutcome) -> Result<(), String>,
) -> Result<(), TestError<ImpactSetup>> {
    let mut runner = TestRunner::new(Config { cases, failure_persistence: None, ..Config::default() });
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
