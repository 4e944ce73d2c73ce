//! Accuracy against run time (issue 6, item 1) for the impact benchmark: a sweep of the time
//! step and of the skin, each run timed and compared with a reference run at the finest step.
//!
//! Errors of a run against the reference (all relative, dimensionless):
//! * `impulse_105us`: `|J − J_ref| / J_ref` of the head impulse over the first 105 µs;
//! * `peak_mean`: of the largest window mean of the head force, windows of
//!   [`WINDOW_STEPS`] *recommended* steps (2.2 µs for the paper's scene) for every run: the
//!   paper's 100-step average at the recommended step, but a fixed time window for every Δt,
//!   so that the runs are filtered alike;
//! * `curve_l2`: `‖m − m_ref‖₂ / ‖m_ref‖₂` of those window means over `[0, t_end]`.
//!
//! The observed order `p` of each error is the slope of `log e = a + p log Δt`, a least-squares
//! fit (`faer`, QR) over the runs at the recommended skin other than the reference. A run is on
//! the Pareto front when no other run is both faster and more accurate (in the largest of its
//! three errors).

use std::path::{Path, PathBuf};

use faer::linalg::solvers::SolveLstsq;
use faer::Mat;

use crate::force_curve::impulse;
use crate::impact::{head_curve, ImpactError, ImpactOptions};
use crate::output::{Csv, OutputError};
use crate::scales::Scales;
use crate::scene::Scene;
use crate::world::{World, WorldOptions};

/// Window of the averaged head force, in recommended steps (the paper's curve 2).
pub const WINDOW_STEPS: f64 = 100.0;

/// What to sweep.
#[derive(Clone, Debug)]
pub struct ConvergenceOptions {
    /// The impact scene (its `dt` and `skin` are replaced by the sweep's).
    pub impact: ImpactOptions,
    /// Time steps as multiples of the recommended one; the smallest is the reference.
    pub dt_factors: Vec<f64>,
    /// Skins as multiples of the impact's default skin, each run at the recommended step.
    pub skin_factors: Vec<f64>,
    /// Threads of every run.
    pub threads: usize,
    /// Output directory (`convergence.csv`, `convergence.png`, `convergence.svg`).
    pub out: PathBuf,
}

impl Default for ConvergenceOptions {
    fn default() -> Self {
        ConvergenceOptions {
            impact: ImpactOptions::default(),
            dt_factors: vec![4.0, 2.0, 1.0, 0.5, 0.25, 0.125],
            skin_factors: vec![0.2, 2.0],
            threads: 1,
            out: PathBuf::from("out/convergence"),
        }
    }
}

/// One run of the sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct ConvergenceRun {
    /// Time step, s.
    pub dt: f64,
    /// Skin, m.
    pub skin: f64,
    /// Steps taken.
    pub steps: u64,
    /// List builds.
    pub builds: u64,
    /// Wall-clock seconds of the time loop.
    pub wall_seconds: f64,
    /// Head impulse over the first 105 µs, N·s.
    pub impulse_105us: f64,
    /// Largest window mean of the head force, N, and the middle of its window, µs.
    pub peak_mean: f64,
    /// See `peak_mean`.
    pub peak_mean_time_us: f64,
    /// Relative errors against the reference (0 for the reference itself).
    pub error_impulse: f64,
    /// See `error_impulse`.
    pub error_peak_mean: f64,
    /// See `error_impulse`.
    pub error_curve_l2: f64,
    /// Whether no other run is both faster and more accurate.
    pub pareto: bool,
}

/// The sweep's result.
#[derive(Clone, Debug)]
pub struct ConvergenceReport {
    /// Every run, the Δt sweep first (descending Δt, the reference last of it), then the skins.
    pub runs: Vec<ConvergenceRun>,
    /// Recommended time step, s.
    pub recommended_dt: f64,
    /// Default skin, s.
    pub default_skin: f64,
    /// Observed orders `p` of the impulse, peak and curve errors (`None` with fewer than two
    /// runs with a nonzero error).
    pub orders: [Option<f64>; 3],
}

