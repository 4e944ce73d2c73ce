//! The embedding API beyond stepping (issue 8): `World::run_for` with an observer, user
//! body forces (`World::set_body_force`), and steps in a row (`World::steps_while`).

use std::ops::ControlFlow;
use std::sync::Arc;

use granula::scene::{Material, WallKind};
use granula::world::{fastest_lanes, BodyForce, BodyState, WorldOptions};
use granula::{Scene, World};

fn one_ball() -> Scene {
    let mut scene = Scene::new(1e-6, 1e-3, vec![Material::steel()]);
    scene.add_particle(0, 1e-3, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
    scene.validate().expect("valid");
    scene
}

/// Velocity Verlet is exact for a constant force: a free ball under a constant body force
/// follows `x0 + v0 t + F t²/(2m)` to rounding, and `run_for` calls its observer once a step.
#[test]
fn constant_body_force_gives_the_parabola() {
    let scene = one_ball();
    let mut world = World::new(&scene);
    let force = [0.0, 2e-3, -5e-3];
    world.set_body_force(Some(BodyForce(Arc::new(move |_: BodyState| force))));
    let m = world.particles.mass[0];
    let mut calls = 0;
    world.run_for(1e-3, |_| calls += 1);
    assert_eq!(calls, 1000);
    let t = world.time();
    let expected = [1.0 * t, 0.5 * force[1] / m * t * t, 0.5 * force[2] / m * t * t];
    let p = world.particles.position(0);
    for d in 0..3 {
        assert!((p[d] - expected[d]).abs() <= 1e-12 * expected[d].abs().max(1e-9), "axis {d}: {} against {}", p[d], expected[d]);
    }
    // Removing it: the ball then moves at its velocity of that moment.
    let v = world.particles.velocity(0);
    world.set_body_force(None);
    world.run_for(1e-4, |_| {});
    let q = world.particles.position(0);
    assert!((0..3).all(|d| (q[d] - (p[d] + v[d] * 1e-4)).abs() <= 1e-12 * (p[d].abs() + 1e-9)), "{q:?}");
}

/// Five 2 mm steel balls in a slightly sheared column, ball `k` falling at `k` m/s onto the
/// ones below it with sideways speed `vx`: a frictional packing that collides within 20 µs.
fn converging_column(vx: f64) -> Scene {
    let mut scene = Scene::new(1e-8, 2e-5, vec![Material::steel()]);
    for k in 0..5 {
        scene.add_particle(0, 1e-3, [0.1e-3 * k as f64, 0.0, 2.001e-3 * k as f64], [vx, 0.0, -(k as f64)]);
    }
    scene.skin = 1e-4;
    scene
}

/// A body force `m g` moves a frictional packing like the scene's gravity (to rounding: the
/// kick adds `F/m` and `g` in a different order).
#[test]
fn body_force_m_g_is_gravity() {
    let scene = converging_column(0.0);
    let mut with_gravity = scene.clone();
    with_gravity.gravity = [0.0, 0.0, -9.81e3];
    let mut a = World::new(&with_gravity);
    let mut b = World::new(&scene);
    b.set_body_force(Some(BodyForce(Arc::new(|s: BodyState| [0.0, 0.0, -9.81e3 * s.mass]))));
    let mut collisions = 0;
    a.run_for(2e-5, |w| collisions += w.contacts().0);
    b.run_for(2e-5, |_| {});
    for id in 0..5 {
        let (i, j) = (a.slot_of(id).expect("id"), b.slot_of(id).expect("id"));
        let (pa, pb) = (a.particles.position(i), b.particles.position(j));
        assert!((0..3).all(|d| (pa[d] - pb[d]).abs() <= 1e-12), "ball {id}: {pa:?} against {pb:?}");
    }
    assert!(collisions > 0, "the balls should have collided");
}

/// Setting a body force in the middle of a collision re-evaluates the forces without advancing
/// the springs: the contacts stay visible, and setting it a second time (a re-evaluation of
/// the same positions and springs) changes no bit of what follows.
#[test]
fn setting_a_body_force_mid_collision_keeps_the_springs() {
    let scene = converging_column(0.3);
    let mut a = World::new(&scene);
    while a.contacts().0 == 0 {
        a.step();
    }
    for _ in 0..50 {
        a.step();
    }
    let zero = || Some(BodyForce(Arc::new(|_: BodyState| [0.0; 3])));
    let (mut once, mut twice) = (a.clone(), a.clone());
    once.set_body_force(zero());
    twice.set_body_force(zero());
    twice.set_body_force(zero());
    let (before, after) = (a.pair_contacts(), once.pair_contacts());
    assert!(!before.0.is_empty(), "the balls must be in contact");
    assert_eq!((before.0, before.1, &before.2.in_contact), (after.0, after.1, &after.2.in_contact), "the contacts changed");
    for _ in 0..200 {
        once.step();
        twice.step();
    }
    let bits = |w: &World| [&w.particles.x, &w.particles.vx, &w.particles.wy].map(|c| c.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    assert!(bits(&once) == bits(&twice), "a second re-evaluation changed the trajectory: the first changed the springs");
}

/// A user's plane through the `WallShape` trait, written as the built-in plane computes it.
struct UserPlane {
    height: f64,
}

impl granula::kernels::walls::WallShape for UserPlane {
    fn surface(&self, x: [f64; 3]) -> Option<granula::kernels::walls::SurfacePoint> {
        Some(granula::kernels::walls::SurfacePoint { distance: x[2] - self.height, normal: [0.0, 0.0, 1.0], part: 0 })
    }
}

/// A custom wall is searched and contacted like a built-in one: balls bouncing on a user's
/// plane follow the trajectory they follow on the built-in plane, bit for bit.
#[test]
fn custom_wall_shape_matches_the_built_in_plane() {
    use granula::scene::{CustomShape, WallKind};
    let mut scene = Scene::new(2e-8, 2e-5, vec![Material::new("steel", 200e9, 0.3, 7800.0, 0.8, 0.4)]);
    scene.add_particle(0, 1e-3, [0.0, 0.0, 1.0001e-3], [0.5, 0.0, -2.0]);
    let spinning = scene.add_particle(0, 0.8e-3, [3e-3, 0.0, 0.8002e-3], [-0.2, 0.3, -1.0]);
    scene.particles[spinning].angular_velocity = [300.0, -200.0, 0.0];
    scene.skin = 1e-4;
    let mut builtin = scene.clone();
    builtin.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 0);
    let mut custom = scene;
    custom.add_wall("floor", WallKind::Custom(CustomShape(Arc::new(UserPlane { height: 0.0 }))), 0);
    builtin.validate().expect("valid");
    custom.validate().expect("valid");
    let (mut a, mut b) = (World::new(&builtin), World::new(&custom));
    let mut touched = 0;
    a.run_for(2e-5, |w| touched += w.contacts().1);
    b.run_for(2e-5, |_| {});
    assert!(touched > 0, "the balls should have hit the floor");
    assert_eq!(a.particles, b.particles, "the custom plane changed the trajectory");
    assert_eq!(a.wall_forces(), b.wall_forces());
}

/// `World::wall_contacts` lists each particle–wall contact of the last force evaluation with
/// the force whose opposite `wall_forces` sums per part; after `rebuild_contacts` it is empty
/// (its list entries are new, the forces old) until the next step, like `pair_contacts`.
#[test]
fn wall_contacts_sum_to_the_wall_forces_and_empty_after_a_rebuild() {
    use granula::scene::WallKind;
    let mut scene = Scene::new(2e-8, 2e-5, vec![Material::new("steel", 200e9, 0.3, 7800.0, 0.8, 0.4)]);
    scene.add_particle(0, 1e-3, [0.0, 0.0, 1.0001e-3], [0.5, 0.0, -2.0]);
    scene.add_particle(0, 0.8e-3, [3e-3, 0.0, 0.8002e-3], [-0.2, 0.3, -1.0]);
    scene.skin = 1e-4;
    scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 0);
    scene.validate().expect("valid");
    let mut w = World::new(&scene);
    let mut checked = 0;
    for _ in 0..200 {
        w.step();
        let contacts: Vec<_> = w.wall_contacts().collect();
        assert_eq!(contacts.len(), w.contacts().1, "one entry per particle–wall contact");
        let mut sum = [0.0f64; 3];
        for c in &contacts {
            assert_eq!(c.part, 0, "a plane has one part");
            assert!(c.overlap > 0.0 && c.normal == [0.0, 0.0, 1.0], "{c:?}");
            for (s, f) in sum.iter_mut().zip(c.force) {
                *s -= f;
            }
        }
        assert_eq!(sum, w.wall_forces()[0], "the contacts' forces, negated and summed in list order, are the wall's");
        checked += usize::from(!contacts.is_empty());
    }
    assert!(checked > 100, "the balls rest on the floor in most steps: {checked}");
    w.rebuild_contacts();
    assert_eq!(w.wall_contacts().count(), 0, "no wall contacts between a rebuild and the next step");
    assert!(w.pair_contacts().0.is_empty(), "no pair contacts either");
    w.step();
    assert!(w.wall_contacts().count() > 0, "the next step lists them again");
}

