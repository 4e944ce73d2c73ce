//! Both codes' head-force curves, metrics and timings side by side.

use std::fmt::Write as _;
use std::path::Path;

use granula::internals::force_curve::{self, CurveMetrics};
use granula::kernels::vec3::{dot, Vec3};
use serde_json::Value;

use super::granula_run::field;
use super::{files, parse_log, read_forces, GranulaRun, ProcessTime, Timing};
use crate::error::{io_err, PeerError};

/// LIGGGHTS's head curve in granula's time origin: step `n` is at `(n − n₀ + 1) Δt` with `n₀`
/// granula's first-contact step (granula's `head_force.csv` starts at the step before the
/// first contact, as time 0), force projected on `axis`. Rows before that step are dropped.
pub fn liggghts_curve(forces: &[(u64, Vec3, Vec3)], dt: f64, first_contact_step: u64, axis: Vec3) -> Vec<(f64, f64)> {
    let origin = first_contact_step.saturating_sub(1) as i64;
    forces
        .iter()
        .filter(|r| r.0 as i64 >= origin)
        .map(|r| ((r.0 as i64 - origin) as f64 * dt * 1e6, dot(r.1, axis)))
        .collect()
}

/// Both codes' metrics and timings.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Comparison {
    /// granula's curve metrics.
    pub granula: CurveMetrics,
    /// LIGGGHTS's curve metrics.
    pub liggghts: CurveMetrics,
    /// LIGGGHTS's own first contact step (first nonzero head force), and granula's.
    pub first_contact_steps: (Option<u64>, u64),
    /// granula's time loop, s.
    pub granula_wall_seconds: f64,
    /// granula's pair stage (`pair_forces + accumulate`), s.
    pub granula_pair_seconds: f64,
    /// granula's `pair_forces` alone, s.
    pub granula_pair_forces_only: f64,
    /// LIGGGHTS's timing table.
    pub liggghts_timing: Timing,
    /// The LIGGGHTS process, wall and CPU seconds (includes reading the data and meshes).
    pub liggghts_process: Option<ProcessTime>,
    /// Balls in the deck, and in LIGGGHTS at the end (fewer: some left the box).
    pub atoms: (usize, u64),
    /// LIGGGHTS `Loop time` / granula `wall_seconds`.
    pub wall_ratio: f64,
    /// LIGGGHTS `Pair` / granula pair stage.
    pub pair_ratio: f64,
    /// Wall-clock and CPU seconds of the whole granula process, if recorded.
    pub granula_process: Option<ProcessTime>,
    /// Each code's phase times scaled by its process's CPU/wall share (an estimate of the CPU
    /// time of the loop and of the contact stage on a machine shared with other jobs):
    /// `(whole-run ratio, contact-stage ratio)`, LIGGGHTS / granula.
    pub cpu_scaled_ratios: Option<(f64, f64)>,
    /// The CPU of the machine the comparison ran on ([`granula::internals::cpu::model`]): LIGGGHTS's, unless
    /// it reused a log from elsewhere (`--reuse`); granula's own is in its `summary.json`.
    pub cpu: String,
}

/// Compares a granula run with the LIGGGHTS case run in `case_dir`.
pub fn compare(g: &GranulaRun, axis: Vec3, case_dir: &Path) -> Result<Comparison, PeerError> {
    let log_path = case_dir.join(files::LOG);
    let log = std::fs::read_to_string(&log_path).map_err(io_err(&log_path))?;
    let timing = parse_log(&log).map_err(|message| PeerError::Parse { path: log_path.clone(), message })?;
    let forces = read_forces(&case_dir.join(files::FORCES))?;
    let own_first = forces.iter().find(|r| dot(r.1, axis) != 0.0).map(|r| r.0);
    let lc = liggghts_curve(&forces, g.dt, g.first_contact_step, axis);
    let process = std::fs::read_to_string(case_dir.join(files::PROCESS_TIME)).ok().and_then(|s| {
        let v: Vec<f64> = s.split_whitespace().filter_map(|x| x.parse().ok()).collect();
        v.first().map(|&wall| ProcessTime { wall, cpu: v.get(1).copied().unwrap_or(f64::NAN) })
    });
    let atoms = field(&g.summary, "particles").and_then(Value::as_u64).unwrap_or(0) as usize;
    let gp = g.pair_seconds + g.accumulate_seconds;
    Ok(Comparison {
        granula: force_curve::metrics(&g.curve),
        liggghts: force_curve::metrics(&lc),
        first_contact_steps: (own_first, g.first_contact_step),
        granula_wall_seconds: g.wall_seconds,
        granula_pair_seconds: gp,
        granula_pair_forces_only: g.pair_seconds,
        liggghts_timing: timing,
        liggghts_process: process,
        atoms: (atoms, timing.atoms),
        wall_ratio: timing.loop_time / g.wall_seconds,
        pair_ratio: timing.pair / gp,
        granula_process: g.process,
        cpu: granula::internals::cpu::model(),
        cpu_scaled_ratios: match (process, g.process) {
            (Some(l), Some(gr)) if l.cpu.is_finite() && gr.wall.is_finite() && l.wall > 0.0 && gr.wall > 0.0 => {
                let (sl, sg) = ((l.cpu / l.wall).min(1.0), (gr.cpu / gr.wall).min(1.0));
                Some(((timing.loop_time * sl) / (g.wall_seconds * sg), (timing.pair * sl) / (gp * sg)))
            }
            _ => None,
        },
    })
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b) / b
}

