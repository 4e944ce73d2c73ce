//! Determinism of the fast paths on a dense frictional impact: the same run with 1, 2 and 3
//! threads, with each SIMD lane width, and with the contact horizons off, gives the same
//! bits (wall forces every step, final particle state). The sums that threads share out
//! have a fixed order (`src/world.rs`: chunked sums, a fixed tree over the kernel's blocks,
//! per-slot list order in the accumulation), and the horizons skip only pairs that the law
//! would give zero force. The energy account is bitwise the same for any thread count; its
//! contact tallies are summed lane by lane over the awake candidates' blocks, so another lane
//! width or another awake set adds the same terms in another order, and the account is then
//! compared within the bound of that reordering.

use granula::kernels::simd::Width;
use granula::internals::packing::{fcc_block, rng, uniform};
use granula::scene::{Material, Scene, WallKind};
use granula::world::{World, WorldOptions};

/// A dense jittered FCC block of 5000 steel balls (0.1 % gaps) thrown at 160 m/s onto the
/// rod, each ball with a random extra velocity of up to 5 m/s per axis (so that collisions
/// start everywhere after some 20 steps while other pairs stay apart) and a random spin (so
/// that friction acts from the first contact).
fn impact_scene() -> Scene {
    let r = 1e-3;
    let mut scene = Scene::new(1e-8, 400e-8, vec![Material::steel()]);
    scene.skin = 1e-4;
    let mut g = rng(3);
    let centres = fcc_block(5000, r, 1e-3, 4e-4, 5);
    let (mut top, mut cx, mut cy) = (f64::NEG_INFINITY, 0.0, 0.0);
    for c in &centres {
        top = top.max(c[2] + r);
        cx += c[0] / centres.len() as f64;
        cy += c[1] / centres.len() as f64;
    }
    for c in centres {
        let v = [0.0, 0.0, 160.0].map(|x| x + 10.0 * uniform(&mut g) - 5.0);
        let id = scene.add_particle(0, r, c, v);
        scene.particles[id].angular_velocity = [0.0; 3].map(|_| 2000.0 * uniform(&mut g) - 1000.0);
    }
    scene.add_wall("rod", WallKind::Rod { tip: [cx, cy, top - 1e-3], axis: [0.0, 0.0, 1.0], radius: 0.01, length: 0.05 }, 0);
    scene.validate().expect("valid scene");
    scene
}

/// What a run is compared by: the bits of the wall forces after every step and of the final
/// state by stable id; the energy account; the candidate evaluations over the run.
struct Run {
    forces: Vec<u64>,
    state: Vec<u64>,
    energy: [f64; 5],
    evaluations: u64,
    max_contacts: usize,
}

fn run(scene: &Scene, options: WorldOptions) -> Run {
    let mut world = World::with_options(scene, options);
    let mut forces = Vec::new();
    let mut max_contacts = 0;
    for _ in 0..scene.steps() {
        world.step();
        forces.extend(world.wall_forces().iter().flatten().map(|f| f.to_bits()));
        max_contacts = max_contacts.max(world.contacts().0);
    }
    let p = &world.particles;
    let mut state = vec![[0u64; 12]; p.len()];
    for k in 0..p.len() {
        let row = [p.x[k], p.y[k], p.z[k], p.vx[k], p.vy[k], p.vz[k], p.wx[k], p.wy[k], p.wz[k], p.fx[k], p.fy[k], p.fz[k]];
        state[p.id[k] as usize] = row.map(f64::to_bits);
    }
    let e = world.energy();
    let energy = [e.kinetic_translational, e.kinetic_rotational, e.elastic, e.dissipated_damping, e.dissipated_friction];
    Run { forces, state: state.into_iter().flatten().collect(), energy, evaluations: world.list_stats().evaluated, max_contacts }
}

/// `γ_n = n u / (1 − n u)`, `u = 2⁻⁵³`: any order of summing `n` terms is within `γ_n` of their
/// absolute sum (Higham, *Accuracy and Stability of Numerical Algorithms*, §4.2).
fn gamma(n: u64) -> f64 {
    let nu = n as f64 * f64::EPSILON / 2.0;
    nu / (1.0 - nu)
}

