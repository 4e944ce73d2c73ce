//! The extreme-case matrix of issue 6: stiff, soft, slow, fast, polydisperse, strongly and
//! weakly damped, frictionless and very frictional contacts, a ball resting on a wall for a
//! million steps, an impact along a lattice line, exactly touching balls, coincident centres.
//! Every case either runs within its physical checks, with the stability watch
//! (`granula::watch`) passing after every step, or is refused with a clear message; none
//! panics or produces a non-finite number.
//!
//! Time steps are the recommended ones of the scene's scales (`Scales::recommended_dt`,
//! about 100 steps per collision or 0.1 t_Rayleigh), as a user would run them; the
//! restitution bounds below are wider than `tests/restitution.rs`'s 0.5 % (1200 steps per
//! collision) by the first-order error of the half-step damping at ~100 steps.
//!
//! Not here: "a dense packing compressed by a moving plane" needs moving walls, which granula
//! does not have yet.

mod common;

use common::{collide, line_of_centres, pair_overlap};
use granula::kernels::vec3::{norm, Vec3};
use granula::scales::Scales;
use granula::scene::{Material, WallKind};
use granula::watch::{Instability, Watch, MAX_OVERLAP_FRACTION};
use granula::{Scene, World};

/// Two equal balls of `material` (R = 1 mm) closing head-on at `v` along x, a gap of 2.5
/// steps apart, at the recommended time step.
fn head_on(material: Material, radius_2: f64, v: f64) -> Scene {
    let mut scene = Scene::new(1.0, 1.0, vec![material]);
    let r = 1e-3;
    scene.add_particle(0, r, [r, 0.0, 0.0], [-0.5 * v, 0.0, 0.0]);
    scene.add_particle(0, radius_2, [-radius_2, 0.0, 0.0], [0.5 * v, 0.0, 0.0]);
    let dt = Scales::of(&scene).recommended_dt;
    let gap = 2.5 * v * dt;
    scene.particles[0].position[0] += 0.5 * gap;
    scene.particles[1].position[0] -= 0.5 * gap;
    scene.dt = dt;
    scene.t_end = dt * 1e6;
    scene
}

/// Steps `world` `steps` times, checking the watch after each step and that every force is
/// finite; returns the first instability.
fn watched_steps(world: &mut World, scene: &Scene, steps: u64) -> Result<(), Instability> {
    let watch = Watch::new(world, scene);
    for _ in 0..steps {
        world.step();
        watch.check(world)?;
        let p = &world.particles;
        assert!((0..p.len()).all(|k| p.force(k).iter().chain(&p.torque(k)).all(|x| x.is_finite())), "a non-finite force at step {}", world.steps());
    }
    Ok(())
}

/// E from 1 MPa to 10 TPa and speeds from 1 mm/s to 2 km/s: where Hertz's peak overlap at
/// that speed stays within the watch's limit, the collision runs, ends, and rebounds with the
/// prescribed e = 0.9 within 3 %; where it does not (soft and fast), the watch stops the run
/// with an overlap message naming both balls.
#[test]
fn stiffness_and_speed_matrix() {
    for youngs_modulus in [1e6, 1e9, 1e11, 1e13] {
        for v in [1e-3, 1.0, 100.0, 2000.0] {
            let material = Material::new("m", youngs_modulus, 0.3, 7800.0, 0.9, 0.3);
            let scene = head_on(material, 1e-3, v);
            scene.validate().expect("valid scene");
            let scales = Scales::of(&scene);
            let case = format!("E = {youngs_modulus:e} Pa, v = {v} m/s");
            let collision = scales.collision.expect("a collision");
            let steps = (3.0 * collision.duration / scene.dt) as u64 + 10;
            if scales.peak_overlap_fraction > MAX_OVERLAP_FRACTION {
                let mut world = World::new(&scene);
                match watched_steps(&mut world, &scene, steps) {
                    Err(Instability::Overlap { contact, .. }) => {
                        assert!(contact == "particles 0 and 1" || contact == "particles 1 and 0", "{case}: {contact}")
                    }
                    other => panic!("{case}: Hertz overlap {:.0} % of R, expected the watch to stop the run, got {other:?}", 100.0 * scales.peak_overlap_fraction),
                }
                continue;
            }
            let mut world = World::new(&scene);
            watched_steps(&mut world, &scene, steps).unwrap_or_else(|e| panic!("{case}: {e}"));
            let (c, w) = collide(&scene, line_of_centres(&scene), pair_overlap, steps);
            Watch::new(&World::new(&scene), &scene).check(&w).unwrap_or_else(|e| panic!("{case}: {e}"));
            let e = c.normal_speed_out / -c.normal_speed_in;
            assert!(c.duration > 0.0 && pair_overlap(&w) <= 0.0, "{case}: the collision did not end");
            assert!((e - 0.9).abs() <= 0.03 * 0.9, "{case}: restitution {e}, prescribed 0.9");
            assert!(c.peak_overlap <= 1.05 * collision.peak_overlap, "{case}: overlap {} above Hertz's {}", c.peak_overlap, collision.peak_overlap);
        }
    }
}

