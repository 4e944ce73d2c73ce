//! The dynamic phases: the pour, the freeze and the settlings, each a [`World`] run under
//! gravity in the container until at rest (module docs of [`super`], steps 2, 3 and 5).

use std::time::Instant;

use super::job::{Paused, PhaseEnd, State};
use super::{PackControl, PackError, PackOptions, PackPhase, PackProgress, PhaseReport, CHECK_EVERY};
use crate::scene::{Material, ParticleSpec, Scene, WallKind};
use crate::world::{World, WorldOptions};

/// The dynamic phase `phase` (pour, freeze or a settling) of a pack of `o`.
pub(super) fn settle_phase(o: &PackOptions, phase: PackPhase) -> Settle {
    let e_ref = o.reference_energy();
    match phase {
        // Soft and frictionless, from rest, until landed and nearly at rest.
        PackPhase::Pour => Settle {
            phase,
            youngs_modulus: o.soft_youngs_modulus,
            friction: 0.0,
            restitution: o.pour_restitution,
            gravity: o.gravity,
            speed: o.fall_speed(),
            min_time: (2.0 * o.initial_height() / o.gravity).sqrt(),
            max_time: o.max_pour_time,
            field: "max_pour_time",
            threshold: o.pour_kinetic_ratio * e_ref,
            force_tolerance: f64::INFINITY,
        },
        // Friction on, same stiffness, to rest.
        PackPhase::Freeze => Settle {
            phase,
            youngs_modulus: o.soft_youngs_modulus,
            friction: o.friction,
            restitution: o.restitution,
            gravity: o.gravity,
            speed: o.fall_speed(),
            min_time: 0.0,
            max_time: o.max_freeze_time,
            field: "max_freeze_time",
            threshold: o.freeze_kinetic_ratio * e_ref,
            force_tolerance: f64::INFINITY,
        },
        // Settling with friction at each stiffness of the ladder, the last the real one
        // with the final thresholds.
        _ => {
            let moduli = o.settle_moduli();
            let stage = match phase {
                PackPhase::Settle(k) => usize::from(k).clamp(1, moduli.len()),
                _ => 1,
            };
            Settle {
                phase,
                youngs_modulus: moduli[stage - 1],
                friction: o.friction,
                restitution: o.restitution,
                gravity: o.gravity,
                speed: o.settle_speed,
                min_time: 0.0,
                max_time: o.max_settle_time,
                field: "max_settle_time",
                threshold: if stage == moduli.len() { o.kinetic_ratio * e_ref } else { o.stage_kinetic_ratio * e_ref },
                force_tolerance: o.force_tolerance,
            }
        }
    }
}

/// One dynamic phase: a settling under gravity in the container.
pub(super) struct Settle {
    phase: PackPhase,
    /// Young's modulus of balls and walls, Pa.
    youngs_modulus: f64,
    /// Friction coefficient.
    friction: f64,
    /// Coefficient of restitution.
    restitution: f64,
    /// Gravitational acceleration along −z, m/s².
    gravity: f64,
    /// Collision speed that sets the time step ([`PackOptions::dt`]), m/s.
    speed: f64,
    /// The stopping test is not applied before this simulated time, s.
    min_time: f64,
    /// Longest simulated time, s, and the option that sets it.
    max_time: f64,
    field: &'static str,
    /// Kinetic energy at rest, J.
    threshold: f64,
    /// Largest unbalanced force at rest over a ball's weight.
    force_tolerance: f64,
}

