//! LAMMPS beside granula on the impact benchmark (`benches/peers/lammps/run.sh` runs it;
//! `benches/peers/lammps/README.md` documents the commands and the measurements).
//!
//! `cargo run --release -p granula-peers -- lammps deck GRANULA_OUT WORK` ([`write_deck`])
//! writes `WORK/in.impact`, a LAMMPS deck for the `granula impact` run in `GRANULA_OUT` (its
//! scene and rod rebuilt from its `summary.json` as `granula-peers liggghts` does,
//! [`crate::liggghts::granula_scene`]): the same balls (`WORK/data.balls`, the data file
//! `granula-peers liggghts --deck-only` writes), Δt, steps, skin, e, μ, E and ν, with the rod
//! as an exact region (a sphere for the head and a cylinder for the shaft; the balls live in
//! the intersection of their outsides) instead of LIGGGHTS's STL mesh.
//!
//! `cargo run --release -p granula-peers -- lammps compare GRANULA_OUT WORK` ([`comparison`])
//! compares the axial force on the whole rod (granula's head plus shaft against LAMMPS's
//! `WORK/forces.txt`) and the time loops (`WORK/log.lammps`), and prints the table.
//!
//! `cargo run --release -p granula-peers -- lammps one-ball WORK` ([`one_ball`]) runs one
//! elastic ball at 160 m/s onto a plane and a sphere region with the wall's E as given and
//! divided by `1 + ν`, and prints LAMMPS's peak wall force against Hertz's.
//!
//! The law is granula's `damping = "paper"` written in LAMMPS 2021's `pair_style granular`:
//! * normal `hertz/material`, `F_n = (4/3) E* a δ` with `a = √(R* δ)`, damping `tsuji`, whose
//!   `η_n = α √(m* (4/3) E* a)` is granula's `c_n = γ_n √(k_n m*)` when `α = γ_n`. LAMMPS takes
//!   α from a restitution through Tsuji's polynomial α(e); the deck passes the `e` at which
//!   that polynomial equals the run's `γ_n` (`granula::world::pair_law`; `√5 |β(e)|` for the
//!   paper damping; found by bisection below), not e itself;
//! * tangential `mindlin` with `k_t = 8 G*` (times `a` in LAMMPS, as `k_t = 8 G* s` in granula),
//!   the damping `η_t = x η_n` with `x = c_t / c_n = (γ_t/γ_n) √(8 G* / ((4/3) E*))` (constant
//!   for one material; `γ_t/γ_n = √(2/3)` for the paper damping), μ;
//! * `limit_damping`: the total normal force is kept ≥ 0, as granula's paper damping does.
//!
//! Two LAMMPS details the deck corrects or reports: `fix wall/gran` with `hertz/material`
//! acts as if it combined the wall's modulus as `E/(2(1 − ν))`, not `E/(2(1 − ν²))` (measured with
//! `lammps one-ball`, Δt = 1e-9 s, no damping: 8 385.6 N on a plane and 8 227.3 N on a 10 mm sphere
//! against Hertz's 7 550.2 N and 7 407.6 N, the ratio `(1 + ν)^(2/5)` = 1.1107 of a stiffness
//! `1 + ν` too large; with the wall's E divided by `1 + ν`, Hertz's to five digits), so the deck
//! passes `E/(1 + ν)` for the wall; and the head force alone
//! would need a per-atom variable evaluated every step, so the rod's total axial force is
//! compared (the shaft carries a small part of it).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use granula::kernels::material::{effective_youngs_modulus, sphere_mass};
use granula::scales::HertzCollision;
use granula::world::pair_law;

use crate::error::{io_err, PeerError};
use crate::liggghts::{granula_scene, parse_log, read_granula};

/// Tsuji's damping factor α(e) as LAMMPS evaluates it (pair granular, `damping tsuji`).
pub fn tsuji_alpha(e: f64) -> f64 {
    1.2728 - 4.2783 * e + 11.087 * e.powi(2) - 22.348 * e.powi(3) + 27.467 * e.powi(4) - 18.022 * e.powi(5) + 4.8218 * e.powi(6)
}