/// A 1 mm ball against a 0.05 mm one (radius ratio 1:20) at 10 m/s, e = 0.5: the time step
/// follows the small ball; the collision rebounds with e within 3 % and conserves momentum.
#[test]
fn radius_ratio_one_to_twenty() {
    let scene = head_on(Material::new("steel", 200e9, 0.3, 7800.0, 0.5, 0.3), 0.05e-3, 10.0);
    scene.validate().expect("valid");
    let steps = (3.0 * Scales::of(&scene).collision.expect("collision").duration / scene.dt) as u64 + 10;
    let p0 = momentum(&World::new(&scene));
    let (c, w) = collide(&scene, line_of_centres(&scene), pair_overlap, steps);
    let e = c.normal_speed_out / -c.normal_speed_in;
    assert!((e - 0.5).abs() <= 0.03 * 0.5, "restitution {e}, prescribed 0.5");
    let p1 = momentum(&w);
    let scale = norm(p0).max(1e-30);
    assert!((0..3).all(|d| (p1[d] - p0[d]).abs() <= 1e-12 * scale.max(1e-3 * 10.0)), "momentum {p0:?} -> {p1:?}");
    Watch::new(&World::new(&scene), &scene).check(&w).expect("watch");
}

fn momentum(w: &World) -> Vec3 {
    let p = &w.particles;
    let mut m = [0.0; 3];
    for k in 0..p.len() {
        for (d, v) in p.velocity(k).iter().enumerate() {
            m[d] += p.mass[k] * v;
        }
    }
    m
}

/// A ball hitting a plane at 10 m/s and 45° for e from 0.01 to 1 and μ from 0 to 1: the
/// normal rebound follows e (within 3 %, or 0.005 absolute at e = 0.01), the tangential
/// speed never grows, the energy never rises beyond the watch's tolerance, nothing is NaN.
#[test]
fn restitution_and_friction_matrix() {
    for e in [0.01, 0.3, 0.7, 1.0] {
        for mu in [0.0, 0.5, 1.0] {
            let mut scene = Scene::new(1.0, 1.0, vec![Material::new("steel", 200e9, 0.3, 7800.0, e, mu)]);
            let r = 1e-3;
            let v = 10.0 / 2f64.sqrt();
            scene.add_particle(0, r, [0.0, 0.0, r], [v, 0.0, -v]);
            scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 0);
            scene.dt = Scales::of(&scene).recommended_dt;
            scene.particles[0].position[2] += 2.5 * v * scene.dt;
            scene.t_end = 1.0;
            scene.validate().expect("valid");
            let case = format!("e = {e}, μ = {mu}");
            let steps = (4.0 * Scales::of(&scene).collision.expect("collision").duration / scene.dt) as u64 + 10;
            let overlap = |w: &World| r - w.particles.z[0];
            let (c, w) = collide(&scene, [0.0, 0.0, 1.0], overlap, steps);
            Watch::new(&World::new(&scene), &scene).check(&w).unwrap_or_else(|err| panic!("{case}: {err}"));
            let measured = c.normal_speed_out / -c.normal_speed_in;
            let tolerance = (0.03 * e).max(0.005);
            assert!((measured - e).abs() <= tolerance, "{case}: normal restitution {measured}");
            let vt = w.particles.vx[0];
            assert!(vt.is_finite() && vt <= v * (1.0 + 1e-12) && vt >= -1e-9, "{case}: tangential speed {v} -> {vt}");
            if mu == 0.0 {
                assert_eq!(vt, v, "{case}: a frictionless contact changed the tangential speed");
            }
        }
    }
}

