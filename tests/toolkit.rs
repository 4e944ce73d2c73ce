//! `granula::testing` (issue 8, item 4): granula's own law passes the toolkit's checkers, a
//! deliberately broken law (it pushes the sphere along its sliding direction at grazing
//! incidence) is caught with a shrunk counterexample, and the toolkit's sphere–plane
//! integrator agrees with the world on the same impact.

use granula::kernels::contact::{ContactForce, ContactKinematics};
use granula::kernels::vec3::{add, dot, norm, scale, sub, Vec3};
use granula::scene::{Material, WallKind};
use granula::testing::{check_coulomb_limit, check_no_energy_gain, check_restitution, impact_setups, plane_impact, steel_law, ImpactSetup};
use granula::kernels::contact::ContactModel;
use granula::kernels::hertz_mindlin::PairLaw;
use granula::{Scene, World};

/// Cases per check.
const CASES: u32 = 64;

#[test]
fn granula_law_passes_the_checkers() {
    let law = |s: &ImpactSetup| steel_law(s.restitution, s.friction);
    check_no_energy_gain(&impact_setups(0.5..=1.0, 0.0..=1.0), CASES, 1e-3, law).expect("no energy gain");
    // The rounded cap is proved within 5.6e-16 relative (proofs/coulomb_cap_rounding*).
    check_coulomb_limit(&impact_setups(0.05..=1.0, 0.05..=1.0), CASES, 1e-15, law).expect("Coulomb limit");
    // 200 steps per collision: the half-step damping's first-order error is below 2 %.
    check_restitution(&impact_setups(0.1..=1.0, 0.0..=1.0), CASES, 0.02, law).expect("restitution");
}

/// Hertz–Mindlin plus a push of 5 % of the normal force along the sliding velocity whenever
/// the contact slides three times faster than it closes: an energy source at grazing
/// incidence (or with fast spin).
#[derive(Clone, Copy, Debug)]
struct GrazingPush(PairLaw);

impl ContactModel for GrazingPush {
    type History = Vec3;

    fn force(&self, c: &ContactKinematics, spring: &mut Vec3, dt: f64) -> ContactForce {
        let mut out = self.0.force(c, spring, dt);
        let v_n = dot(c.relative_velocity, c.normal);
        let v_t = sub(c.relative_velocity, scale(c.normal, v_n));
        if norm(v_t) > 3.0 * v_n.abs() && norm(v_t) > 0.0 {
            let push = scale(v_t, 0.05 * out.normal / norm(v_t));
            out.force = add(out.force, push);
            out.tangential = add(out.tangential, push);
        }
        out
    }
    fn elastic_energy(&self, radius: f64, overlap: f64, spring: &Vec3) -> (f64, f64) {
        self.0.elastic_energy(radius, overlap, spring)
    }
    fn elastic_normal_force(&self, radius: f64, overlap: f64) -> f64 {
        self.0.elastic_normal_force(radius, overlap)
    }
    fn friction(&self) -> Option<f64> {
        None
    }
}

#[test]
fn a_law_that_injects_energy_at_grazing_incidence_is_caught() {
    let result = check_no_energy_gain(&impact_setups(0.5..=1.0, 0.0..=1.0), 256, 1e-3, |s| GrazingPush(steel_law(s.restitution, s.friction)));
    let err = result.expect_err("the broken law must fail");
    let text = format!("{err}");
    assert!(text.contains("kinetic energy"), "{text}");
    // The shrunk case slides at least three times faster than it closes at first touch (by
    // its incidence, its spin, or both): where the push acts.
    if let proptest::test_runner::TestError::Fail(_, s) = err {
        let (sin, cos) = s.incidence.sin_cos();
        let v = [s.speed * sin, 0.0, -s.speed * cos];
        // Contact-point velocity v − (R ω) × n with n = +z.
        let w = s.spin;
        let v_t = [v[0] - s.radius * w[1], v[1] + s.radius * w[0]];
        let sliding = (v_t[0] * v_t[0] + v_t[1] * v_t[1]).sqrt();
        assert!(sliding > 3.0 * s.speed * cos * 0.9, "shrunk to a case the push does not act on: {s:?}");
    } else {
        panic!("expected a failing case: {text}");
    }
}

#[test]
fn toolkit_impact_agrees_with_the_world() {
    let setup = ImpactSetup { speed: 3.0, incidence: 40f64.to_radians(), spin: [0.0, 500.0, 0.0], restitution: 0.7, friction: 0.3, radius: 1e-3, density: 7800.0 };
    let toolkit = plane_impact(&steel_law(0.7, 0.3), &setup);
    let mut scene = Scene::new(1.0, 1.0, vec![Material::new("steel", 200e9, 0.3, 7800.0, 0.7, 0.3)]);
    let (s, c) = setup.incidence.sin_cos();
    let id = scene.add_particle(0, 1e-3, [0.0; 3], [3.0 * s, 0.0, -3.0 * c]);
    scene.particles[id].angular_velocity = setup.spin;
    scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 0);
    scene.dt = toolkit.dt;
    // The toolkit's start: 1.5 normal steps above the plane.
    scene.particles[id].position[2] = 1e-3 + 1.5 * 3.0 * c * scene.dt;
    scene.validate().expect("valid");
    let mut w = World::new(&scene);
    let mut touched = false;
    for _ in 0..100_000 {
        w.step();
        if w.contacts().1 > 0 {
            touched = true;
        } else if touched {
            break;
        }
    }
    let e = w.energy();
    let world_after = e.kinetic_translational + e.kinetic_rotational;
    let world_restitution = w.particles.vz[0] / (3.0 * c);
    // The same steps of the same law: equal up to the rounding of the kicks (the world
    // multiplies by a stored 1/m, the toolkit divides).
    assert!((world_restitution / toolkit.normal_restitution - 1.0).abs() < 1e-9, "world {world_restitution}, toolkit {}", toolkit.normal_restitution);
    assert!((world_after / toolkit.kinetic_after - 1.0).abs() < 1e-9, "world {world_after} J, toolkit {} J", toolkit.kinetic_after);
}

/// The scene checkers on granula's own world: momentum of free clusters to rounding, no
/// energy gain beyond Verlet's error at the recommended step, the Coulomb limit to rounding.
#[test]
fn granula_world_passes_the_scene_checkers() {
    use granula::testing::{check_energy, check_momentum, check_scene_coulomb, small_clusters};
    // Each step adds ± pair forces in a fixed order: the sum drifts by rounding only.
    check_momentum(&small_clusters(5, 0.1..=1.0, 0.0..=1.0), 16, 1e-12).expect("momentum");
    // Verlet's energy error left after a contact at the recommended step (about 100 steps per
    // collision) is below 1e-4 of the collision energy (tests/impacts.rs bounds 200 steps at
    // 1e-3 with room to spare).
    check_energy(&small_clusters(5, 0.5..=1.0, 0.0..=1.0), 16, 1e-3).expect("energy");
    check_scene_coulomb(&small_clusters(5, 0.1..=1.0, 0.05..=1.0), 16, 1e-12).expect("Coulomb");
}