/// `World::energy`'s elastic part is found when asked, from the awake contacts of the last
/// evaluation, or from every listed candidate after `rebuild_contacts` (before the next
/// step): the same contacts in the same order, so the same bits, while the list is the same.
#[test]
fn elastic_energy_is_the_same_from_the_awake_contacts_and_from_the_list() {
    let mut w = World::new(&converging_column(0.3));
    let mut loaded = 0;
    for _ in 0..2000 {
        w.step();
        let (e, spring) = (w.energy(), w.spring_energy());
        let mut rebuilt = w.clone();
        rebuilt.rebuild_contacts();
        assert!(rebuilt.pair_contacts().0.is_empty(), "no awake candidates until the next step");
        if rebuilt.candidate_pairs() != w.candidate_pairs() {
            continue;
        }
        let (e2, spring2) = (rebuilt.energy(), rebuilt.spring_energy());
        assert_eq!((e.elastic.to_bits(), spring.to_bits()), (e2.elastic.to_bits(), spring2.to_bits()), "step {}: {e:?} against {e2:?}", w.steps());
        loaded += usize::from(spring > 0.0 && e.elastic > spring);
    }
    assert!(loaded > 200, "contacts with loaded springs in {loaded} steps");
}

/// The bits of what a step leaves in the particles: positions, velocities, spins, forces and
/// torques, slot by slot.
fn state_bits(w: &World) -> Vec<u64> {
    let p = &w.particles;
    [&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz].iter().flat_map(|c| c.iter().map(|v| v.to_bits())).collect()
}