/// A ball resting on a plane under gravity for a million steps, started at its static Hertz
/// overlap: it stays there (within 1e-6 of the overlap), does not drift sideways, and its
/// jitter does not grow (the vertical speed over the last 1000 steps is no larger than over
/// the first 1000, plus rounding).
#[test]
fn ball_resting_on_a_wall_for_a_million_steps() {
    let (r, g) = (1e-3, 9.81);
    let steel = Material::steel();
    let mut scene = Scene::new(1.0, 1.0, vec![steel.clone()]);
    scene.gravity = [0.0, 0.0, -g];
    scene.add_particle(0, r, [0.0, 0.0, r], [0.0; 3]);
    scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 0);
    // Static overlap: m g = 4/3 Y* sqrt(R) δ^(3/2), with the wall's Y* for steel on steel.
    let y = steel.youngs_modulus / (2.0 * (1.0 - steel.poisson_ratio * steel.poisson_ratio));
    let m = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * steel.density;
    let delta = (m * g / (4.0 / 3.0 * y * r.sqrt())).powf(2.0 / 3.0);
    scene.particles[0].position[2] = r - delta;
    scene.dt = Scales::of(&scene).recommended_dt;
    scene.validate().expect("valid");
    let mut world = World::new(&scene);
    let watch = Watch::new(&world, &scene);
    let (mut early, mut late) = (0.0f64, 0.0f64);
    let steps = 1_000_000u64;
    for k in 0..steps {
        world.step();
        let vz = world.particles.vz[0].abs();
        if k < 1000 {
            early = early.max(vz);
        } else if k >= steps - 1000 {
            late = late.max(vz);
        }
        if k % 10_000 == 0 {
            watch.check(&world).expect("watch");
        }
    }
    let p = &world.particles;
    assert_eq!((p.x[0], p.y[0]), (0.0, 0.0), "the ball drifted sideways");
    let overlap = r - p.z[0];
    assert!((overlap - delta).abs() <= 1e-6 * delta + 1e-15, "overlap {overlap} against the static {delta}");
    assert!(late <= early + 1e-12, "jitter grew: |v_z| {early} m/s in the first 1000 steps, {late} in the last");
}

/// Five balls on the x axis, the first moving at 10 m/s along it (normals exactly along an
/// axis, zero tangential velocity): no spin or sideways motion appears, momentum is conserved,
/// nothing is NaN.
#[test]
fn impact_along_a_lattice_line() {
    let r = 1e-3;
    let mut scene = Scene::new(1.0, 1.0, vec![Material::steel()]);
    for k in 0..5 {
        let v = if k == 0 { 10.0 } else { 0.0 };
        scene.add_particle(0, r, [-(k as f64) * 2.0 * r * (1.0 + 1e-6), 0.0, 0.0], [v, 0.0, 0.0]);
    }
    scene.particles.reverse();
    scene.dt = Scales::of(&scene).recommended_dt;
    scene.skin = 0.1 * r;
    scene.validate().expect("valid");
    let mut world = World::new(&scene);
    let p0 = momentum(&world);
    watched_steps(&mut world, &scene, 2000).expect("watch");
    let p = &world.particles;
    for k in 0..p.len() {
        assert_eq!((p.y[k], p.z[k], p.vy[k], p.vz[k]), (0.0, 0.0, 0.0, 0.0), "ball {k} left the line");
        assert_eq!((p.wx[k], p.wy[k], p.wz[k]), (0.0, 0.0, 0.0), "ball {k} spins");
    }
    let p1 = momentum(&world);
    assert!((p1[0] - p0[0]).abs() <= 1e-12 * p0[0].abs(), "momentum {p0:?} -> {p1:?}");
}

/// Two balls whose centres are exactly 2R apart (δ = 0) and at rest: no force, no motion,
/// for 100 steps.
#[test]
fn exactly_touching_balls_feel_nothing() {
    let r = 1e-3;
    let mut scene = Scene::new(1e-8, 1e-6, vec![Material::steel()]);
    scene.add_particle(0, r, [0.0; 3], [0.0; 3]);
    scene.add_particle(0, r, [2.0 * r, 0.0, 0.0], [0.0; 3]);
    scene.skin = 0.1 * r;
    scene.validate().expect("valid");
    let mut world = World::new(&scene);
    watched_steps(&mut world, &scene, 100).expect("watch");
    let p = &world.particles;
    for k in 0..2 {
        assert_eq!(p.force(k), [0.0; 3]);
        assert_eq!(p.velocity(k), [0.0; 3]);
    }
    assert_eq!(world.contacts(), (0, 0));
}

/// Coincident centres are refused when the scene is validated, naming both particles: the
/// normal would be 0/0.
#[test]
fn coincident_centres_are_refused() {
    let mut scene = Scene::new(1e-8, 1e-6, vec![Material::steel()]);
    scene.add_particle(0, 1e-3, [0.0; 3], [0.0; 3]);
    scene.add_particle(0, 1e-3, [0.0; 3], [1.0, 0.0, 0.0]);
    let err = scene.validate().expect_err("coincident centres must be refused").to_string();
    assert!(err.contains("particle") && err.contains('0') && err.contains('1'), "unclear message: {err}");
}

