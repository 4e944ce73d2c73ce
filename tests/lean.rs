//! The lean library build (issue 8, item 3): `granula = { default-features = false }` pulls no
//! command-line, plotting or progress-bar crate, and it compiles.

use std::process::Command;

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn lean_build_has_no_cli_or_plot_dependencies_and_compiles() {
    let tree = cargo()
        .args(["tree", "-p", "granula", "--no-default-features", "-e", "normal", "--prefix", "none", "--offline"])
        .output()
        .expect("cargo tree runs");
    assert!(tree.status.success(), "cargo tree failed: {}", String::from_utf8_lossy(&tree.stderr));
    let crates: Vec<String> = String::from_utf8_lossy(&tree.stdout).lines().filter_map(|l| l.split_whitespace().next().map(str::to_string)).collect();
    for heavy in ["clap", "anyhow", "indicatif", "plotters", "png", "faer"] {
        assert!(!crates.iter().any(|c| c == heavy), "the lean build pulls {heavy}");
    }
    // A separate target directory: the outer `cargo test` holds no lock on it.
    let target = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("lean");
    let check = cargo()
        .args(["check", "-p", "granula", "--lib", "--no-default-features", "--offline", "--quiet"])
        .env("CARGO_TARGET_DIR", &target)
        .output()
        .expect("cargo check runs");
    assert!(check.status.success(), "the lean library does not compile:\n{}", String::from_utf8_lossy(&check.stderr));
}
