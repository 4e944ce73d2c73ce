//! The Verlet skin list (docs/model.md, "Neighbour list"; issue 3):
//! * the cell search lists exactly the pairs within `R_i + R_j + s` (against brute force),
//!   and after any displacements of at most `s/2` per particle every contact is listed;
//! * a dense impact run with the skin list gives bitwise the same trajectory and wall
//!   forces as the every-step reference search, and switching the skin check off is caught;
//! * tangential springs survive rebuilds and Morton re-sorts unchanged.

use granula::kernels::vec3::{dot, norm, scale, sub};
use granula::internals::neighbour::{CellSearch, Spheres};
use granula::internals::packing::{fcc_block, rng, uniform};
use granula::scene::{Material, WallKind};
use granula::world::{NeighbourMode, Resort, WorldOptions};
use granula::{Scene, World};
use proptest::prelude::*;

/// Brute-force O(N²) list of slot pairs `a < b` with `|x_a − x_b| < R_a + R_b + margin`.
fn brute_force(x: &[[f64; 3]], r: &[f64], margin: f64) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for a in 0..x.len() {
        for b in a + 1..x.len() {
            let reach = r[a] + r[b] + margin;
            let d = sub(x[a], x[b]);
            if dot(d, d) < reach * reach {
                out.push((a as u32, b as u32));
            }
        }
    }
    out
}

fn search(x: &[[f64; 3]], r: &[f64], margin: f64) -> Vec<(u32, u32)> {
    let col = |d: usize| -> Vec<f64> { x.iter().map(|p| p[d]).collect() };
    let (cx, cy, cz) = (col(0), col(1), col(2));
    let id: Vec<u32> = (0..x.len() as u32).collect();
    let (mut first, mut second, mut keys) = (Vec::new(), Vec::new(), Vec::new());
    CellSearch::default().find(Spheres { x: &cx, y: &cy, z: &cz, radius: r, id: &id }, margin, &mut first, &mut second, &mut keys);
    assert!(keys.windows(2).all(|w| w[0] < w[1]), "keys sorted and unique");
    first.into_iter().zip(second).collect()
}