/// The restitution in (0.3, 1) at which [`tsuji_alpha`] equals `alpha` (it decreases there).
pub fn tsuji_restitution(alpha: f64) -> f64 {
    let (mut lo, mut hi) = (0.3, 1.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if tsuji_alpha(mid) > alpha {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The LAMMPS deck for the `granula impact` run in `granula` (see the module documentation).
pub fn deck_text(granula: &Path) -> Result<String, PeerError> {
    let run = read_granula(granula)?;
    // The impact scene's rod lies on the z axis, pointing up from its tip (`granula::impact::scene`).
    let (scene, rod) = granula_scene(&run, granula)?;
    let material = scene.materials.first().ok_or_else(|| PeerError::Lammps("the run's scene has no material".into()))?;
    let (youngs, nu, e) = (material.youngs_modulus, material.poisson_ratio, material.restitution);
    let (dt, steps, skin, radius) = (scene.dt, scene.steps(), scene.skin, rod.radius);
    let (centre, top) = (rod.tip[2] + radius, rod.tip[2] + rod.length);
    // The run's law between two balls: effective moduli Y*, G* and the damping factors with
    // c_n = γ_n √(k_n m*), c_t = γ_t √(k_t m*).
    let law = pair_law(&scene, 0, 0);
    let (gamma_n, mu) = (law.gamma_n, law.friction);
    let e_tsuji = tsuji_restitution(gamma_n);
    let k_t = 8.0 * law.shear_modulus;
    let x_t = law.gamma_t / gamma_n * (k_t / (4.0 / 3.0 * law.youngs_modulus)).sqrt();
    let wall_youngs = youngs / (1.0 + nu);
    let coefficients = |e_mod: f64| format!("hertz/material {e_mod:e} {e_tsuji:.15} {nu} tangential mindlin {k_t:e} {x_t:.15} {mu} damping tsuji limit_damping");
    Ok(format!(
        "# LAMMPS deck written by granula-peers (`granula-peers lammps deck`) for the granula run in {granula}
# Same balls, dt, steps, skin, e, mu, E, nu; the rod exact (sphere + cylinder regions).
# tsuji restitution {e_tsuji:.6} gives alpha = granula's gamma_n = {gamma_n:.6} (e = {e});
# tangential damping ratio {x_t:.6}; the wall's E is E/(1 + nu) because LAMMPS 2021's fix
# wall/gran acts as if it combined it as E/(2(1 - nu)).
units si
atom_style sphere
atom_modify map array
boundary f f f
newton off
comm_modify vel yes
read_data data.balls
neighbor {skin:e} bin
neigh_modify delay 0
pair_style granular
pair_coeff * * {pair}
region head sphere 0 0 {centre:e} {radius:e} side out
region shaft cylinder z 0 0 {radius:e} {centre:e} {top:e} side out
region rod intersect 2 head shaft
fix wall all wall/gran/region granular {wall} region rod contacts
fix integr all nve/sphere
compute rod all reduce sum f_wall[4]
variable n equal step
variable fz equal -c_rod
fix out all print 1 \"${{n}} ${{fz}}\" file forces.txt screen no title \"# step rod_fz (N, axial force of the balls on the rod)\"
timestep {dt:e}
thermo_style custom step atoms ke cpu
thermo 1000
thermo_modify lost ignore norm no
run {steps}
",
        granula = granula.display(),
        pair = coefficients(youngs),
        wall = coefficients(wall_youngs),
    ))
}

/// Writes [`deck_text`] to `WORK/in.impact`; returns that path.
pub fn write_deck(granula: &Path, work: &Path) -> Result<PathBuf, PeerError> {
    let text = deck_text(granula)?;
    let path = work.join("in.impact");
    std::fs::write(&path, text).map_err(io_err(&path))?;
    Ok(path)
}

/// `(time µs, force N)` of granula's rod: head plus shaft, from `head_force.csv`.
pub fn granula_rod(granula: &Path) -> Result<Vec<(f64, f64)>, PeerError> {
    let path = granula.join("head_force.csv");
    let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let cols: Vec<f64> = line.split(',').map(str::parse).collect::<Result<_, _>>().map_err(|e| PeerError::Lammps(format!("{}:{}: {e}", path.display(), n + 1)))?;
        if cols.len() != 3 {
            return Err(PeerError::Lammps(format!("{}:{}: expected time, head and shaft force", path.display(), n + 1)));
        }
        out.push((cols[0], cols[1] + cols[2]));
    }
    Ok(out)
}

/// `(time µs, force N)` from LAMMPS's `forces.txt` (`step force` rows), at `step Δt`, from
/// step 1 on: `fix print` also writes step 0 (the set-up), which granula's curve does not have,
/// and the 100-step blocks of both curves must start at the same step.
pub fn lammps_rod(work: &Path, dt: f64) -> Result<Vec<(f64, f64)>, PeerError> {
    let path = work.join("forces.txt");
    let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate().filter(|(_, l)| !l.starts_with('#') && !l.trim().is_empty()) {
        let cols: Vec<f64> = line.split_whitespace().map(str::parse).collect::<Result<_, _>>().map_err(|e| PeerError::Lammps(format!("{}:{}: {e}", path.display(), n + 1)))?;
        if cols.len() != 2 {
            return Err(PeerError::Lammps(format!("{}:{}: expected step and force", path.display(), n + 1)));
        }
        if cols[0] >= 1.0 {
            out.push((cols[0] * dt * 1e6, cols[1]));
        }
    }
    Ok(out)
}

/// The comparison of the granula run in `granula` with the LAMMPS run in `work`, as the table
/// `granula-peers lammps compare` prints.
pub fn comparison(granula: &Path, work: &Path) -> Result<String, PeerError> {
    use granula::internals::force_curve::metrics;
    let run = read_granula(granula)?;
    let dt = run.dt;
    let (ours, theirs) = (granula_rod(granula)?, lammps_rod(work, dt)?);
    let (a, b) = (metrics(&ours), metrics(&theirs));
    let rel = |x: f64, y: f64| format!("{:+.2} %", 100.0 * (x - y) / y);
    let mut t = String::new();
    let w = &mut t;
    let _ = writeln!(w, "axial force on the rod (head + shaft), granula (exact rod) vs LAMMPS (exact region rod), same packing and dt");
    let _ = writeln!(w, "{:<36} {:>12} {:>12} {:>12}", "", "granula", "LAMMPS", "difference");
    let _ = writeln!(w, "{:<36} {:>12.4} {:>12.4} {:>12}", "peak, per step (kN)", a.peak / 1e3, b.peak / 1e3, rel(a.peak, b.peak));
    let _ = writeln!(w, "{:<36} {:>12.4} {:>12.4} {:>+9.2} µs", "time of that peak (µs)", a.peak_time, b.peak_time, a.peak_time - b.peak_time);
    let _ = writeln!(w, "{:<36} {:>12.4} {:>12.4} {:>12}", "peak of the 100-step average (kN)", a.peak_avg100 / 1e3, b.peak_avg100 / 1e3, rel(a.peak_avg100, b.peak_avg100));
    let _ = writeln!(w, "{:<36} {:>12.4} {:>12.4} {:>+9.2} µs", "time of that peak (µs)", a.peak_avg100_time, b.peak_avg100_time, a.peak_avg100_time - b.peak_avg100_time);
    let _ = writeln!(w, "{:<36} {:>12.4} {:>12.4} {:>12}", "impulse to 105 µs (N·s)", a.impulse_105us, b.impulse_105us, rel(a.impulse_105us, b.impulse_105us));
    let _ = writeln!(w, "{:<36} {:>12.4} {:>12.4} {:>12}", "impulse to 200 µs (N·s)", a.impulse_200us, b.impulse_200us, rel(a.impulse_200us, b.impulse_200us));
    // LAMMPS's log has the timing table that `granula-peers liggghts` reads from LIGGGHTS's.
    let log = work.join("log.lammps");
    let timing = parse_log(&std::fs::read_to_string(&log).map_err(io_err(&log))?).map_err(|message| PeerError::Parse { path: log.clone(), message })?;
    let (loop_s, pair_s, modify_s) = (timing.loop_time, timing.pair, timing.modify);
    let (ours_loop, stage) = (run.wall_seconds, run.pair_seconds + run.accumulate_seconds);
    let cpu = run.summary.get("cpu").and_then(|c| c.as_str()).unwrap_or("unknown CPU");
    let _ = writeln!(w, "wall clock, one core each, on {cpu}");
    let _ = writeln!(w, "  LAMMPS:  Loop time {loop_s:.2} s (Pair {pair_s:.2}, Modify {modify_s:.2}: the rod and the integration)");
    let _ = writeln!(w, "  granula: time loop {ours_loop:.2} s (pair stage {stage:.2} s)");
    let _ = writeln!(w, "  whole run:     {:.2}x", loop_s / ours_loop);
    let _ = writeln!(w, "  contact stage: {:.2}x (LAMMPS Pair / granula pair_forces + accumulate)", pair_s / stage);
    Ok(t)
}

/// One steel ball (R = 1 mm) at 160 m/s onto a `plane` region and onto a 10 mm `sphere`
/// region, elastic, with the wall's E as given and divided by `1 + ν`: LAMMPS's peak wall
/// force against Hertz's, each case a deck in `work` run by `lmp`; returns the table.
pub fn one_ball(work: &Path) -> Result<String, PeerError> {
    let (youngs, nu, r, density, speed, head) = (2e11, 0.3, 1e-3, 7800.0, 160.0, 1e-2);
    let (mass, y_star) = (sphere_mass(r, density), effective_youngs_modulus(youngs, nu, youngs, nu));
    let mut t = String::new();
    let w = &mut t;
    let _ = writeln!(w, "one ball (R = 1 mm, steel, 160 m/s, elastic) onto LAMMPS wall regions: peak wall force");
    let _ = writeln!(w, "{:<8} {:<16} {:>12} {:>12} {:>10}", "region", "wall E", "LAMMPS (N)", "Hertz (N)", "ratio");
    for (name, region, r_star) in [("plane", format!("plane 0 0 {:e} 0 0 -1", 2.0 * r), r), ("sphere", format!("sphere 0 0 {:e} {head:e} side out", 2.0 * r + head), r * head / (r + head))] {
        for (label, wall_youngs) in [("E", youngs), ("E/(1 + nu)", youngs / (1.0 + nu))] {
            let case = format!("{name}_{}", if wall_youngs == youngs { "e" } else { "corrected" });
            let deck = format!(
                "units si
atom_style sphere
boundary f f f
comm_modify vel yes
region box block -0.02 0.02 -0.02 0.02 -0.01 0.05
create_box 1 box
create_atoms 1 single 0 0 0
set atom 1 diameter {d:e} density {density:e}
velocity all set 0 0 {speed:e}
neighbor 5e-4 bin
pair_style granular
pair_coeff * * hertz/material {youngs:e} 0 {nu} tangential linear_nohistory 0 0 damping velocity
region wall {region}
fix wall all wall/gran/region granular hertz/material {wall_youngs:e} 0 {nu} tangential linear_nohistory 0 0 damping velocity region wall contacts
fix integr all nve/sphere
compute fz all reduce sum f_wall[4]
variable n equal step
variable fz equal c_fz
fix out all print 1 \"${{n}} ${{fz}}\" file {case}.txt screen no
timestep 1e-9
run 20000
",
                d = 2.0 * r,
            );
            let path = work.join(format!("{case}.in"));
            std::fs::write(&path, deck).map_err(io_err(&path))?;
            let status = std::process::Command::new("lmp")
                .args(["-in", &format!("{case}.in"), "-log", "none", "-screen", "none"])
                .current_dir(work)
                .status()
                .map_err(|e| PeerError::Lammps(format!("running lmp: {e}")))?;
            if !status.success() {
                return Err(PeerError::Lammps(format!("lmp failed on {}", path.display())));
            }
            let forces_path = work.join(format!("{case}.txt"));
            let forces = std::fs::read_to_string(&forces_path).map_err(io_err(&forces_path))?;
            let peak = forces.lines().filter_map(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok()).fold(0.0f64, |m, f| m.max(f.abs()));
            let hertz = HertzCollision::new(r_star, mass, y_star, speed).peak_force;
            let _ = writeln!(w, "{name:<8} {label:<16} {peak:>12.1} {hertz:>12.1} {:>10.4}", peak / hertz);
        }
    }
    Ok(t)
}
