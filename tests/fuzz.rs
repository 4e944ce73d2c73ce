//! Hostile inputs (issue 9, item 4): the checkpoint reader, the scene parser, the packing CSV
//! reader and the STL reader on mutated valid inputs and arbitrary bytes never panic, and
//! refuse what is not valid with an error (proptest; each case is a fresh mutation). Mutated
//! checkpoints are tried twice: as they are (the checksum refuses them) and sealed again with
//! a fixed length and checksum, so that the decoders behind it meet the mutation (the world
//! state, and a `granula run` job's section: scene, options, output records).

use granula::internals::checkpoint;
use granula::scene::Material;
use granula::world::WorldOptions;
use granula::{Scene, World};
use proptest::prelude::*;

fn small_scene() -> Scene {
    let mut scene = Scene::new(1e-8, 1e-6, vec![Material::steel()]);
    scene.add_particle(0, 1e-3, [0.0; 3], [1.0, 0.0, 0.0]);
    scene.add_particle(0, 1e-3, [2.0005e-3, 0.0, 0.0], [-1.0, 0.0, 0.0]);
    scene.skin = 1e-4;
    scene
}

const SCENE_TOML: &str = r#"
[simulation]
dt = 1e-8
t_end = 1e-6
skin = 1e-4

[[material]]
name = "steel"
youngs_modulus = 200e9
poisson_ratio = 0.3
density = 7800.0
restitution = 0.9
friction = 0.3

[[particle]]
material = "steel"
radius = 1e-3
position = [0.0, 0.0, 0.0]
velocity = [1.0, 0.0, 0.0]
"#;

/// [`small_scene`] and the checkpoint of its world after 20 steps.
fn small_checkpoint() -> (Scene, Vec<u8>) {
    let scene = small_scene();
    let mut world = World::new(&scene);
    for _ in 0..20 {
        world.step();
    }
    let bytes = checkpoint::to_bytes(&world, &scene);
    (scene, bytes)
}

/// One edit of a byte string: flip, delete, insert or truncate.
fn mutate(bytes: &[u8], edits: &[(u8, usize, u8)]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    for &(kind, at, value) in edits {
        if b.is_empty() {
            b.push(value);
            continue;
        }
        let at = at % b.len();
        match kind % 4 {
            0 => b[at] ^= value | 1,
            1 => {
                b.remove(at);
            }
            2 => b.insert(at, value),
            _ => b.truncate(at),
        }
    }
    b
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn mutated_checkpoints_are_refused_not_panicking(edits in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 1..6)) {
        let (scene, bytes) = small_checkpoint();
        let mutated = mutate(&bytes, &edits);
        let result = checkpoint::from_bytes(&mutated, &scene, WorldOptions::default(), std::path::Path::new("fuzz.ckpt"));
        if mutated != bytes {
            prop_assert!(result.is_err(), "a mutated checkpoint was accepted");
        }
    }

    #[test]
    fn arbitrary_bytes_are_not_checkpoints(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        let result = checkpoint::from_bytes(&bytes, &small_scene(), WorldOptions::default(), std::path::Path::new("fuzz.ckpt"));
        prop_assert!(result.is_err());
    }

    #[test]
    fn mutated_scene_files_never_panic(edits in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 1..6)) {
        let text = String::from_utf8_lossy(&mutate(SCENE_TOML.as_bytes(), &edits)).into_owned();
        let _ = Scene::from_toml(&text, std::path::Path::new("."));
    }

    #[test]
    fn hostile_packing_csv_never_panics(
        lines in proptest::collection::vec(
            prop_oneof![
                Just("x,y,z,radius".to_string()),
                Just("NaN,inf,-inf,1e308".to_string()),
                Just("1e999999,0,0,1e-3".to_string()),
                Just(",,,,,,,,".to_string()),
                "[0-9eE.,+-]{0,40}",
                any::<String>(),
            ],
            0..20,
        )
    ) {
        let text = lines.join("\n");
        let mut out = Vec::new();
        let _ = granula::internals::packing::parse_csv(&text, 0, [0.0; 3], &mut out);
    }
}

/// Bytes of a checkpoint before its payload: magic (19), version (4), fingerprint (8),
/// payload length (8) (`granula::internals::checkpoint`).
const HEADER: usize = 19 + 4 + 8 + 8;

