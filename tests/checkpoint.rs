//! Checkpoints (issue 9, library part): a frictional dense impact run N steps straight and
//! N/2 steps + checkpoint file + a world read back from it + N/2 steps end bitwise equal
//! (state, wall forces every step, energies), with 1 and 2 threads, and when continued with
//! another kernel variant, lane width and thread count (state and wall forces bitwise, the
//! energy account within the bound of the reordering that another lane width makes of the
//! contact tallies' sums, as in `tests/threads.rs`); truncated, bit-flipped,
//! foreign and other-scene checkpoints are refused with a message saying which; a failed
//! write leaves the previous checkpoint readable.

use granula::internals::checkpoint::{self, CheckpointError};
use granula::internals::packing::{fcc_block, rng, uniform};
use granula::scene::{Material, WallKind};
use granula::world::WorldOptions;
use granula::{Scene, World};

/// 600 balls, friction and damping, thrown at a rod: contacts, springs, rebuilds and Morton
/// re-sorts all happen within the run.
fn impact_scene() -> Scene {
    let r = 1e-3;
    let mut scene = Scene::new(2e-8, 2.6e-5, vec![Material::steel()]);
    let mut g = rng(11);
    for c in fcc_block(600, r, 0.002, 0.001, 4) {
        let v = [0.0; 3].map(|_| 0.5 * (2.0 * uniform(&mut g) - 1.0));
        scene.add_particle(0, r, c, [v[0], v[1], 100.0 + v[2]]);
    }
    let top = scene.particles.iter().map(|p| p.position[2] + r).fold(f64::NEG_INFINITY, f64::max);
    let cx = scene.particles.iter().map(|p| p.position[0]).sum::<f64>() / 600.0;
    let cy = scene.particles.iter().map(|p| p.position[1]).sum::<f64>() / 600.0;
    scene.add_wall("rod", WallKind::Rod { tip: [cx, cy, top + 1e-6], axis: [0.0, 0.0, 1.0], radius: 3e-3, length: 2e-2 }, 0);
    scene.skin = 0.1 * r;
    scene.validate().expect("valid");
    scene
}

fn same_state(a: &World, b: &World) {
    same_state_but_energy(a, b);
    let (ea, eb) = (a.energy(), b.energy());
    assert_eq!(format!("{ea:?}"), format!("{eb:?}"), "energies differ");
}

/// Everything of [`same_state`] bitwise but the energy account.
fn same_state_but_energy(a: &World, b: &World) {
    assert_eq!(a.particles, b.particles, "particles differ");
    assert_eq!(a.wall_forces(), b.wall_forces(), "wall forces differ");
    assert_eq!(a.steps(), b.steps());
    assert_eq!(a.time().to_bits(), b.time().to_bits());
    assert_eq!(a.list_stats(), b.list_stats());
}

/// The energy accounts of `a` and `b`, whose contact tallies were summed in lanes of different
/// widths: the same terms in another order, so within `2 γ_N` of the accounts' scale, with
/// `γ_N = N u / (1 − N u)`, `u = 2⁻⁵³` and `N` the candidate evaluations of both runs (Higham,
/// *Accuracy and Stability of Numerical Algorithms*, §4.2).
fn energies_within_reordering(a: &World, b: &World) {
    let terms = |w: &World| {
        let e = w.energy();
        [e.kinetic_translational, e.kinetic_rotational, e.elastic, e.dissipated_damping, e.dissipated_friction]
    };
    let (ta, tb) = (terms(a), terms(b));
    let nu = (a.list_stats().evaluated + b.list_stats().evaluated) as f64 * f64::EPSILON / 2.0;
    let scale: f64 = ta.iter().chain(&tb).map(|e| e.abs()).sum();
    let bound = 2.0 * nu / (1.0 - nu) * scale;
    for (k, (x, y)) in ta.iter().zip(&tb).enumerate() {
        assert!((x - y).abs() <= bound, "energy term {k} differs by {:e} (bound {bound:e})", (x - y).abs());
    }
}

#[test]
fn resumed_run_is_bitwise_the_uninterrupted_run() {
    let scene = impact_scene();
    let steps = scene.steps();
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("checkpoint");
    std::fs::create_dir_all(&dir).expect("dir");
    for threads in [1, 2] {
        let options = WorldOptions { threads, ..WorldOptions::default() };
        let mut straight = World::with_options(&scene, options);
        let mut forces = Vec::new();
        for _ in 0..steps {
            straight.step();
            forces.push(straight.wall_forces().to_vec());
        }
        let mut first = World::with_options(&scene, options);
        for _ in 0..steps / 2 {
            first.step();
        }
        let path = dir.join(format!("half_{threads}.ckpt"));
        checkpoint::write(&path, &first, &scene).expect("write");
        let mut resumed = checkpoint::read(&path, &scene, options).expect("read");
        same_state(&first, &resumed);
        for k in steps / 2..steps {
            resumed.step();
            assert_eq!(resumed.wall_forces(), &forces[k as usize][..], "{threads} threads: wall forces differ at step {}", k + 1);
        }
        same_state(&straight, &resumed);
        assert!(resumed.list_stats().builds > 2 && resumed.list_stats().resorts > 1, "the run should rebuild and re-sort: {:?}", resumed.list_stats());
    }
}

