//! The Rust examples in `examples/` run and report what they promise (each also exits
//! non-zero when its own check fails).

use std::process::Command;

/// Runs `cargo run --release --example NAME`; returns its standard output, failing the test
/// if it exits non-zero.
fn example(name: &str) -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let o = Command::new(cargo)
        .args(["run", "--release", "--quiet", "--offline", "--example", name])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo runs");
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "example {name} failed:\n{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    stdout
}

#[test]
fn custom_wall_example_rolls_without_gaining_height() {
    let stdout = example("custom_wall");
    assert!(stdout.contains("rolled in the custom trough"), "{stdout}");
}

#[test]
fn proptest_example_finds_the_linear_law_restitution_failure() {
    let stdout = example("proptest_law");
    assert!(stdout.contains("no energy gain: passes") && stdout.contains("Coulomb limit:  passes"), "{stdout}");
    assert!(stdout.contains("restitution:    FAILS") && stdout.contains("minimal failing input"), "{stdout}");
}

#[test]
fn settling_column_example_settles() {
    let stdout = example("settling_column");
    assert!(stdout.lines().any(|l| l == "settled"), "{stdout}");
    let top = stdout.lines().find(|l| l.starts_with("top ball")).expect("the top ball's height");
    let z: f64 = top.split("z = ").nth(1).and_then(|s| s.split(' ').next()).and_then(|s| s.parse().ok()).expect("a height in mm");
    // Twelve 2 mm balls in a 3.2 mm tube: between a straight stack (24 mm) and a zig-zag.
    assert!(z > 12.0 && z < 24.0, "top ball at {z} mm");
}