#[test]
fn threads_lane_widths_and_horizons_change_no_bit() {
    let scene = impact_scene();
    let base = WorldOptions { threads: 1, lanes: Width::X4, ..WorldOptions::default() };
    let b = run(&scene, base);
    assert!(b.max_contacts > 2000, "the run must be a dense impact, got {} contacts", b.max_contacts);
    assert!(b.forces.iter().any(|&f| f64::from_bits(f) != 0.0), "the balls must hit the rod");
    for threads in [1, 2, 3] {
        for lanes in [Width::X4, Width::X8] {
            for horizons in [true, false] {
                let options = WorldOptions { threads, lanes, horizons, ..base };
                let r = run(&scene, options);
                assert!(r.forces == b.forces, "wall forces differ with {threads} threads, {lanes:?}, horizons {horizons}");
                assert!(r.state == b.state, "final state differs with {threads} threads, {lanes:?}, horizons {horizons}");
                if lanes == base.lanes && horizons == base.horizons {
                    // The same lanes and blocks: the energy account's sums in the same order.
                    let bits = |e: &[f64; 5]| e.map(f64::to_bits);
                    assert!(bits(&r.energy) == bits(&b.energy), "energy account differs with {threads} threads");
                } else {
                    // Other lanes or other awake blocks group the contact tallies' terms
                    // differently (a lane sums its own contacts): the same terms in another
                    // order, so within γ_N of the account's scale, N the evaluations of both.
                    let scale: f64 = b.energy.iter().chain(&r.energy).map(|e| e.abs()).sum();
                    let bound = 2.0 * gamma(b.evaluations + r.evaluations) * scale;
                    for (k, (x, y)) in r.energy.iter().zip(&b.energy).enumerate() {
                        assert!((x - y).abs() <= bound, "energy term {k} differs by {:e} (bound {bound:e}) with {threads} threads, {lanes:?}, horizons {horizons}", (x - y).abs());
                    }
                }
            }
        }
    }
}

/// A pair that separates at a step where the list happens to be rebuilt is given its horizon
/// by the rebuild, not by the law, and is not evaluated again until it can touch: its spring
/// must then be the law's (zero once apart), not the one it had while touching. Two balls
/// collide obliquely (so that the spring is loaded), part, and are pulled back together by a
/// harmonic trap, colliding again and again; a third ball far away moves more than half the
/// skin per step in the list's frame (12 000 m/s, 6 000 m/s from the centre of the
/// velocities), so that the list is rebuilt at every step (every separation happens at a
/// rebuild, and every pair asleep is evaluated first at a step where it may already touch).
#[test]
fn horizons_change_no_bit_for_a_pair_that_parts_at_a_rebuild() {
    use granula::world::{BodyForce, BodyState};
    let r = 1e-3;
    let mut scene = Scene::new(1e-8, 8000e-8, vec![Material::steel()]);
    scene.skin = 1e-4;
    // Each ball trapped about a rest point 1 µm short of touching the other's, starting
    // there toward it: amplitude 1 m/s / ω = 3.3 µm, so they collide, part and come back.
    let rest = [[-r - 1e-6, 0.0, 0.0], [r + 1e-6, 0.0, 0.0]];
    scene.add_particle(0, r, rest[0], [1.0, 0.6, 0.2]);
    scene.add_particle(0, r, rest[1], [-1.0, -0.6, -0.2]);
    scene.add_particle(0, r, [0.0, 1.0, 0.0], [0.0, 12000.0, 0.0]);
    scene.validate().expect("valid scene");
    let trap = move |s: BodyState| {
        let Some(c) = rest.get(s.id as usize) else {
            return [0.0; 3];
        };
        let k = s.mass * 9e10;
        [0, 1, 2].map(|d| -k * (s.position[d] - c[d]))
    };
    let run = |horizons: bool| {
        let options = WorldOptions { threads: 1, lanes: Width::X4, horizons, ..WorldOptions::default() };
        let mut world = World::with_options(&scene, options);
        world.set_body_force(Some(BodyForce(std::sync::Arc::new(trap))));
        let (mut bits, mut touching, mut partings) = (Vec::new(), false, 0);
        for _ in 0..scene.steps() {
            world.step();
            let p = &world.particles;
            bits.extend([p.x[0], p.y[0], p.z[0], p.wx[0], p.wy[0], p.wz[0]].map(f64::to_bits));
            let now = world.contacts().0 > 0;
            partings += usize::from(touching && !now);
            touching = now;
        }
        (bits, partings, world.list_stats().builds)
    };
    let (on, partings, builds) = run(true);
    let (off, _, _) = run(false);
    assert!(partings >= 2, "the balls must part and collide again, parted {partings} times");
    assert!(builds >= scene.steps(), "the list must be rebuilt every step, {builds} builds");
    assert!(on == off, "the horizons changed the trajectory");
}