/// Runs the phase `s` from `state` until the simulated time is at least `s.min_time`, the
/// kinetic energy at most `s.threshold` and the largest unbalanced force at most
/// `s.force_tolerance` weights (tested every [`CHECK_EVERY`] steps, not at the start: a
/// phase may start at rest but out of equilibrium), and writes the final state back.
/// Returns the phase report and the final kinetic energy (J), largest speed (m/s) and
/// largest unbalanced force over the weight.
///
/// `resumed`: the phase's world where a checkpoint left it (and the phase's wall-clock
/// seconds before). The phase stops early, returning [`PhaseEnd::Paused`], after a block of
/// steps during which `control`'s interrupt was raised or which passed a multiple of its
/// `checkpoint_every`.
pub(super) fn settle(
    o: &PackOptions,
    s: &Settle,
    state: &mut State,
    resumed: Option<Box<World>>,
    seconds_before: f64,
    control: &PackControl<'_>,
    progress: &mut dyn FnMut(PackProgress),
) -> Result<PhaseEnd, PackError> {
    let t0 = Instant::now();
    let phase = s.phase;
    let dt = o.dt(s.youngs_modulus, s.speed);
    let scene = settle_scene(o, s, state);
    let mut world = match resumed {
        Some(world) => world,
        None => {
            if phase != PackPhase::Freeze {
                scene.validate().map_err(|source| PackError::Scene { phase, source })?;
            } else {
                // The freeze starts from the pour's soft contacts, which overlap by up to a few per
                // cent of R under the weight of the column, by design, while scenes refuse initial
                // overlaps above MAX_INITIAL_OVERLAP (a guard against mistakes in scene files). So
                // its settings are validated with one ball, and the state is checked to be finite.
                let mut probe = scene.clone();
                probe.particles.truncate(1);
                probe.validate().map_err(|source| PackError::Scene { phase, source })?;
                let finite = |v: &[[f64; 3]]| v.iter().all(|a| a.iter().all(|x| x.is_finite()));
                if !(finite(&state.position) && finite(&state.velocity) && finite(&state.spin)) {
                    return Err(PackError::Diverged { phase });
                }
            }
            let options = WorldOptions { threads: o.threads, energy_ledger: false, ..WorldOptions::default() };
            Box::new(World::with_options(&scene, options))
        }
    };
    let max_steps = (s.max_time / dt).ceil() as u64;
    let (mut ke, mut vmax) = kinetic(&world);
    let mut force = unbalanced(&world, s.gravity);
    loop {
        let steps = world.steps();
        let done = steps > 0 && world.time() >= s.min_time && ke <= s.threshold && force <= s.force_tolerance;
        progress(PackProgress {
            phase,
            done: steps,
            total: max_steps,
            time: world.time(),
            residual: ke,
            target: s.threshold,
            finished: done,
        });
        if done {
            break;
        }
        if steps >= max_steps {
            return Err(PackError::NotSettled {
                phase,
                field: s.field,
                time: world.time(),
                kinetic_energy: ke,
                threshold: s.threshold,
                force,
                force_tolerance: s.force_tolerance,
            });
        }
        let before = world.time();
        for _ in 0..CHECK_EVERY {
            world.step();
            if s.friction > 0.0 {
                stop_spins(&mut world);
            }
        }
        (ke, vmax) = kinetic(&world);
        force = unbalanced(&world, s.gravity);
        if !(ke.is_finite() && force.is_finite()) {
            return Err(PackError::Diverged { phase });
        }
        if control.interrupted() {
            return Ok(PhaseEnd::Paused(Paused::Settle(world), seconds_before + t0.elapsed().as_secs_f64(), true));
        }
        if let Some(every) = control.checkpoint_every.filter(|_| control.checkpoint.is_some()) {
            if (world.time() / every).floor() > (before / every).floor() {
                return Ok(PhaseEnd::Paused(Paused::Settle(world), seconds_before + t0.elapsed().as_secs_f64(), false));
            }
        }
    }
    let p = &world.particles;
    for k in 0..p.len() {
        let id = p.id[k] as usize;
        state.position[id] = [p.x[k], p.y[k], p.z[k]];
        state.velocity[id] = [p.vx[k], p.vy[k], p.vz[k]];
        state.spin[id] = [p.wx[k], p.wy[k], p.wz[k]];
    }
    Ok(PhaseEnd::Done(PhaseReport {
        phase,
        youngs_modulus: s.youngs_modulus,
        friction: s.friction,
        restitution: s.restitution,
        steps: world.steps(),
        dt,
        simulated_time: world.time(),
        seconds: seconds_before + t0.elapsed().as_secs_f64(),
        residual: ke,
        target: s.threshold,
        max_unbalanced_force: force,
        max_speed: vmax,
    }))
}

/// The scene of the dynamic phase `s` from `state` (the balls, the container of the balls'
/// material).
pub(super) fn settle_scene(o: &PackOptions, s: &Settle, state: &State) -> Scene {
    let dt = o.dt(s.youngs_modulus, s.speed);
    let material = Material::new("ball", s.youngs_modulus, o.poisson_ratio, o.density, s.restitution, s.friction);
    let mut scene = Scene::new(dt, s.max_time, vec![material]);
    scene.gravity = [0.0, 0.0, -s.gravity];
    // 5 % of the diameter, as the scene default: the list lives ~s/(2 v Δt) steps.
    scene.skin = 0.1 * o.radius;
    for k in 0..state.position.len() {
        scene.particles.push(ParticleSpec {
            material: 0,
            radius: o.radius,
            position: state.position[k],
            velocity: state.velocity[k],
            angular_velocity: state.spin[k],
        });
    }
    // The walls are of the balls' material: the container is "the same steel".
    let axis = [0.0, 0.0, 1.0];
    let cylinder = WallKind::Cylinder { point: [0.0; 3], axis, radius: o.container_radius, inside: true, length: f64::INFINITY };
    scene.add_wall("container", cylinder, 0);
    scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: axis }, 0);
    scene
}

/// Sets every angular velocity to zero.
fn stop_spins(world: &mut World) {
    let p = &mut world.particles;
    for col in [&mut p.wx, &mut p.wy, &mut p.wz] {
        col.iter_mut().for_each(|w| *w = 0.0);
    }
}

/// Largest unbalanced force `|F + m g|` on a ball over its weight `m |g|`.
fn unbalanced(world: &World, g: f64) -> f64 {
    let p = &world.particles;
    let mut worst = 0.0f64;
    for k in 0..p.len() {
        let w = p.mass[k] * g;
        let f = [p.fx[k], p.fy[k], p.fz[k] - w];
        worst = worst.max((f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt() / w);
    }
    worst
}

/// Kinetic energy `Σ ½ m v² + ½ I ω²` (J) and the largest speed (m/s), summed in stable-id
/// order so that the value does not depend on the storage order.
fn kinetic(world: &World) -> (f64, f64) {
    let p = &world.particles;
    let n = p.len();
    let mut slot = vec![0usize; n];
    for k in 0..n {
        slot[p.id[k] as usize] = k;
    }
    let mut e = 0.0;
    let mut v2max = 0.0f64;
    for &k in &slot {
        let v2 = p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k] + p.vz[k] * p.vz[k];
        let w2 = p.wx[k] * p.wx[k] + p.wy[k] * p.wy[k] + p.wz[k] * p.wz[k];
        e += 0.5 * p.mass[k] * v2 + 0.5 / p.inv_inertia[k] * w2;
        v2max = v2max.max(v2);
    }
    (e, v2max.sqrt())
}