/// Errors of the sweep.
#[derive(Debug, thiserror::Error)]
pub enum ConvergenceError {
    /// The scene could not be built.
    #[error(transparent)]
    Impact(#[from] ImpactError),
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// A bad option.
    #[error("convergence: {field}: {message}")]
    Option {
        /// The option.
        field: &'static str,
        /// What is wrong and the fix.
        message: String,
    },
}

/// Means of `curve` (`(µs, N)`, increasing time) over windows `[k w, (k + 1) w)`, µs, up to
/// `t_end` µs (a window without samples has mean 0).
pub fn window_means(curve: &[(f64, f64)], width_us: f64, t_end_us: f64) -> Vec<f64> {
    let windows = (t_end_us / width_us).floor().max(0.0) as usize;
    let (mut sum, mut count) = (vec![0.0; windows], vec![0usize; windows]);
    for &(t, f) in curve {
        let k = (t / width_us).floor();
        if k >= 0.0 && (k as usize) < windows {
            sum[k as usize] += f;
            count[k as usize] += 1;
        }
    }
    sum.iter().zip(&count).map(|(&s, &c)| if c > 0 { s / c as f64 } else { 0.0 }).collect()
}

/// Slope `p` of the least-squares line `log y = a + p log x` through the points with
/// `x, y > 0` (`None` with fewer than two).
pub fn observed_order(points: &[(f64, f64)]) -> Option<f64> {
    let usable: Vec<(f64, f64)> = points.iter().copied().filter(|&(x, y)| x > 0.0 && y > 0.0 && x.is_finite() && y.is_finite()).collect();
    if usable.len() < 2 || usable.iter().all(|p| p.0 == usable[0].0) {
        return None;
    }
    let a = Mat::<f64>::from_fn(usable.len(), 2, |i, j| if j == 0 { 1.0 } else { usable[i].0.ln() });
    let b = Mat::<f64>::from_fn(usable.len(), 1, |i, _| usable[i].1.ln());
    let x = a.qr().solve_lstsq(&b);
    Some(x[(1, 0)])
}

/// For each `(wall time, largest error)`, whether no other point is at least as good in both
/// and better in one (the Pareto front).
fn pareto_front(keys: &[(f64, f64)]) -> Vec<bool> {
    keys.iter()
        .enumerate()
        .map(|(k, &(t, e))| !keys.iter().enumerate().any(|(m, &(t2, e2))| m != k && t2 <= t && e2 <= e && (t2 < t || e2 < e)))
        .collect()
}

/// Marks the runs that no other run beats in both wall time and largest error.
fn mark_pareto(runs: &mut [ConvergenceRun]) {
    let keys: Vec<(f64, f64)> = runs.iter().map(|r| (r.wall_seconds, r.error_impulse.max(r.error_peak_mean).max(r.error_curve_l2))).collect();
    for (r, on_front) in runs.iter_mut().zip(pareto_front(&keys)) {
        r.pareto = on_front;
    }
}

/// `|a − b| / |b|`, or `|a − b|` where the reference `b` is 0.
fn relative_error(a: f64, b: f64) -> f64 {
    if b != 0.0 {
        (a - b).abs() / b.abs()
    } else {
        (a - b).abs()
    }
}

/// A fitted order for the tables (`n/a` without a fit).
fn order_text(o: Option<f64>) -> String {
    o.map_or("n/a".to_string(), |p| format!("{p:.2}"))
}

/// Runs the sweep, calling `progress` with a line before each run.
pub fn impact_sweep(options: &ConvergenceOptions, progress: &mut dyn FnMut(&str)) -> Result<ConvergenceReport, ConvergenceError> {
    let positive = |field: &'static str, v: &[f64]| {
        if v.iter().all(|&f| f.is_finite() && f > 0.0) {
            Ok(())
        } else {
            Err(ConvergenceError::Option { field, message: format!("{v:?}: every factor must be finite and > 0") })
        }
    };
    positive("dt_factors", &options.dt_factors)?;
    positive("skin_factors", &options.skin_factors)?;
    if options.dt_factors.len() < 2 {
        return Err(ConvergenceError::Option { field: "dt_factors", message: "need at least two time steps (the smallest is the reference)".into() });
    }
    let base = ImpactOptions { dt: None, skin: None, ..options.impact.clone() };
    let (scene, _) = crate::impact::scene(&base)?;
    let (recommended_dt, default_skin) = (scene.dt, scene.skin);
    let window = WINDOW_STEPS * recommended_dt * 1e6;
    let t_end_us = options.impact.t_end * 1e6;
    let mut factors = options.dt_factors.clone();
    factors.sort_by(|a, b| b.total_cmp(a));
    factors.dedup();
    let cases: Vec<(f64, f64)> = factors
        .iter()
        .map(|&f| (f * recommended_dt, default_skin))
        .chain(options.skin_factors.iter().filter(|&&f| f != 1.0).map(|&f| (recommended_dt, f * default_skin)))
        .collect();
    // The reference first (the finest step), so that every other run is compared as it ends.
    let reference_case = factors.len() - 1;
    let order: Vec<usize> = std::iter::once(reference_case).chain((0..cases.len()).filter(|&k| k != reference_case)).collect();
    let mut measured: Vec<Option<(ConvergenceRun, Vec<f64>)>> = vec![None; cases.len()];
    for (n, &k) in order.iter().enumerate() {
        let (dt, skin) = cases[k];
        let (scene, rod) = crate::impact::scene(&ImpactOptions { dt: Some(dt), skin: Some(skin), ..base.clone() })?;
        progress(&format!("run {}/{}: dt {dt:.4e} s ({} steps), skin {skin:.3e} m", n + 1, cases.len(), scene.steps()));
        let world_options = WorldOptions { threads: options.threads, energy_ledger: false, ..WorldOptions::default() };
        let summary = crate::impact::run(&scene, &rod, world_options, &mut |_, _| {}, &mut crate::impact::Unobserved).map_err(|s| ImpactError::Stopped(Box::new(s.instability)))?;
        let curve = head_curve(&summary);
        let means = window_means(&curve, window, t_end_us);
        let (peak_k, peak) = means.iter().copied().enumerate().fold((0, f64::NEG_INFINITY), |a, (k, m)| if m > a.1 { (k, m) } else { a });
        let run = ConvergenceRun {
            dt,
            skin,
            steps: summary.steps,
            builds: summary.list.builds,
            wall_seconds: summary.wall_seconds,
            impulse_105us: impulse(&curve, 0.0, 105.0),
            peak_mean: peak,
            peak_mean_time_us: (peak_k as f64 + 0.5) * window,
            error_impulse: 0.0,
            error_peak_mean: 0.0,
            error_curve_l2: 0.0,
            pareto: false,
        };
        measured[k] = Some((run, means));
    }
    let (reference, reference_means) = measured[reference_case].clone().expect("the reference ran first");
    let norm = reference_means.iter().map(|m| m * m).sum::<f64>().sqrt();
    let relative = relative_error;
    let mut runs: Vec<ConvergenceRun> = measured
        .into_iter()
        .flatten()
        .map(|(mut r, means)| {
            r.error_impulse = relative(r.impulse_105us, reference.impulse_105us);
            r.error_peak_mean = relative(r.peak_mean, reference.peak_mean);
            let diff = means.iter().zip(&reference_means).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
            r.error_curve_l2 = if norm > 0.0 { diff / norm } else { diff };
            r
        })
        .collect();
    mark_pareto(&mut runs);
    let dt_runs = &runs[..reference_case];
    let order_of = |e: fn(&ConvergenceRun) -> f64| observed_order(&dt_runs.iter().map(|r| (r.dt, e(r))).collect::<Vec<_>>());
    let orders = [order_of(|r| r.error_impulse), order_of(|r| r.error_peak_mean), order_of(|r| r.error_curve_l2)];
    Ok(ConvergenceReport { runs, recommended_dt, default_skin, orders })
}