/// A checkpoint of the narrowest kernel variant in lanes of 4 on one thread, continued with
/// the general variant in lanes of 8 on two threads (or the reverse), ends as the straight
/// run: the variant, the lane width and the thread count change no bit of the state, and the
/// energy account only by the order in which the lanes sum the contact tallies.
#[test]
fn resumed_with_another_variant_width_and_thread_count_continues_the_run() {
    use granula::kernels::simd::{Variant, Width};
    let scene = impact_scene();
    let steps = scene.steps();
    let narrow = WorldOptions { threads: 1, ..WorldOptions::default() };
    let general = WorldOptions { threads: 2, lanes: Width::X8, variant: Some(Variant::GENERAL), ..WorldOptions::default() };
    let mut straight = World::with_options(&scene, narrow);
    for _ in 0..steps {
        straight.step();
    }
    assert_ne!(straight.variant(), Variant::GENERAL, "the scene should allow a narrower variant");
    for (first, second) in [(narrow, general), (general, narrow)] {
        let mut half = World::with_options(&scene, first);
        for _ in 0..steps / 2 {
            half.step();
        }
        let mut resumed = checkpoint::from_bytes(&checkpoint::to_bytes(&half, &scene), &scene, second, std::path::Path::new("mem.ckpt")).expect("read");
        for _ in steps / 2..steps {
            resumed.step();
        }
        same_state_but_energy(&straight, &resumed);
        energies_within_reordering(&straight, &resumed);
    }
}

#[test]
fn damaged_or_foreign_checkpoints_are_refused() {
    let scene = impact_scene();
    let mut world = World::new(&scene);
    for _ in 0..50 {
        world.step();
    }
    let bytes = checkpoint::to_bytes(&world, &scene);
    let path = std::path::Path::new("mem.ckpt");
    let refused = |b: &[u8], s: &Scene| match checkpoint::from_bytes(b, s, WorldOptions::default(), path) {
        Err(CheckpointError::Invalid { problem, .. }) => problem,
        Ok(_) => panic!("a damaged checkpoint was accepted"),
        Err(e) => panic!("unexpected error {e}"),
    };
    assert!(checkpoint::from_bytes(&bytes, &scene, WorldOptions::default(), path).is_ok());
    assert!(refused(&bytes[..bytes.len() / 2], &scene).contains("truncated"));
    assert!(refused(&bytes[..10], &scene).contains("magic") || refused(&bytes[..10], &scene).contains("truncated"));
    for at in [40, bytes.len() / 3, bytes.len() - 20] {
        let mut flipped = bytes.clone();
        flipped[at] ^= 0x10;
        assert!(refused(&flipped, &scene).contains("corrupted"), "a bit flip at {at} was not detected as corruption");
    }
    let mut version = bytes.clone();
    version[19] ^= 0x02;
    assert!(refused(&version, &scene).contains("version"));
    assert!(refused(b"hello, not a checkpoint", &scene).contains("not a granula checkpoint"));
    let mut other = scene.clone();
    other.particles[0].velocity[0] += 1.0;
    assert!(refused(&bytes, &other).contains("another scene"));
    // Written by another granula version (its version string replaced, the checksum fixed).
    let version = env!("CARGO_PKG_VERSION").as_bytes();
    let at = bytes.windows(version.len()).position(|w| w == version).expect("the version string is in the payload");
    let mut foreign = bytes.clone();
    foreign[at..at + version.len()].iter_mut().for_each(|b| *b = b'9');
    let body = foreign.len() - 8;
    let checksum = checkpoint::fnv1a(&foreign[..body]);
    foreign[body..].copy_from_slice(&checksum.to_le_bytes());
    let problem = refused(&foreign, &scene);
    assert!(problem.contains("written by granula 9") && problem.contains(env!("CARGO_PKG_VERSION")), "{problem}");
}

#[test]
fn a_failed_write_keeps_the_previous_checkpoint() {
    let scene = impact_scene();
    let world = World::new(&scene);
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("checkpoint-fail");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("run.ckpt");
    checkpoint::write(&path, &world, &scene).expect("first write");
    // The temporary file cannot be created: a directory stands in its way (a crash between
    // write and rename leaves the same situation for the reader: only run.ckpt counts).
    std::fs::create_dir_all(path.with_extension("tmp")).expect("blocking dir");
    let mut later = world.clone();
    later.step();
    assert!(checkpoint::write(&path, &later, &scene).is_err(), "the blocked write should fail");
    let back = checkpoint::read(&path, &scene, WorldOptions::default()).expect("the previous checkpoint is intact");
    assert_eq!(back.steps(), 0);
}
