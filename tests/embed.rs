//! Embedding (issue 8): a crate outside the workspace (`tests/embed/`) depends on granula with
//! `default-features = false`, builds a scene in code and runs it; `granula run` on the
//! equivalent TOML scene must write the same `state.csv`, `walls.csv` and `energy.csv`, byte
//! for byte.

use std::path::Path;
use std::process::Command;

const SCENE: &str = r#"
[simulation]
dt = 2e-8
t_end = 4e-5
gravity = [0.0, 0.0, -9.81]
skin = 1e-4

[[material]]
name = "steel"
youngs_modulus = 200e9
poisson_ratio = 0.3
density = 7800.0
restitution = 0.7
friction = 0.4

[[particle]]
material = "steel"
radius = 1e-3
position = [0.0, 0.0, 1.05e-3]
velocity = [0.3, 0.0, -2.0]

[[particle]]
material = "steel"
radius = 0.8e-3
position = [2.5e-3, 0.0, 0.9e-3]
velocity = [-0.5, 0.2, -1.5]

[[particle]]
material = "steel"
radius = 1.2e-3
position = [-2.7e-3, 0.5e-3, 1.3e-3]
velocity = [0.0, 0.0, -3.0]
angular_velocity = [0.0, 800.0, 0.0]

[[wall]]
name = "floor"
type = "plane"
point = [0.0, 0.0, 0.0]
normal = [0.0, 0.0, 1.0]
material = "steel"

[output]
wall_every = 10
"#;

#[test]
fn embedded_lean_library_matches_the_cli_bitwise() {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR")).join("embed");
    let (lib_out, cli_out) = (tmp.join("library"), tmp.join("cli"));
    for d in [&lib_out, &cli_out] {
        let _ = std::fs::remove_dir_all(d);
    }
    std::fs::create_dir_all(&tmp).expect("temp dir");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/embed/Cargo.toml");
    // The lean build shares its target directory with tests/lean.rs's check.
    let run = Command::new(&cargo)
        .args(["run", "--release", "--quiet", "--offline", "--manifest-path"])
        .arg(&manifest)
        .arg("--")
        .arg(&lib_out)
        .env("CARGO_TARGET_DIR", Path::new(env!("CARGO_TARGET_TMPDIR")).join("lean"))
        .output()
        .expect("cargo runs");
    assert!(run.status.success(), "the embedding crate failed:\n{}", String::from_utf8_lossy(&run.stderr));
    let scene = tmp.join("scene.toml");
    std::fs::write(&scene, SCENE).expect("write the scene");
    let cli = Command::new(env!("CARGO_BIN_EXE_granula")).arg("run").arg(&scene).arg("--out").arg(&cli_out).output().expect("granula runs");
    assert!(cli.status.success(), "granula run failed: {}", String::from_utf8_lossy(&cli.stderr));
    for file in ["state.csv", "walls.csv", "energy.csv"] {
        let (a, b) = (std::fs::read(lib_out.join(file)).expect(file), std::fs::read(cli_out.join(file)).expect(file));
        assert!(a.len() > 100, "{file} is nearly empty");
        assert!(a == b, "{file} differs between the embedded library and the CLI");
    }
    let energy = std::fs::read_to_string(lib_out.join("energy.csv")).expect("energy.csv");
    assert_eq!(energy.lines().count(), 2000 / 10 + 2, "one energy row every 10 steps plus the initial row and the header");
}