/// The report as a text table (what `granula convergence` prints).
pub fn table(report: &ConvergenceReport) -> String {
    let mut s = format!(
        "recommended dt {:.4e} s, default skin {:.3e} m; errors relative to the run at the smallest dt; * = Pareto front (time vs largest error)\n",
        report.recommended_dt, report.default_skin
    );
    s.push_str(&format!(
        "{:>11} {:>6} {:>10} {:>7} {:>8} {:>10} {:>10} {:>10} {:>10}\n",
        "dt (s)", "dt/rec", "skin (m)", "steps", "builds", "wall (s)", "impulse", "peak mean", "curve L2"
    ));
    for r in &report.runs {
        s.push_str(&format!(
            "{:>11.4e} {:>6.3} {:>10.3e} {:>7} {:>8} {:>10.2} {:>10.2e} {:>10.2e} {:>10.2e}{}\n",
            r.dt,
            r.dt / report.recommended_dt,
            r.skin,
            r.steps,
            r.builds,
            r.wall_seconds,
            r.error_impulse,
            r.error_peak_mean,
            r.error_curve_l2,
            if r.pareto { " *" } else { "" }
        ));
    }
    let order = order_text;
    s.push_str(&format!(
        "observed order in dt (least squares of log error on log dt): impulse {}, peak mean {}, curve L2 {}\n",
        order(report.orders[0]),
        order(report.orders[1]),
        order(report.orders[2])
    ));
    s
}

