//! The embedding API beyond stepping (issue 8): `World::run_for` with an observer, and user
//! body forces (`World::set_body_force`).

use std::sync::Arc;

use granula::scene::Material;
use granula::world::{BodyForce, BodyState};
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

/// A body force `m g` moves a frictional packing like the scene's gravity (to rounding: the
/// kick adds `F/m` and `g` in a different order).
#[test]
fn body_force_m_g_is_gravity() {
    let mut scene = Scene::new(1e-8, 2e-5, vec![Material::steel()]);
    for k in 0..5 {
        scene.add_particle(0, 1e-3, [0.1e-3 * k as f64, 0.0, 2.001e-3 * k as f64], [0.0, 0.0, -(k as f64)]);
    }
    scene.skin = 1e-4;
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