/// A random polydisperse cloud: radii in `[r_min, r_max]`, centres in a box sized for
/// roughly the given volume fraction (overlaps allowed: the search must not care).
fn cloud() -> impl Strategy<Value = (Vec<[f64; 3]>, Vec<f64>, f64, u64)> {
    (2usize..160, 0.05f64..0.6, 1.0f64..8.0, 0.0f64..0.5, any::<u64>()).prop_map(|(n, fraction, ratio, skin_rel, seed)| {
        let mut g = rng(seed);
        let r_min = 1e-3;
        let r: Vec<f64> = (0..n).map(|_| r_min * (1.0 + (ratio - 1.0) * uniform(&mut g))).collect();
        let volume: f64 = r.iter().map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r).sum::<f64>() / fraction;
        let side = volume.cbrt();
        let x: Vec<[f64; 3]> = (0..n).map(|_| [side * uniform(&mut g), side * uniform(&mut g), side * uniform(&mut g)]).collect();
        (x, r, skin_rel * r_min, seed)
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// The cell search equals brute force, and after moving each sphere by at most `s/2`
    /// (Euclidean) every pair in contact was listed.
    #[test]
    fn list_holds_every_contact_after_half_skin_moves((x, r, skin, seed) in cloud()) {
        let listed = search(&x, &r, skin);
        prop_assert_eq!(&listed, &brute_force(&x, &r, skin));
        let mut g = rng(seed ^ 0x5eed);
        let moved: Vec<[f64; 3]> = x.iter().map(|p| {
            // A random direction scaled to a random length ≤ s/2.
            let d = [uniform(&mut g) - 0.5, uniform(&mut g) - 0.5, uniform(&mut g) - 0.5];
            let len = norm(d).max(1e-300);
            let step = 0.5 * skin * uniform(&mut g);
            let dx = scale(d, step / len);
            [p[0] + dx[0], p[1] + dx[1], p[2] + dx[2]]
        }).collect();
        for (a, b) in brute_force(&moved, &r, 0.0) {
            prop_assert!(listed.binary_search(&(a, b)).is_ok(), "contact {a}-{b} after moves was not listed");
        }
        for &(a, b) in &listed {
            let (a, b) = (a as usize, b as usize);
            prop_assert!(norm(sub(x[a], x[b])) < r[a] + r[b] + skin * (1.0 + 1e-12));
        }
    }
}

/// The benchmark material with the given friction.
fn steel(friction: f64) -> Material {
    Material { friction, ..Material::steel() }
}

/// A dense FCC block of 2 mm steel balls (gap 0.5 % of R) thrown at 160 m/s at a rod whose
/// head sits just above the block, in a frictional (μ = 0.3, e = 0.9) paper-damping scene.
fn dense_impact(count: usize, steps: u64) -> Scene {
    let r = 1e-3;
    let dt = 1e-8;
    let mut scene = Scene::new(dt, dt * steps as f64, vec![steel(0.3)]);
    scene.skin = 1e-4;
    scene.damping = granula::kernels::damping::DampingMode::Paper;
    let centres = fcc_block(count, r, 0.005, 0.002, 7);
    let (mut top, mut mid) = (f64::NEG_INFINITY, [0.0; 3]);
    for c in &centres {
        top = top.max(c[2]);
        mid = [mid[0] + c[0] / count as f64, mid[1] + c[1] / count as f64, 0.0];
    }
    for c in centres {
        scene.add_particle(0, r, c, [0.0, 0.0, 160.0]);
    }
    scene.add_wall(
        "rod",
        WallKind::Rod { tip: [mid[0], mid[1], top + r + 1e-5], axis: [0.0, 0.0, 1.0], radius: 5e-3, length: 0.03 },
        0,
    );
    scene
}

/// Final state (by stable id) and the wall-force history of a run.
fn trajectory(scene: &Scene, options: WorldOptions) -> (Vec<[f64; 9]>, Vec<[f64; 3]>, World) {
    scene.validate().expect("valid scene");
    let mut w = World::with_options(scene, options);
    let mut forces = Vec::new();
    for _ in 0..scene.steps() {
        w.step();
        forces.extend_from_slice(w.wall_forces());
    }
    let p = &w.particles;
    let mut state = vec![[0.0; 9]; p.len()];
    for k in 0..p.len() {
        state[p.id[k] as usize] = [p.x[k], p.y[k], p.z[k], p.vx[k], p.vy[k], p.vz[k], p.wx[k], p.wy[k], p.wz[k]];
    }
    (state, forces, w)
}

/// The bits of every component, in order (states of nine, forces of three components).
fn bits<const N: usize>(v: &[[f64; N]]) -> Vec<u64> {
    v.iter().flatten().map(|x| x.to_bits()).collect()
}

/// The skin list and the every-step reference, with the same Morton re-sort rule, give
/// bitwise the same trajectory: the storage order follows the motion only, the accumulation
/// order is fixed by partner slots, non-contacting candidates add exact zeros, and pair
/// forces are exactly antisymmetric, so how the list was built cannot show in the bits.
/// With the skin check off, contacts are missed and the run differs.
#[test]
fn skin_list_matches_every_step_search_bitwise() {
    let scene = dense_impact(3000, 2000);
    // Re-sort whenever particles may have moved a fifth of a cell: many re-sorts in the run.
    let resort = Resort::AfterCells(0.2);
    let verlet = WorldOptions { resort, ..WorldOptions::default() };
    let (state_v, forces_v, w) = trajectory(&scene, verlet);
    let stats = w.list_stats();
    assert!(stats.builds >= 20, "the run must exercise many rebuilds, got {}", stats.builds);
    assert!(stats.resorts >= 5, "and several Morton re-sorts, got {}", stats.resorts);
    let head_peak = forces_v.chunks(2).map(|f| f[0][2].abs()).fold(0.0, f64::max);
    assert!(head_peak > 1e3, "the balls must hit the head hard (peak {head_peak} N)");

    let reference = WorldOptions { neighbours: NeighbourMode::Reference, resort, ..WorldOptions::default() };
    let (state_r, forces_r, _) = trajectory(&scene, reference);
    assert_eq!(bits(&forces_v), bits(&forces_r), "wall-force histories differ");
    assert_eq!(bits(&state_v), bits(&state_r), "final states differ");

    let broken = WorldOptions { skip_skin_check: true, ..verlet };
    let (state_b, forces_b, _) = trajectory(&scene, broken);
    assert!(bits(&state_b) != bits(&state_r) && bits(&forces_b) != bits(&forces_r), "a stale list must be detected");
}

/// Splits a pair force into its normal and tangential parts along the pair's normal.
fn normal_and_tangential(w: &World, id_a: u32, id_b: u32) -> Option<(f64, [f64; 3])> {
    let (a, b) = (w.slot_of(id_a)?, w.slot_of(id_b)?);
    let (first, second, f) = w.pair_contacts();
    let found = (0..first.len()).find(|&k| {
        (first[k] as usize, second[k] as usize) == (a, b) || (first[k] as usize, second[k] as usize) == (b, a)
    });
    let p = &w.particles;
    let Some(k) = found.filter(|&k| f.in_contact[k]) else {
        // Not evaluated or not touching: the pair must be apart, and carries no force.
        let gap = norm(sub(p.position(a), p.position(b))) - p.radius[a] - p.radius[b];
        assert!(gap >= 0.0, "pair ({id_a}, {id_b}) overlaps by {} m but has no force", -gap);
        return Some((0.0, [0.0; 3]));
    };
    let i = first[k] as usize;
    let j = second[k] as usize;
    let d = sub(p.position(i), p.position(j));
    let n = scale(d, 1.0 / norm(d));
    let force = [f.fx[k], f.fy[k], f.fz[k]];
    let fnorm = dot(force, n);
    let ft = sub(force, scale(n, fnorm));
    // Report in the orientation (id_a, id_b) so both runs compare the same quantity.
    let sign = if p.id[i] == id_a { 1.0 } else { -1.0 };
    Some((fnorm, scale(ft, sign)))
}

/// Two frictional contacts, one sliding and one sticking, each a pair of balls squeezed
/// between two plane walls, persist while far-away free balls at 100 m/s force a rebuild
/// every ~50 steps and a Morton re-sort every ~210 steps. Their tangential force history is
/// bitwise that of a run whose list is never rebuilt and never re-sorted. (The chains keep their relative
/// Morton order here; a pair whose orientation flips at a re-sort is covered by
/// `swapping_a_pair_negates_its_force_and_spring` and by the bitwise dense-impact test.)
#[test]
fn springs_survive_rebuilds_and_resorts() {
    let r = 1e-3;
    let dt = 1e-8;
    let steps = 3000;
    let mu = 0.3;
    // The walls are frictionless (the pair default takes the smaller μ), so only the A–B
    // contacts carry tangential forces.
    let mut scene = Scene::new(dt, dt * steps as f64, vec![steel(mu), Material::new("wall", 200e9, 0.3, 7800.0, 0.9, 0.0)]);
    scene.skin = 1e-4;
    // Two chains wall–A–B–wall along x, 0.4 % overlap at each contact.
    let squeeze = 0.004 * r;
    let length = 4.0 * r - 3.0 * squeeze;
    for (chain, y) in [(0usize, 0.0), (1, 0.012)] {
        scene.add_particle(0, r, [r - squeeze, y, 0.0], [0.0; 3]);
        let b = scene.add_particle(0, r, [3.0 * r - 2.0 * squeeze, y, 0.0], [0.0; 3]);
        // Spin B about z: its contact point with A moves along y. Fast spin (50 m/s at the
        // contact, far more than friction can stop in the run) slides; slow spin sticks.
        scene.particles[b].angular_velocity = [0.0, 0.0, if chain == 0 { 5e4 } else { 20.0 }];
    }
    scene.add_wall("left", WallKind::Plane { point: [0.0; 3], normal: [1.0, 0.0, 0.0] }, 1);
    scene.add_wall("right", WallKind::Plane { point: [length, 0.0, 0.0], normal: [-1.0, 0.0, 0.0] }, 1);
    // Free balls in the slab between the walls, far from the chains, flying apart in the
    // plane of the slab: they drive rebuilds and re-sorts and touch nothing.
    let mut g = rng(11);
    for k in 0..24 {
        let v = [0.0, uniform(&mut g) - 0.5, uniform(&mut g) - 0.5];
        let v = scale(v, 100.0 / norm(v));
        // A 6 × 4 grid 15 mm apart around the chains (which lie in the row z = 0).
        let (iy, iz) = (k % 6, k / 6);
        let z = [-0.03, -0.015, 0.015, 0.03][iz];
        scene.add_particle(0, r, [0.5 * length, 0.015 * iy as f64 - 0.03, z], v);
    }
    scene.validate().expect("valid scene");

    let history = |options: WorldOptions| {
        let mut w = World::with_options(&scene, options);
        let mut h = Vec::new();
        for _ in 0..steps {
            w.step();
            for (a, b) in [(0, 1), (2, 3)] {
                h.push(normal_and_tangential(&w, a, b).unwrap_or_else(|| panic!("DEBUG step {} pair {a},{b} slots {:?} {:?} awake {:?} {:?}", w.steps(), w.slot_of(a), w.slot_of(b), w.pair_contacts().0, w.pair_contacts().1)));
            }
        }
        (h, w.list_stats())
    };
    let (moving, stats) = history(WorldOptions { resort: Resort::AfterCells(0.1), ..WorldOptions::default() });
    assert!(stats.builds >= 21, "at least 20 rebuilds, got {}", stats.builds - 1);
    assert!(stats.resorts >= 5, "at least 5 Morton re-sorts, got {}", stats.resorts);
    let (fixed, fixed_stats) = history(WorldOptions { skip_skin_check: true, resort: Resort::Never, ..WorldOptions::default() });
    assert_eq!(fixed_stats.builds, 1, "the comparison run never rebuilds");

    let sliding_steps = moving.chunks(2).filter(|c| norm(c[0].1) >= mu * c[0].0 * (1.0 - 1e-9)).count();
    let sticking_max = moving.chunks(2).map(|c| norm(c[1].1) / (mu * c[1].0)).fold(0.0, f64::max);
    let sticking_peak = moving.chunks(2).map(|c| norm(c[1].1)).fold(0.0, f64::max);
    assert!(sliding_steps as f64 >= 0.9 * steps as f64, "chain 0 slides: {sliding_steps} of {steps} steps at the Coulomb limit");
    assert!(sticking_max < 0.9, "chain 1 sticks: |F_t|/μF_n reached {sticking_max}");
    assert!(sticking_peak > 1e-2, "chain 1 carries a real tangential spring force, peak {sticking_peak} N");
    let flat = |h: &[(f64, [f64; 3])]| -> Vec<u64> { h.iter().flat_map(|(n, t)| [*n, t[0], t[1], t[2]]).map(f64::to_bits).collect() };
    assert_eq!(flat(&moving), flat(&fixed), "tangential force histories differ");
}

/// A random frictional contact between two particles of a small world.
fn contact_world() -> impl Strategy<Value = (World, [f64; 3])> {
    (
        1e-4f64..0.3,
        prop::array::uniform3(-1.0f64..1.0),
        prop::array::uniform3(-10.0f64..10.0),
        prop::array::uniform3(-1e4f64..1e4),
        prop::array::uniform3(-1e4f64..1e4),
        prop::array::uniform3(-1e-5f64..1e-5),
        0.5f64..2.0,
        0.05f64..1.0,
    )
        .prop_filter("a direction", |t| norm(t.1) > 1e-3)
        .prop_map(|(overlap_rel, dir, v, wi, wj, spring, ratio, e)| {
            let (ri, rj) = (1e-3, 1e-3 * ratio);
            let n = scale(dir, 1.0 / norm(dir));
            let d = (ri + rj) * (1.0 - overlap_rel * ri.min(rj) / (ri + rj));
            let glass = Material::new("glass", 63e9, 0.24, 2500.0, e, 0.5);
            let mut scene = Scene::new(1e-8, 1e-8, vec![Material { restitution: e, ..steel(0.3) }, glass]);
            scene.add_particle(0, ri, scale(n, d), v);
            scene.add_particle(1, rj, [0.0; 3], [0.0; 3]);
            scene.particles[0].angular_velocity = wi;
            scene.particles[1].angular_velocity = wj;
            (World::new(&scene), spring)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// Evaluating a pair as (j, i) with the spring negated gives exactly the negated force,
    /// the same torque lever `c = −n × F_t` and the negated updated spring: the orientation
    /// a Morton re-sort gives a pair cannot change a bit of the trajectory.
    #[test]
    fn swapping_a_pair_negates_its_force_and_spring((world, spring) in contact_world()) {
        use granula::kernels::hertz_mindlin::{hertz_mindlin, PairLaw};
        use granula::kernels::reference::pair_kinematics;
        let p = &world.particles;
        let law = PairLaw { youngs_modulus: 1.1e11, shear_modulus: 4.2e10, gamma_n: 0.3, gamma_t: 0.25, friction: 0.4 };
        let kij = pair_kinematics(p, 0, 1).expect("overlapping");
        let kji = pair_kinematics(p, 1, 0).expect("overlapping");
        let (mut sij, mut sji) = (spring, [-spring[0], -spring[1], -spring[2]]);
        let fij = hertz_mindlin(&law, &kij, &mut sij, 1e-8);
        let fji = hertz_mindlin(&law, &kji, &mut sji, 1e-8);
        // Exact equality of real values: a zero may come out as +0 one way and −0 the other,
        // which cannot reach the trajectory (every force sum starts at +0, and x ± 0 = x).
        let neg = |v: [f64; 3]| [-v[0], -v[1], -v[2]];
        prop_assert_eq!(fij.force, neg(fji.force));
        prop_assert_eq!(sij, neg(sji));
        let c = |k: &granula::kernels::contact::ContactKinematics, f: [f64; 3]| {
            granula::kernels::vec3::cross(k.normal, f).map(|x| -x)
        };
        prop_assert_eq!(c(&kij, fij.tangential), c(&kji, fji.tangential));
    }
}

/// A sphere far from all others makes the grid coarse (the cell count is capped), so most
/// spheres share a cell: the search must stay exact (and bounded in memory).
#[test]
fn runaway_sphere_keeps_the_search_exact() {
    let r = vec![1e-3; 400];
    let mut x: Vec<[f64; 3]> = fcc_block(399, 1e-3, 0.01, 0.0, 5);
    x.push([1e6, -1e6, 3e5]);
    assert_eq!(search(&x, &r, 1e-4), brute_force(&x, &r, 1e-4));
}

/// The SIMD pair kernel (the default) and the scalar reference give bitwise the same dense
/// impact: same operation sequence per contact, same accumulation order.
#[test]
fn simd_kernel_trajectory_matches_reference_bitwise() {
    use granula::world::Kernel;
    let scene = dense_impact(2000, 1000);
    let (state_s, forces_s, w) = trajectory(&scene, WorldOptions { kernel: Kernel::Simd, ..WorldOptions::default() });
    assert!(w.contacts().0 > 100, "the impact must create many contacts");
    let (state_r, forces_r, _) = trajectory(&scene, WorldOptions { kernel: Kernel::Reference, ..WorldOptions::default() });
    assert_eq!(bits(&forces_s), bits(&forces_r), "wall-force histories differ");
    assert_eq!(bits(&state_s), bits(&state_r), "final states differ");
}

/// A loose cloud (neighbour gaps about two skins) thrown as a whole at 160 m/s with random
/// relative velocities of up to 40 m/s per axis, colliding among itself: the list, measured
/// in its frame (the centre of the velocities at each build), rebuilds for the relative
/// motion only, yet misses no contact (bitwise the every-step search); a stale list is
/// detected, and so is a rebuild fraction three times too large.
#[test]
fn list_frame_rebuilds_for_relative_motion_only() {
    let (r, dt, steps) = (1e-3, 1e-8, 3000u64);
    let mut scene = Scene::new(dt, dt * steps as f64, vec![steel(0.3)]);
    scene.skin = 1e-4;
    let mut g = rng(11);
    for c in fcc_block(1500, r, 0.1, 0.05, 3) {
        let v = [0.0, 0.0, 160.0].map(|base| base + 80.0 * uniform(&mut g) - 40.0);
        scene.add_particle(0, r, c, v);
    }
    let (state_v, _, w) = trajectory(&scene, WorldOptions::default());
    let stats = w.list_stats();
    let (state_r, _, reference) = trajectory(&scene, WorldOptions { neighbours: NeighbourMode::Reference, ..WorldOptions::default() });
    assert!(reference.contacts().0 > 100, "the cloud must collide ({} contacts at the end)", reference.contacts().0);
    assert!(bits(&state_v) == bits(&state_r), "final states differ");
    // In the frame: Σ max |v − V| Δt ≤ 40 √3 m/s · 30 µs ≈ 2.1 mm, one build per s/2 = 50 µm;
    // without it Σ v_max Δt ≈ 200 m/s · 30 µs = 6 mm would need about 120.
    assert!((10..=60).contains(&stats.builds), "builds {} (frame {:?})", stats.builds, stats.frame);
    assert!((stats.frame[2] - 160.0).abs() < 40.0, "frame {:?}", stats.frame);
    let broken = WorldOptions { skip_skin_check: true, ..WorldOptions::default() };
    let (state_b, _, _) = trajectory(&scene, broken);
    assert!(bits(&state_b) != bits(&state_r), "a stale list must be detected");
}

/// Balls flying together at 100 m/s onto a fixed plane 0.3 mm away (three skins): they do not
/// move in the list's frame, so only the walls' criterion (a sphere's own displacement,
/// `WALL_REBUILD_FRACTION`) rebuilds the lists in time for the plane; they bounce, bitwise
/// as with the every-step search.
#[test]
fn walls_rebuild_the_list_of_spheres_at_rest_in_its_frame() {
    let (r, dt, steps) = (1e-3, 1e-8, 3000u64);
    let mut scene = Scene::new(dt, dt * steps as f64, vec![steel(0.3)]);
    scene.skin = 1e-4;
    for c in fcc_block(40, r, 0.01, 0.0, 1) {
        scene.add_particle(0, r, c, [0.0, 0.0, -100.0]);
    }
    let bottom = scene.particles.iter().map(|p| p.position[2]).fold(f64::INFINITY, f64::min);
    scene.add_wall("floor", WallKind::Plane { point: [0.0, 0.0, bottom - r - 3e-4], normal: [0.0, 0.0, 1.0] }, 0);
    let (state_v, forces_v, w) = trajectory(&scene, WorldOptions::default());
    assert!(w.list_stats().builds >= 2, "the floor must force a rebuild");
    assert!(state_v.iter().any(|s| s[5] > 0.0), "some ball must bounce off the floor");
    let (state_r, forces_r, _) = trajectory(&scene, WorldOptions { neighbours: NeighbourMode::Reference, ..WorldOptions::default() });
    assert!(bits(&forces_v) == bits(&forces_r), "wall-force histories differ");
    assert!(bits(&state_v) == bits(&state_r), "final states differ");
}