/// Writes `convergence.csv` and `convergence.png`/`.svg` (error against wall time, one
/// series per error, the Δt sweep only, the recommended step marked) into `out`.
pub fn write(out: &Path, report: &ConvergenceReport) -> Result<(), ConvergenceError> {
    std::fs::create_dir_all(out).map_err(|source| OutputError { path: out.to_path_buf(), source })?;
    let mut csv = Csv::create(
        out.join("convergence.csv"),
        "dt_s,skin_m,steps,builds,wall_seconds,impulse_105us_Ns,peak_mean_N,peak_mean_time_us,error_impulse,error_peak_mean,error_curve_l2,pareto",
    )?;
    for r in &report.runs {
        csv.row(&[
            r.dt,
            r.skin,
            r.steps as f64,
            r.builds as f64,
            r.wall_seconds,
            r.impulse_105us,
            r.peak_mean,
            r.peak_mean_time_us,
            r.error_impulse,
            r.error_peak_mean,
            r.error_curve_l2,
            f64::from(u8::from(r.pareto)),
        ])?;
    }
    csv.finish()?;
    let dt_runs: Vec<&ConvergenceRun> = report.runs.iter().filter(|r| r.skin == report.default_skin && (r.error_impulse > 0.0 || r.error_curve_l2 > 0.0)).collect();
    let points = |e: fn(&ConvergenceRun) -> f64| dt_runs.iter().filter(|r| e(r) > 0.0).map(|r| (r.wall_seconds, e(r))).collect::<Vec<_>>();
    let (impulse, peak, l2) = (points(|r| r.error_impulse), points(|r| r.error_peak_mean), points(|r| r.error_curve_l2));
    let series: Vec<crate::plot::Series<'_>> = [("impulse to 105 µs", &impulse), ("peak of the window mean", &peak), ("L2 of the window means", &l2)]
        .into_iter()
        .filter(|(_, p)| !p.is_empty())
        .map(|(label, points)| crate::plot::Series { label, points })
        .collect();
    if series.is_empty() {
        return Ok(());
    }
    let marks: Vec<crate::plot::Mark<'_>> = dt_runs
        .iter()
        .filter(|r| r.dt == report.recommended_dt && r.error_curve_l2 > 0.0)
        .map(|r| crate::plot::Mark { label: "recommended dt", x: r.wall_seconds, y: r.error_curve_l2 })
        .collect();
    crate::plot::convergence(&out.join("convergence.png"), &out.join("convergence.svg"), "impact: error against run time (dt sweep)", &series, &marks)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_recovers_a_power_law() {
        let points: Vec<(f64, f64)> = [1e-8, 2e-8, 4e-8, 8e-8].iter().map(|&x: &f64| (x, 3.0 * x.powi(2))).collect();
        let p = observed_order(&points).expect("four points");
        assert!((p - 2.0).abs() < 1e-9, "order {p}");
        assert_eq!(observed_order(&points[..1]), None);
    }

    #[test]
    fn window_means_average_each_window() {
        let curve = [(0.1, 1.0), (0.9, 3.0), (1.5, 5.0), (2.5, 7.0)];
        assert_eq!(window_means(&curve, 1.0, 3.0), vec![2.0, 5.0, 7.0]);
        assert_eq!(window_means(&curve, 1.0, 2.0), vec![2.0, 5.0]);
    }

    #[test]
    fn pareto_keeps_the_undominated_runs() {
        let run = |t: f64, e: f64| ConvergenceRun {
            dt: 1.0,
            skin: 1.0,
            steps: 1,
            builds: 1,
            wall_seconds: t,
            impulse_105us: 0.0,
            peak_mean: 0.0,
            peak_mean_time_us: 0.0,
            error_impulse: e,
            error_peak_mean: 0.0,
            error_curve_l2: 0.0,
            pareto: false,
        };
        let mut runs = vec![run(1.0, 0.1), run(2.0, 0.05), run(3.0, 0.2), run(4.0, 0.0)];
        mark_pareto(&mut runs);
        assert_eq!(runs.iter().map(|r| r.pareto).collect::<Vec<_>>(), vec![true, true, false, true]);
    }
}

