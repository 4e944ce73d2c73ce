//! The granula side: a finished `granula impact` output directory and its rebuilt scene.

use std::path::{Path, PathBuf};

use granula::internals::force_curve;
use granula::kernels::damping::DampingMode;
use granula::scene::Scene;
use serde_json::Value;

use super::{parse_process_stat, ProcessTime};
use crate::error::{io_err, PeerError};

/// What the comparison needs from a `granula impact` output directory.
#[derive(Clone, Debug)]
pub struct GranulaRun {
    /// `summary.json`.
    pub summary: Value,
    /// `head_force.csv` as `(µs from the step before first contact, N)`.
    pub curve: Vec<(f64, f64)>,
    /// Time step, s.
    pub dt: f64,
    /// Steps.
    pub steps: u64,
    /// Step count at the first contact (`first_contact_time_s / dt`).
    pub first_contact_step: u64,
    /// Wall-clock seconds of the time loop.
    pub wall_seconds: f64,
    /// `phase_seconds.pair_forces`.
    pub pair_seconds: f64,
    /// `phase_seconds.accumulate` (0 if absent).
    pub accumulate_seconds: f64,
    /// Wall-clock and CPU seconds of the whole `granula impact` process, if `run.sh`
    /// recorded them ([`parse_process_stat`]).
    pub process: Option<ProcessTime>,
}

pub(crate) fn field<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(v, |v, k| v.get(k))
}

/// Reads `summary.json` and `head_force.csv` of a `granula impact` run.
pub fn read_granula(dir: &Path) -> Result<GranulaRun, PeerError> {
    let sp = dir.join("summary.json");
    let text = std::fs::read_to_string(&sp).map_err(io_err(&sp))?;
    let summary: Value =
        serde_json::from_str(&text).map_err(|e| PeerError::Granula { path: sp.clone(), message: format!("not JSON: {e}") })?;
    let num = |k: &str| -> Result<f64, PeerError> {
        field(&summary, k)
            .and_then(Value::as_f64)
            .ok_or_else(|| PeerError::Granula { path: sp.clone(), message: format!("missing number `{k}`") })
    };
    let dt = num("dt")?;
    let steps = num("steps")? as u64;
    let t0 = num("first_contact_time_s")?;
    let wall_seconds = num("wall_seconds")?;
    let pair_seconds = num("phase_seconds.pair_forces")?;
    let accumulate_seconds = num("phase_seconds.accumulate").unwrap_or(0.0);
    let curve = force_curve::read_force_csv(&dir.join("head_force.csv"))?;
    let process = std::fs::read_to_string(dir.join("process_stat.txt")).ok().and_then(|t| parse_process_stat(&t));
    Ok(GranulaRun {
        process,
        summary,
        curve,
        dt,
        steps,
        first_contact_step: (t0 / dt).round() as u64,
        wall_seconds,
        pair_seconds,
        accumulate_seconds,
    })
}

/// The impact scene of a granula run, rebuilt with [`granula::impact::scene`] from the options
/// in its `summary.json`, and checked against it (ball count, rod tip, Δt).
pub fn granula_scene(run: &GranulaRun, dir: &Path) -> Result<(Scene, granula::impact::Rod), PeerError> {
    let sp = dir.join("summary.json");
    let s = &run.summary;
    let bad = |m: String| PeerError::Granula { path: sp.clone(), message: m };
    let num = |k: &str| field(s, k).and_then(Value::as_f64).ok_or_else(|| bad(format!("missing number `{k}`")));
    let packing = field(s, "packing").and_then(Value::as_str).ok_or_else(|| bad("missing string `packing`".into()))?;
    let packing = PathBuf::from(packing);
    let packing = if packing.is_relative() && !packing.exists() { dir.join(&packing) } else { packing };
    let damping = match field(s, "damping").and_then(Value::as_str) {
        None | Some("paper") => DampingMode::Paper,
        Some(other) => return Err(bad(format!("damping \"{other}\": LIGGGHTS has only the paper's β formula"))),
    };
    let options = granula::impact::ImpactOptions {
        packing,
        dt: Some(run.dt),
        t_end: num("t_end")?,
        velocity: num("velocity")?,
        restitution: num("restitution")?,
        friction: num("friction")?,
        skin: field(s, "skin").and_then(Value::as_f64).or_else(|| field(s, "neighbour_list.skin").and_then(Value::as_f64)),
        damping,
    };
    let (scene, rod) = granula::impact::scene(&options)?;
    if let Some(n) = field(s, "particles").and_then(Value::as_u64) {
        if n as usize != scene.particles.len() {
            return Err(bad(format!("{n} particles, but the packing rebuilds to {}", scene.particles.len())));
        }
    }
    if let Some(tip) = field(s, "rod.tip").and_then(Value::as_array) {
        let tip: Vec<f64> = tip.iter().filter_map(Value::as_f64).collect();
        if tip.len() != 3 || (0..3).any(|d| tip[d] != rod.tip[d]) {
            return Err(bad(format!("rod.tip {tip:?} differs from the rebuilt scene's {:?}", rod.tip)));
        }
    }
    if scene.steps() != run.steps {
        return Err(bad(format!("{} steps, but the rebuilt scene has {}", run.steps, scene.steps())));
    }
    Ok((scene, rod))
}