/// `World::steps_while` takes the steps of `World::step` to the bit, though it does each
/// step's second half kick in the next step's first pass: a frictional column under strong
/// gravity falling onto a floor, on one and two threads, with and without the energy ledger,
/// in runs of uneven lengths. Each step's number, time and wall forces handed to the callback
/// are `step`'s, the state after each run is `step`'s, and a `Break` stops after its step.
/// A copy whose pending kick is dropped at the end of a run, or done twice, fails it.
#[test]
fn steps_in_a_row_are_the_steps_of_step() {
    let mut scene = converging_column(0.3);
    scene.gravity = [0.0, 0.0, -9.81e3];
    scene.add_wall("floor", WallKind::Plane { point: [0.0, 0.0, -1.0005e-3], normal: [0.0, 0.0, 1.0] }, 0);
    scene.validate().expect("valid");
    for (threads, energy_ledger) in [(1, false), (2, false), (1, true)] {
        let options = WorldOptions { threads, energy_ledger, ..WorldOptions::default() };
        let (mut one, mut row) = (World::with_options(&scene, options), World::with_options(&scene, options));
        let (mut floor_loaded, mut pairs_loaded) = (0, 0);
        for n in [1, 2, 7, 1, 33, 100, 250, 606, 1000] {
            let mut seen = Vec::new();
            let taken = row.steps_while(n, |s| {
                seen.push((s.step, s.time.to_bits(), s.wall_forces.iter().flatten().map(|f| f.to_bits()).collect::<Vec<_>>()));
                ControlFlow::Continue(())
            });
            assert_eq!(taken, n);
            for (step, time, forces) in seen {
                one.step();
                assert_eq!((step, time), (one.steps(), one.time().to_bits()));
                assert_eq!(forces, one.wall_forces().iter().flatten().map(|f| f.to_bits()).collect::<Vec<_>>(), "wall forces, step {step}, {threads} threads");
                floor_loaded += usize::from(one.wall_forces()[0] != [0.0; 3]);
                pairs_loaded += usize::from(one.contacts().0 > 0);
            }
            assert!(state_bits(&row) == state_bits(&one), "state after {} steps in a row, {threads} threads", row.steps());
            // Compared as printed (the shortest round-trip form, exact): the dissipations are
            // NaN without the ledger.
            assert_eq!(format!("{:?}", row.energy()), format!("{:?}", one.energy()), "energy after {} steps", row.steps());
        }
        assert!(floor_loaded > 100 && pairs_loaded > 500, "floor loaded in {floor_loaded} steps, pair contacts in {pairs_loaded}");
        let start = row.steps();
        let taken = row.steps_while(50, |s| if s.step == start + 3 { ControlFlow::Break(()) } else { ControlFlow::Continue(()) });
        (0..3).for_each(|_| one.step());
        assert_eq!((taken, row.steps()), (3, one.steps()));
        assert!(state_bits(&row) == state_bits(&one), "state after a break");
    }
}

/// `fastest_lanes` times both widths on the scene and picks the one with the lower time (which
/// one is the machine's business; both give the same bits: `tests/threads.rs`).
#[test]
fn fastest_lanes_times_both_widths_and_picks_the_lower() {
    let choice = fastest_lanes(&converging_column(0.3), WorldOptions { energy_ledger: false, ..WorldOptions::default() });
    let [x4, x8] = choice.seconds_per_step;
    assert!(x4.is_finite() && x8.is_finite() && x4 > 0.0 && x8 > 0.0, "{choice:?}");
    let faster = if x8 < x4 { granula::kernels::simd::Width::X8 } else { granula::kernels::simd::Width::X4 };
    assert_eq!(choice.lanes, faster);
}