/// A ball leaving the scene's bounds stops the run with its id and position; a scene whose
/// particle starts outside them is refused at validation, naming it.
#[test]
fn leaving_the_bounds_stops_the_run() {
    let mut scene = Scene::new(1e-7, 1e-3, vec![Material::steel()]);
    scene.add_particle(0, 1e-3, [0.0; 3], [0.0; 3]);
    scene.add_particle(0, 1e-3, [5e-3, 0.0, 0.0], [100.0, 0.0, 0.0]);
    scene.bounds = Some([[-1e-2; 3], [1e-2; 3]]);
    scene.validate().expect("valid");
    let mut world = World::new(&scene);
    match watched_steps(&mut world, &scene, 10_000) {
        Err(Instability::OutOfBounds { id, position, .. }) => {
            assert_eq!(id, 1);
            assert!(position[0] > 1e-2 && position[0] < 1e-2 + 100.0 * 2e-7, "stopped late: {position:?}");
        }
        other => panic!("expected the bounds to stop the run, got {other:?}"),
    }
    scene.particles[1].position = [2e-2, 0.0, 0.0];
    let err = scene.validate().expect_err("a particle outside the bounds").to_string();
    assert!(err.contains("simulation.bounds") && err.contains("particle 1"), "{err}");
}

/// A dense packing of 400 balls (jittered FCC, gaps 2 % of R) in a closed box (six planes)
/// pressed into its floor by 10⁴ g for 0.5 ms: no check of the watch fires after any step,
/// nothing is non-finite, every ball stays in the box, the largest overlap is of the order
/// of a ball under the weight of the column above it and far below the watch's limit, and
/// the kinetic energy has fallen below that of a 1 mm fall.
#[test]
fn packing_compressed_in_a_closed_box() {
    use granula::internals::packing::{fcc_block, rng, uniform};
    let r = 1e-3;
    let g = 9.81e4;
    let mut scene = Scene::new(1.0, 1.0, vec![Material::steel()]);
    scene.gravity = [0.0, 0.0, -g];
    let mut random = rng(3);
    for c in fcc_block(400, r, 0.02, 0.01, 5) {
        let v = [0.0; 3].map(|_| 0.1 * (2.0 * uniform(&mut random) - 1.0));
        scene.add_particle(0, r, c, v);
    }
    let lo = [0, 1, 2].map(|d| scene.particles.iter().map(|p| p.position[d]).fold(f64::INFINITY, f64::min) - r * 1.01);
    let hi = [0, 1, 2].map(|d| scene.particles.iter().map(|p| p.position[d]).fold(f64::NEG_INFINITY, f64::max) + r * 1.01);
    for d in 0..3 {
        let mut n = [0.0; 3];
        n[d] = 1.0;
        scene.add_wall(&format!("low{d}"), WallKind::Plane { point: lo, normal: n }, 0);
        n[d] = -1.0;
        scene.add_wall(&format!("high{d}"), WallKind::Plane { point: hi, normal: n }, 0);
    }
    scene.bounds = Some([lo, hi]);
    scene.skin = 0.1 * r;
    // The scales bound the speeds by free fall over t_end.
    scene.t_end = 5e-4;
    scene.dt = Scales::of(&scene).recommended_dt;
    scene.validate().expect("valid");
    let mut world = World::new(&scene);
    // 0.5 ms: free fall would be 12 mm, twice the box height; the packing is pressed into
    // the floor and its kinetic energy mostly damped out.
    let steps = scene.steps();
    watched_steps(&mut world, &scene, steps).expect("watch");
    let worst = world.max_overlap().map_or(0.0, |o| o.fraction);
    let static_overlap = {
        // A ball under the weight of the column above it: order of magnitude of the overlap.
        let m = world.particles.mass[0];
        let y = 200e9 / (2.0 * (1.0 - 0.09));
        let column = 5.0 * m * g;
        (column / (4.0 / 3.0 * y * (0.5 * r).sqrt())).powf(2.0 / 3.0) / r
    };
    eprintln!("dt {:.3e} s, {steps} steps, largest overlap {worst:.3e} R (a ball under five weights: {static_overlap:.3e} R)", scene.dt);
    assert!(worst > 0.1 * static_overlap && worst < 0.05, "largest overlap {worst} of R under 1e4 g");
    let e = world.energy();
    assert!(e.kinetic_translational.is_finite() && e.kinetic_translational < 0.5 * world.particles.mass.iter().sum::<f64>() * (g * 1e-3), "not settling: kinetic energy {}", e.kinetic_translational);
}
