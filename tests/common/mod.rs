//! Helpers shared by the integration tests: measuring a two-body collision.
#![allow(dead_code)]

use granula::kernels::vec3::{dot, norm, sub, Vec3};
use granula::{Scene, World};

/// What a two-body collision (two particles, or one particle and a wall) did.
#[derive(Debug, Clone, Copy)]
pub struct Collision {
    /// Time from first to last step with a contact force, s.
    pub duration: f64,
    /// Largest overlap seen, m.
    pub peak_overlap: f64,
    /// Largest normal force magnitude seen, N.
    pub peak_force: f64,
    /// Relative normal velocity before (along the initial line of centres, approaching < 0).
    pub normal_speed_in: f64,
    /// Relative normal velocity after (separating > 0).
    pub normal_speed_out: f64,
    /// The world after the collision.
    pub world_steps: u64,
}

/// Runs `scene` (one or two particles, optionally walls) from its initial state until the
/// contact has ended (or `max_steps`), recording the collision. `overlap_of` gives the
/// current overlap; `normal` is the unit line of impact (from partner to the particle of
/// stable id 0; see [`line_of_centres`]).
pub fn collide(scene: &Scene, normal: Vec3, overlap_of: impl Fn(&World) -> f64, max_steps: u64) -> (Collision, World) {
    scene.validate().expect("valid scene");
    let mut w = World::new(scene);
    // Particles by stable id: the world stores them in Morton order.
    let slot = |w: &World, id: u32| w.slot_of(id).expect("particle exists");
    let rel_v = |w: &World| -> Vec3 {
        let p = &w.particles;
        if p.len() == 2 {
            sub(p.velocity(slot(w, 0)), p.velocity(slot(w, 1)))
        } else {
            p.velocity(0)
        }
    };
    let force_on_0 = |w: &World| norm(w.particles.force(slot(w, 0)));
    let vin = dot(rel_v(&w), normal);
    let (mut first, mut last) = (None, None);
    let mut peak_overlap = 0.0f64;
    let mut peak_force = 0.0f64;
    for _ in 0..max_steps {
        w.step();
        let ov = overlap_of(&w);
        let f = force_on_0(&w);
        if f > 0.0 {
            if first.is_none() {
                first = Some(w.time());
            }
            last = Some(w.time());
        }
        peak_overlap = peak_overlap.max(ov);
        peak_force = peak_force.max(f);
        if first.is_some() && f == 0.0 && ov <= 0.0 {
            break;
        }
    }
    let vout = dot(rel_v(&w), normal);
    let c = Collision {
        duration: match (first, last) {
            (Some(a), Some(b)) => b - a + scene.dt,
            _ => 0.0,
        },
        peak_overlap,
        peak_force,
        normal_speed_in: vin,
        normal_speed_out: vout,
        world_steps: w.steps(),
    };
    (c, w)
}

/// Overlap of the two particles of a world.
pub fn pair_overlap(w: &World) -> f64 {
    let p = &w.particles;
    p.radius[0] + p.radius[1] - norm(sub(p.position(0), p.position(1)))
}

/// The `normal` to pass to [`collide`] for a two-particle `scene`: the unit line of centres
/// from particle 1 to particle 0 (stable ids, i.e. the order they were added).
pub fn line_of_centres(scene: &Scene) -> Vec3 {
    let r = sub(scene.particles[0].position, scene.particles[1].position);
    let d = norm(r);
    [r[0] / d, r[1] / d, r[2] / d]
}
