//! Hostile inputs (issue 9, item 4): the checkpoint reader, the scene parser, the packing CSV
//! reader and the STL reader on mutated valid inputs and arbitrary bytes never panic, and
//! refuse what is not valid with an error (proptest; each case is a fresh mutation).

use granula::checkpoint;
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
        let scene = small_scene();
        let mut world = World::new(&scene);
        for _ in 0..20 {
            world.step();
        }
        let bytes = checkpoint::to_bytes(&world, &scene);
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
        let _ = granula::packing::parse_csv(&text, 0, [0.0; 3], &mut out);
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
        granula::stl::write_ascii(&valid, "fuzz", &triangles, 1e-3).expect("write");
        let bytes = std::fs::read(&valid).expect("read");
        let mutated = dir.join(format!("mutated_{case}.stl"));
        std::fs::write(&mutated, mutate(&bytes, &edits)).expect("write mutated");
        if let Ok(read) = granula::stl::read_ascii(&mutated, 1e-3) {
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