/// `bytes` (a valid checkpoint) with its payload mutated by `edits` and then sealed again:
/// the length and checksum fixed, so that the mutation reaches the decoders behind them.
fn mutate_sealed(bytes: &[u8], edits: &[(u8, usize, u8)]) -> Vec<u8> {
    let payload = mutate(&bytes[HEADER..bytes.len() - 8], edits);
    let mut out = bytes[..HEADER - 8].to_vec();
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    let checksum = checkpoint::fnv1a(&out);
    out.extend_from_slice(&checksum.to_le_bytes());
    out
}

/// A frictional two-ball scene with a plane, for the job checkpoints.
fn job_scene() -> Scene {
    let mut scene = small_scene();
    scene.t_end = 3e-7;
    scene.add_wall("floor", granula::scene::WallKind::Plane { point: [0.0, -1.0005e-3, 0.0], normal: [0.0, 1.0, 0.0] }, 0);
    scene.validate().expect("valid");
    scene
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// A payload mutated behind a valid checksum (a bug or a hostile file, not a disk error)
    /// is decoded without a panic; what is accepted steps without a panic.
    #[test]
    fn sealed_mutated_world_states_never_panic(edits in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 1..4)) {
        let (scene, bytes) = small_checkpoint();
        let mutated = mutate_sealed(&bytes, &edits);
        if let Ok(mut w) = checkpoint::from_bytes(&mutated, &scene, WorldOptions::default(), std::path::Path::new("fuzz.ckpt")) {
            for _ in 0..20 {
                w.step();
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A `granula run` job checkpoint whose job section or state is mutated behind a valid
    /// checksum: `run::resume` refuses it or runs it to its end, never panics.
    #[test]
    fn sealed_mutated_job_checkpoints_never_panic(edits in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 1..4), case in 0u32..1_000_000) {
        let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-job-{case}"));
        let _ = std::fs::remove_dir_all(&dir);
        let control = granula::internals::job::Control { stop_at: Some(12), ..Default::default() };
        let stopped = granula::run::run_with(&job_scene(), &dir, WorldOptions::default(), &control);
        prop_assert!(matches!(stopped, Err(granula::run::RunError::Halted(_))));
        let path = dir.join("checkpoint.bin");
        let bytes = std::fs::read(&path).expect("checkpoint");
        std::fs::write(&path, mutate_sealed(&bytes, &edits)).expect("write");
        let _ = granula::run::resume(&path, None, 1, &granula::internals::job::Control::default());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// The same for a `granula impact` job (its section adds the impact's options, the
    /// snapshots' progress and the head and shaft forces so far).
    #[test]
    fn sealed_mutated_impact_checkpoints_never_panic(edits in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 1..4), case in 0u32..1_000_000) {
        let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz-impact-{case}"));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let packing = dir.join("packing.csv");
        let rows: Vec<String> = granula::internals::packing::fcc_block(27, 1e-3, 0.01, 0.001, 3).iter().map(|c| format!("{},{},{},1e-3", c[0] - 2e-3, c[1] - 2e-3, c[2])).collect();
        std::fs::write(&packing, format!("x,y,z,radius\n{}\n", rows.join("\n"))).expect("packing");
        let options = granula::impact::ImpactOptions { packing, t_end: 6e-7, ..Default::default() };
        let control = granula::internals::job::Control { stop_at: Some(12), ..Default::default() };
        let out = dir.join("out");
        let stopped = granula::impact::benchmark_with(&options, &out, WorldOptions::default(), &[3e-7], &control, &mut |_, _| {});
        prop_assert!(matches!(stopped, Err(granula::impact::ImpactError::Halted(_))), "{:?}", stopped.err());
        let path = out.join("checkpoint.bin");
        let bytes = std::fs::read(&path).expect("checkpoint");
        std::fs::write(&path, mutate_sealed(&bytes, &edits)).expect("write");
        let _ = granula::impact::resume(&path, None, 1, &granula::internals::job::Control::default(), &mut |_, _| {});
        let _ = std::fs::remove_dir_all(&dir);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Mutated ASCII STL (a facet written by granula's writer, then edited) never panics the
    /// reader; what it accepts is whole triangles of finite numbers or an error.
    #[test]
    fn mutated_stl_never_panics(edits in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<u8>()), 1..6), case in 0u32..1_000_000) {
        let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-stl");
        std::fs::create_dir_all(&dir).expect("dir");
        let valid = dir.join(format!("valid_{case}.stl"));
        let triangles = vec![[[0.0, 0.0, 0.0], [1e-3, 0.0, 0.0], [0.0, 1e-3, 0.0]], [[0.0, 0.0, 1e-3], [1e-3, 0.0, 1e-3], [0.0, 1e-3, 1e-3]]];
        granula::internals::stl::write_ascii(&valid, "fuzz", &triangles, 1e-3).expect("write");
        let bytes = std::fs::read(&valid).expect("read");
        let mutated = dir.join(format!("mutated_{case}.stl"));
        std::fs::write(&mutated, mutate(&bytes, &edits)).expect("write mutated");
        if let Ok(read) = granula::internals::stl::read_ascii(&mutated, 1e-3) {
            prop_assert!(read.iter().flatten().flatten().all(|x| x.is_finite()), "non-finite vertex accepted");
        }
        let _ = std::fs::remove_file(&valid);
        let _ = std::fs::remove_file(&mutated);
    }
}

/// A deeply nested TOML value is refused, not a stack overflow.
#[test]
fn deeply_nested_toml_is_refused() {
    let depth = 100_000;
    let text = format!("[simulation]\ndt = {}1{}\nt_end = 1.0\n", "[".repeat(depth), "]".repeat(depth));
    assert!(Scene::from_toml(&text, std::path::Path::new(".")).is_err());
}

/// Found by `sealed_mutated_world_states_never_panic`: a material index out of the scene's
/// range in the state (here set in the material column of a two-particle checkpoint: after
/// the granula version and the empty job section, 19 columns of `f64`, then the `u16` column)
/// is refused, not looked up.
#[test]
fn a_state_whose_materials_disagree_with_the_scene_is_refused() {
    let scene = small_scene();
    let world = World::new(&scene);
    let bytes = checkpoint::to_bytes(&world, &scene);
    let column = HEADER + 8 + env!("CARGO_PKG_VERSION").len() + 8 + 19 * (8 + 8 * 2);
    assert_eq!(&bytes[column..column + 8], &2u64.to_le_bytes(), "the material column's length");
    let mut payload_edit = bytes.clone();
    payload_edit[column + 8] = 7;
    let body = payload_edit.len() - 8;
    let checksum = checkpoint::fnv1a(&payload_edit[..body]);
    payload_edit[body..].copy_from_slice(&checksum.to_le_bytes());
    match checkpoint::from_bytes(&payload_edit, &scene, WorldOptions::default(), std::path::Path::new("m.ckpt")) {
        Err(checkpoint::CheckpointError::Invalid { problem, .. }) => assert!(problem.contains("material, radius or mass differ"), "{problem}"),
        other => panic!("accepted or wrong error: {:?}", other.map(|w| w.steps())),
    }
}

/// Found by `sealed_mutated_world_states_never_panic`: a sphere 1e20 m away made the cell
/// grid's count of cells along an axis overflow (to zero cells) in the neighbour search; the
/// grid now coarsens, and the collision near the origin goes on as without the far sphere.
#[test]
fn a_sphere_flung_far_away_does_not_overflow_the_cell_grid() {
    let near = small_scene();
    let mut far = near.clone();
    far.add_particle(0, 1e-3, [1e20, 0.0, 0.0], [0.0; 3]);
    let (mut a, mut b) = (World::new(&near), World::new(&far));
    for _ in 0..60 {
        a.step();
        b.step();
    }
    assert_eq!(b.contacts().0, 1, "the two balls near the origin collide");
    let state = |w: &World, id: u32| {
        let p = &w.particles;
        let k = p.id.iter().position(|&i| i == id).expect("id");
        (p.position(k), [p.vx[k], p.vy[k], p.vz[k]])
    };
    for id in [0, 1] {
        assert_eq!(state(&a, id), state(&b, id), "ball {id} moved differently with a far sphere in the scene");
    }
}
