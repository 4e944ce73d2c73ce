//! The Rust examples in `examples/` run and report what they promise.

use std::process::Command;

#[test]
fn settling_column_example_settles() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let o = Command::new(cargo)
        .args(["run", "--release", "--quiet", "--offline", "--example", "settling_column"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo runs");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "the example failed:\n{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.lines().any(|l| l == "settled"), "{stdout}");
    let top = stdout.lines().find(|l| l.starts_with("top ball")).expect("the top ball's height");
    let z: f64 = top.split("z = ").nth(1).and_then(|s| s.split(' ').next()).and_then(|s| s.parse().ok()).expect("a height in mm");
    // Twelve 2 mm balls in a 3.2 mm tube: between a straight stack (24 mm) and a zig-zag.
    assert!(z > 12.0 && z < 24.0, "top ball at {z} mm");
}