/// The comparison as a table (what the peer command prints).
pub fn print_comparison(c: &Comparison) -> String {
    let (g, l) = (&c.granula, &c.liggghts);
    let mut t = String::new();
    let w = &mut t;
    let _ = writeln!(w, "head force, granula (exact analytic head) vs LIGGGHTS 3.8 (0.2 mm STL head), same packing and dt");
    let _ = writeln!(w, "  time from the step before granula's first contact; difference = (granula - LIGGGHTS)/LIGGGHTS");
    let _ = writeln!(w, "{:<34} {:>12} {:>12} {:>12}   target", "", "granula", "LIGGGHTS", "difference");
    let row = |w: &mut String, name: &str, a: f64, b: f64, scale: f64, unit: &str, target: &str, ok: Option<bool>| {
        let verdict = match ok {
            Some(true) => " (met)",
            Some(false) => " (NOT met)",
            None => "",
        };
        let diff = if unit == "µs" { format!("{:+.2} µs", a - b) } else { format!("{:+.2} %", 100.0 * rel(a, b)) };
        let _ = writeln!(w, "{:<34} {:>12.4} {:>12.4} {:>12}   {target}{verdict}", format!("{name} ({unit})"), a / scale, b / scale, diff);
    };
    row(w, "peak, per step", g.peak, l.peak, 1e3, "kN", "", None);
    row(w, "time of that peak", g.peak_time, l.peak_time, 1.0, "µs", "", None);
    let pa = rel(g.peak_avg100, l.peak_avg100).abs() <= 0.10;
    row(w, "peak of the 100-step average", g.peak_avg100, l.peak_avg100, 1e3, "kN", "within 10 %", Some(pa));
    let pt = (g.peak_avg100_time - l.peak_avg100_time).abs() <= 3.0;
    row(w, "time of that peak", g.peak_avg100_time, l.peak_avg100_time, 1.0, "µs", "within 3 µs", Some(pt));
    let i105 = rel(g.impulse_105us, l.impulse_105us).abs() <= 0.05;
    row(w, "impulse to 105 µs (trapezoid)", g.impulse_105us, l.impulse_105us, 1.0, "N·s", "within 5 %", Some(i105));
    row(w, "impulse to 200 µs (trapezoid)", g.impulse_200us, l.impulse_200us, 1.0, "N·s", "", None);
    if g.end_time < 200.0 || l.end_time < 200.0 {
        let _ = writeln!(w, "  note: the curves end at {:.2} µs (granula) and {:.2} µs (LIGGGHTS); impulses stop there", g.end_time, l.end_time);
    }
    let _ = writeln!(
        w,
        "  first contact: granula step {}, LIGGGHTS step {}",
        c.first_contact_steps.1,
        c.first_contact_steps.0.map_or("none".into(), |s| s.to_string())
    );
    let lt = &c.liggghts_timing;
    let _ = writeln!(w, "wall clock, one core each ({} steps, {} balls) on {}", lt.steps, lt.atoms, c.cpu);
    let _ = writeln!(
        w,
        "  LIGGGHTS: Loop time {:.2} s (Pair {:.2}, Neigh {:.2}, Comm {:.2}, Output {:.2}, Modify {:.2}, Other {:.2}){}",
        lt.loop_time,
        lt.pair,
        lt.neigh,
        lt.comm,
        lt.output,
        lt.modify,
        lt.other,
        c.liggghts_process.map_or(String::new(), |p| format!("; process {:.2} s wall, {:.2} s CPU", p.wall, p.cpu))
    );
    if c.atoms.1 as usize != c.atoms.0 {
        let _ = writeln!(w, "  LIGGGHTS lost {} of {} balls (left the box)", c.atoms.0 as i64 - c.atoms.1 as i64, c.atoms.0);
    }
    let _ = writeln!(
        w,
        "  granula:  time loop {:.2} s (pair stage {:.2} s = pair_forces {:.2} + accumulate {:.2})",
        c.granula_wall_seconds,
        c.granula_pair_seconds,
        c.granula_pair_forces_only,
        c.granula_pair_seconds - c.granula_pair_forces_only
    );
    let _ = writeln!(
        w,
        "  whole run:     LIGGGHTS Loop time / granula time loop  = {:.2}x   target >= 10x{}",
        c.wall_ratio,
        if c.wall_ratio >= 10.0 { " (met)" } else { " (NOT met)" }
    );
    let _ = writeln!(
        w,
        "  contact stage: LIGGGHTS Pair / granula pair stage      = {:.2}x   target >= 3x{}",
        c.pair_ratio,
        if c.pair_ratio >= 3.0 { " (met)" } else { " (NOT met)" }
    );
    let _ = writeln!(
        w,
        "    (Pair includes summing forces and torques into the balls, hence granula's pair_forces + accumulate; against pair_forces alone: {:.2}x)",
        c.liggghts_timing.pair / c.granula_pair_forces_only
    );
    if let (Some(l), Some(g)) = (c.liggghts_process.filter(|p| p.cpu.is_finite()), c.granula_process) {
        let _ = writeln!(
            w,
            "  whole processes (setup and outputs included): CPU LIGGGHTS {:.2} s / granula {:.2} s = {:.2}x; wall {:.2} s / {:.2} s",
            l.cpu,
            g.cpu,
            l.cpu / g.cpu,
            l.wall,
            g.wall
        );
        if let Some((whole, pair)) = c.cpu_scaled_ratios {
            let _ = writeln!(
                w,
                "  CPU share during the runs: LIGGGHTS {:.0} %, granula {:.0} %; phases scaled to CPU time: whole run {:.2}x, contact stage {:.2}x",
                100.0 * (l.cpu / l.wall).min(1.0),
                100.0 * (g.cpu / g.wall).min(1.0),
                whole,
                pair
            );
        }
    }
    t
}
