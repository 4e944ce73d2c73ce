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
use crate::world::WorldOptions;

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

/// Marks the runs that no other run beats in both wall time and largest error.
fn mark_pareto(runs: &mut [ConvergenceRun]) {
    let worst = |r: &ConvergenceRun| r.error_impulse.max(r.error_peak_mean).max(r.error_curve_l2);
    let keys: Vec<(f64, f64)> = runs.iter().map(|r| (r.wall_seconds, worst(r))).collect();
    for (k, r) in runs.iter_mut().enumerate() {
        let (t, e) = keys[k];
        r.pareto = !keys.iter().enumerate().any(|(m, &(t2, e2))| m != k && t2 <= t && e2 <= e && (t2 < t || e2 < e));
    }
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
        let summary = crate::impact::run(&scene, &rod, world_options, &mut |_, _| {}, &mut |_| {}).map_err(|s| ImpactError::Stopped(s.instability))?;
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
    let relative = |a: f64, b: f64| if b != 0.0 { (a - b).abs() / b.abs() } else { (a - b).abs() };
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
    let order = |o: Option<f64>| o.map_or("n/a".to_string(), |p| format!("{p:.2}"));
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