/// One run of a two-body sweep ([`two_body_sweep`]).
#[derive(Clone, Debug, PartialEq)]
pub struct TwoBodyRun {
    /// Time step, s.
    pub dt: f64,
    /// Steps taken.
    pub steps: u64,
    /// Wall-clock seconds of the time loop.
    pub wall_seconds: f64,
    /// Contact duration (first to last step with a force, plus one step), s.
    pub duration: f64,
    /// Largest contact force, N.
    pub peak_force: f64,
    /// Normal separation speed over approach speed.
    pub restitution: f64,
    /// Relative errors of the three against the reference values of the report.
    pub error_duration: f64,
    /// See `error_duration`.
    pub error_peak_force: f64,
    /// See `error_duration`.
    pub error_restitution: f64,
    /// Whether no other run is both faster and more accurate (largest of the three errors).
    pub pareto: bool,
}

/// The result of a two-body sweep.
#[derive(Clone, Debug)]
pub struct TwoBodyReport {
    /// The runs, in descending Δt.
    pub runs: Vec<TwoBodyRun>,
    /// Recommended time step, s.
    pub recommended_dt: f64,
    /// Reference duration, peak force and restitution, and where each comes from.
    pub reference: [(f64, &'static str); 3],
    /// Observed orders of the three errors in Δt.
    pub orders: [Option<f64>; 3],
}

/// The first collision of a two-body scene (two particles, or one particle and walls) run at
/// its time step until that contact has ended (at most to the scene's `t_end`). The duration
/// runs from the first to the last step with a contact force, each end moved by the overlap
/// there over the normal speed (the overlap is linear in time at both ends of a contact), so
/// that it is resolved below one step; the restitution is the normal speed after over the
/// normal speed the step before the contact, along the contact normal.
fn collide(scene: &Scene) -> TwoBodyRun {
    let mut world = World::new(scene);
    let r_min = scene.particles.iter().map(|p| p.radius).fold(f64::INFINITY, f64::min);
    let relative_velocity = |w: &World| -> [f64; 3] {
        let p = &w.particles;
        let a = w.slot_of(0).unwrap_or(0);
        match w.slot_of(1) {
            Some(b) => {
                let (va, vb) = (p.velocity(a), p.velocity(b));
                [va[0] - vb[0], va[1] - vb[1], va[2] - vb[2]]
            }
            None => p.velocity(a),
        }
    };
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let max_steps = scene.steps();
    let (mut before, mut normal) = (relative_velocity(&world), None);
    let (mut first, mut last, mut peak) = (None::<(f64, f64)>, None::<(f64, f64)>, 0.0f64);
    let start = std::time::Instant::now();
    for _ in 0..max_steps {
        world.step();
        let slot = world.slot_of(0).unwrap_or(0);
        let f = world.particles.force(slot);
        let magnitude = dot(f, f).sqrt();
        if magnitude > 0.0 {
            let overlap = world.max_overlap().map_or(0.0, |o| o.fraction * r_min);
            first.get_or_insert((world.time(), overlap));
            last = Some((world.time(), overlap));
            // The force on particle 0 is along the normal towards it (plus friction).
            normal.get_or_insert(f.map(|x| x / magnitude));
        } else if first.is_some() {
            break;
        } else {
            before = relative_velocity(&world);
        }
        peak = peak.max(magnitude);
    }
    let wall_seconds = start.elapsed().as_secs_f64();
    let n = normal.unwrap_or([0.0; 3]);
    let (v_in, v_out) = (dot(before, n), dot(relative_velocity(&world), n));
    let duration = match (first, last) {
        (Some((t0, d0)), Some((t1, d1))) => {
            let lead = if v_in < 0.0 { d0 / -v_in } else { 0.0 };
            let trail = if v_out > 0.0 { d1 / v_out } else { 0.0 };
            (t1 + trail) - (t0 - lead)
        }
        _ => 0.0,
    };
    TwoBodyRun {
        dt: scene.dt,
        steps: world.steps(),
        wall_seconds,
        duration,
        peak_force: peak,
        restitution: if v_in < 0.0 { v_out / -v_in } else { 0.0 },
        error_duration: 0.0,
        error_peak_force: 0.0,
        error_restitution: 0.0,
        pareto: false,
    }
}

/// Δt sweep of a two-body scene (two particles, or one particle and walls): contact duration,
/// peak force and restitution of each run against Hertz (duration and peak force of an
/// elastic collision, e = 1 everywhere) and the prescribed e (exact damping), else against the
/// run at the smallest step.
pub fn two_body_sweep(scene: &Scene, dt_factors: &[f64], progress: &mut dyn FnMut(&str)) -> Result<TwoBodyReport, ConvergenceError> {
    let two_body = (scene.particles.len() == 2 && scene.walls.is_empty()) || (scene.particles.len() == 1 && !scene.walls.is_empty());
    if !two_body {
        return Err(ConvergenceError::Option {
            field: "scene",
            message: format!("{} particles and {} walls: the two-body study needs two particles, or one particle and walls", scene.particles.len(), scene.walls.len()),
        });
    }
    if dt_factors.len() < 2 || !dt_factors.iter().all(|&f| f.is_finite() && f > 0.0) {
        return Err(ConvergenceError::Option { field: "dt_factors", message: format!("{dt_factors:?}: need at least two factors, each finite and > 0") });
    }
    let scales = Scales::of(scene);
    let Some(hertz) = scales.collision else {
        return Err(ConvergenceError::Option { field: "scene", message: "the bodies do not approach: no collision to study".into() });
    };
    let mut factors = dt_factors.to_vec();
    factors.sort_by(|a, b| b.total_cmp(a));
    factors.dedup();
    let mut runs = Vec::new();
    for (k, &f) in factors.iter().enumerate() {
        let mut s = scene.clone();
        s.dt = f * scales.recommended_dt;
        progress(&format!("run {}/{}: dt {:.4e} s", k + 1, factors.len(), s.dt));
        runs.push(collide(&s));
    }
    let finest = runs.last().cloned().expect("at least two runs");
    let elastic = scene.materials.iter().all(|m| m.restitution == 1.0) && scene.pairs.iter().all(|p| p.restitution == 1.0);
    let (e_prescribed, _) = if scene.particles.len() == 2 {
        scene.pair_values(scene.particles[0].material, scene.particles[1].material)
    } else {
        scene.pair_values(scene.particles[0].material, scene.walls[0].material)
    };
    let exact_damping = scene.damping == granula_kernels::damping::DampingMode::Exact;
    let reference = [
        if elastic { (hertz.exact_duration(), "Hertz") } else { (finest.duration, "finest run") },
        if elastic { (hertz.peak_force, "Hertz") } else { (finest.peak_force, "finest run") },
        if exact_damping { (e_prescribed, "prescribed e") } else { (finest.restitution, "finest run") },
    ];
    let relative = relative_error;
    for r in &mut runs {
        r.error_duration = relative(r.duration, reference[0].0);
        r.error_peak_force = relative(r.peak_force, reference[1].0);
        r.error_restitution = relative(r.restitution, reference[2].0);
    }
    let keys: Vec<(f64, f64)> = runs.iter().map(|r| (r.wall_seconds, r.error_duration.max(r.error_peak_force).max(r.error_restitution))).collect();
    for (r, on_front) in runs.iter_mut().zip(pareto_front(&keys)) {
        r.pareto = on_front;
    }
    let order_of = |e: fn(&TwoBodyRun) -> f64| observed_order(&runs.iter().map(|r| (r.dt, e(r))).collect::<Vec<_>>());
    let orders = [order_of(|r| r.error_duration), order_of(|r| r.error_peak_force), order_of(|r| r.error_restitution)];
    Ok(TwoBodyReport { runs, recommended_dt: scales.recommended_dt, reference, orders })
}

/// The two-body report as a text table.
pub fn two_body_table(report: &TwoBodyReport) -> String {
    let [(d, ds), (f, fs), (e, es)] = report.reference;
    let mut s = format!(
        "recommended dt {:.4e} s; references: duration {d:.4e} s ({ds}), peak force {f:.4e} N ({fs}), restitution {e:.6} ({es}); * = Pareto front\n",
        report.recommended_dt
    );
    s.push_str(&format!(
        "{:>11} {:>6} {:>7} {:>10} {:>11} {:>11} {:>9} {:>10} {:>10} {:>11}\n",
        "dt (s)", "dt/rec", "steps", "wall (s)", "duration", "peak (N)", "e", "err dur", "err peak", "err e"
    ));
    for r in &report.runs {
        s.push_str(&format!(
            "{:>11.4e} {:>6.3} {:>7} {:>10.2e} {:>11.4e} {:>11.4e} {:>9.6} {:>10.2e} {:>10.2e} {:>11.2e}{}\n",
            r.dt,
            r.dt / report.recommended_dt,
            r.steps,
            r.wall_seconds,
            r.duration,
            r.peak_force,
            r.restitution,
            r.error_duration,
            r.error_peak_force,
            r.error_restitution,
            if r.pareto { " *" } else { "" }
        ));
    }
    let order = order_text;
    s.push_str(&format!(
        "observed order in dt: duration {}, peak force {}, restitution {}\n",
        order(report.orders[0]),
        order(report.orders[1]),
        order(report.orders[2])
    ));
    s
}

/// Writes `convergence.csv` and `convergence.png`/`.svg` of a two-body sweep into `out`.
pub fn write_two_body(out: &Path, report: &TwoBodyReport) -> Result<(), ConvergenceError> {
    std::fs::create_dir_all(out).map_err(|source| OutputError { path: out.to_path_buf(), source })?;
    let mut csv = Csv::create(
        out.join("convergence.csv"),
        "dt_s,steps,wall_seconds,duration_s,peak_force_N,restitution,error_duration,error_peak_force,error_restitution,pareto",
    )?;
    for r in &report.runs {
        csv.row(&[
            r.dt,
            r.steps as f64,
            r.wall_seconds,
            r.duration,
            r.peak_force,
            r.restitution,
            r.error_duration,
            r.error_peak_force,
            r.error_restitution,
            f64::from(u8::from(r.pareto)),
        ])?;
    }
    csv.finish()?;
    let points = |e: fn(&TwoBodyRun) -> f64| report.runs.iter().filter(|r| e(r) > 0.0 && r.wall_seconds > 0.0).map(|r| (r.wall_seconds, e(r))).collect::<Vec<_>>();
    let (d, f, e) = (points(|r| r.error_duration), points(|r| r.error_peak_force), points(|r| r.error_restitution));
    let series: Vec<crate::plot::Series<'_>> = [("contact duration", &d), ("peak force", &f), ("restitution", &e)]
        .into_iter()
        .filter(|(_, p)| !p.is_empty())
        .map(|(label, points)| crate::plot::Series { label, points })
        .collect();
    if series.is_empty() {
        return Ok(());
    }
    let marks: Vec<crate::plot::Mark<'_>> = report
        .runs
        .iter()
        .filter(|r| r.dt == report.recommended_dt && r.error_peak_force > 0.0 && r.wall_seconds > 0.0)
        .map(|r| crate::plot::Mark { label: "recommended dt", x: r.wall_seconds, y: r.error_peak_force })
        .collect();
    crate::plot::convergence(&out.join("convergence.png"), &out.join("convergence.svg"), "two bodies: error against run time (dt sweep)", &series, &marks)?;
    Ok(())
}
