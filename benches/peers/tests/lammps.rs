//! The LAMMPS side by side (`granula-peers lammps`, benches/peers/lammps): the deck written
//! from a `granula impact` run and the comparison of both curves and timings. Neither needs
//! LAMMPS.

use std::process::Command;

/// Runs `granula-peers ARGS`; returns its exit status and output.
fn peers(args: &[&str]) -> (bool, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_granula-peers")).args(args).output().expect("granula-peers runs");
    (o.status.success(), format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr)))
}

/// A `summary.json` with the fields the LAMMPS comparison reads.
fn impact_summary(dir: &std::path::Path) {
    let summary = serde_json::json!({
        "dt": 1e-8, "steps": 200, "first_contact_time_s": 1e-8,
        "wall_seconds": 10.0, "phase_seconds": { "pair_forces": 5.0, "accumulate": 2.0 },
        "cpu": "test CPU",
    });
    std::fs::write(dir.join("summary.json"), summary.to_string()).unwrap();
}

#[test]
fn lammps_deck_writes_granula_paper_damping_in_lammps_terms() {
    // A two-step impact on the committed packing: the deck is written from its scene.
    let dir = std::env::temp_dir().join(format!("granula_lammps_deck_{}", std::process::id()));
    let d = dir.to_str().unwrap();
    // As `granula impact --dt 1e-8 --t-end 2e-8 --threads 1 --out DIR`, through the library.
    let options = granula::impact::ImpactOptions { dt: Some(1e-8), t_end: 2e-8, ..Default::default() };
    let world = granula::world::WorldOptions { energy_ledger: false, threads: 1, ..Default::default() };
    granula::impact::benchmark(&options, &dir, world, &granula::impact::SNAPSHOT_TIMES, &mut |_, _| {}).expect("the impact runs");
    let (ok, out) = peers(&["lammps", "deck", d, d]);
    assert!(ok, "{out}");
    let deck = std::fs::read_to_string(dir.join("in.impact")).unwrap();
    let words = |prefix: &str| -> Vec<String> {
        deck.lines().find(|l| l.starts_with(prefix)).unwrap_or_else(|| panic!("no `{prefix}` in\n{deck}")).split_whitespace().map(String::from).collect()
    };
    let (pair, wall) = (words("pair_coeff"), words("fix wall"));
    let after = |w: &[String], key: &str, k: usize| -> f64 { w[w.iter().position(|x| x == key).unwrap() + k].parse().unwrap() };
    // LAMMPS's Tsuji α at the deck's restitution is granula's γ_n = √5 |β(0.9)|.
    let e = after(&pair, "hertz/material", 2);
    let alpha = 1.2728 - 4.2783 * e + 11.087 * e.powi(2) - 22.348 * e.powi(3) + 27.467 * e.powi(4) - 18.022 * e.powi(5) + 4.8218 * e.powi(6);
    let beta = 0.9f64.ln() / (0.9f64.ln().powi(2) + std::f64::consts::PI.powi(2)).sqrt();
    assert!((alpha - 5f64.sqrt() * beta.abs()).abs() < 1e-12, "alpha {alpha} at e {e}");
    // k_t = 8 G*, and the tangential damping ratio c_t/c_n = √(2/3) √(8 G*/((4/3) Y*)).
    let (g_star, y_star) = (2e11 / 2.6 / 3.4, 2e11 / 1.82);
    assert!((after(&pair, "mindlin", 1) / (8.0 * g_star) - 1.0).abs() < 1e-12);
    assert!((after(&pair, "mindlin", 2) - (2.0f64 / 3.0).sqrt() * (8.0 * g_star / (4.0 / 3.0 * y_star)).sqrt()).abs() < 1e-12);
    assert_eq!(after(&pair, "hertz/material", 1), 2e11);
    // The wall's E is divided by 1 + ν; its other terms are the pair's.
    assert!((after(&wall, "hertz/material", 1) - 2e11 / 1.3).abs() < 1e-3);
    assert_eq!(after(&wall, "hertz/material", 2), e);
    // The head sphere's centre is one radius above the run's tip; Δt and the step count are the run's.
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let tip_z = summary["rod"]["tip"][2].as_f64().unwrap();
    let head = words("region head");
    assert_eq!((head[5].parse::<f64>().unwrap(), head[6].parse::<f64>().unwrap()), (tip_z + 1e-2, 1e-2));
    assert!(deck.contains("timestep 1e-8") && deck.contains("run 2\n"), "{deck}");

    // A summary whose rod is not the one its scene rebuilds to is refused.
    let tampered = std::fs::read_to_string(dir.join("summary.json")).unwrap().replacen(&format!("{tip_z}"), "0.05", 1);
    std::fs::write(dir.join("summary.json"), tampered).unwrap();
    let (ok, out) = peers(&["lammps", "deck", d, d]);
    assert!(!ok && out.contains("differs from the rebuilt scene"), "{out}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn lammps_comparison_reads_both_curves_and_the_timing_table() {
    let dir = std::env::temp_dir().join(format!("granula_lammps_compare_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    impact_summary(&dir);
    // granula: head and shaft; LAMMPS: the rod, 10 % more, on the same steps of 1e-8 s.
    let pulse = |k: usize| 1e3 * (100 - k.abs_diff(100)) as f64;
    let mut ours = String::from("time_us,head_force_N,shaft_force_N\n");
    let mut theirs = String::from("# step rod_fz\n0 0\n");
    for k in 1..=200 {
        ours.push_str(&format!("{},{},{}\n", k as f64 * 0.01, 0.75 * pulse(k), 0.25 * pulse(k)));
        theirs.push_str(&format!("{k} {}\n", 1.1 * pulse(k)));
    }
    std::fs::write(dir.join("head_force.csv"), ours).unwrap();
    std::fs::write(dir.join("forces.txt"), theirs).unwrap();
    let log = "Loop time of 40.0 on 1 procs for 200 steps with 12243 atoms\n\nSection |  min time  |  avg time  |  max time  |%varavg| %total\n\
               ---------------------------------------------------------------\nPair    | 21.0 | 21.0 | 21.0 |   0.0 | 52.50\nModify  | 15.0 | 15.0 | 15.0 |   0.0 | 37.50\n";
    std::fs::write(dir.join("log.lammps"), log).unwrap();
    let d = dir.to_str().unwrap();
    let (ok, out) = peers(&["lammps", "compare", d, d]);
    assert!(ok, "{out}");
    let row = |name: &str| out.lines().find(|l| l.starts_with(name)).unwrap_or_else(|| panic!("no {name} in\n{out}")).to_string();
    assert!(row("peak, per step").contains("-9.09 %"), "{out}");
    assert!(row("impulse to 105").contains("-9.09 %"), "{out}");
    // LAMMPS's step-0 row is left out, so both curves' 100-step blocks end at the same times.
    assert!(row("peak of the 100-step").contains("-9.09 %") && out.contains("+0.00 µs"), "{out}");
    assert!(row("  whole run").contains("4.00x") && row("  contact stage").contains("3.00x"), "{out}");
    std::fs::remove_dir_all(&dir).ok();
}
