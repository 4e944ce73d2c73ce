//! Metrics of a head-force curve (the benchmark's output, docs/model.md "The benchmark scene"):
//! the peak of the per-step curve and of its 100-step average, their times, and the impulse
//! up to 105 µs (the end of the paper's experiment) and 200 µs (the end of the run).
//!
//! A curve is a list of `(time, force)` samples, time in µs from the first contact (the
//! convention of `head_force.csv`), force in N, in increasing time. Samples before time 0
//! are ignored by [`metrics`].
//!
//! The impulse is the trapezoid rule on the samples, `Σ ½ (F_k + F_{k+1}) (t_{k+1} − t_k)`,
//! in N·s (times converted from µs), over `[0, T]`; a sample interval that straddles `T` (or
//! 0) is cut at `T` with the force interpolated linearly. For a curve that ends before `T`
//! the sum stops at its last sample; [`CurveMetrics::end_time`] tells.

use std::path::{Path, PathBuf};

/// A failure to read a force curve.
#[derive(Debug, thiserror::Error)]
pub enum ForceCurveError {
    /// The file could not be read.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause (shown in the message, not chained, so it is printed once).
        cause: std::io::Error,
    },
    /// The file's content is not a force curve.
    #[error("{}:{line}: {message}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Means of consecutive blocks of `block` samples: `(time at the middle of the block, mean
/// force)`, where the middle is half-way between the block's first and last sample times.
/// The last block holds the remaining samples when `samples.len()` is not a multiple of
/// `block` (as in `head_force_avg100.csv`). `block = 0` gives no blocks.
pub fn block_average(samples: &[(f64, f64)], block: usize) -> Vec<(f64, f64)> {
    if block == 0 {
        return Vec::new();
    }
    samples
        .chunks(block)
        .map(|b| {
            let mean = b.iter().map(|s| s.1).sum::<f64>() / b.len() as f64;
            (0.5 * (b[0].0 + b[b.len() - 1].0), mean)
        })
        .collect()
}

/// `∫_a^b F dt` by the trapezoid rule on `samples` (time µs, force N), in N·s; intervals cut
/// at `a` and `b` with linear interpolation. Parts of `[a, b]` outside the samples count 0.
pub fn impulse(samples: &[(f64, f64)], a: f64, b: f64) -> f64 {
    let mut sum = 0.0;
    for w in samples.windows(2) {
        let ((t0, f0), (t1, f1)) = (w[0], w[1]);
        if t1 <= t0 {
            continue;
        }
        let lo = t0.max(a);
        let hi = t1.min(b);
        if hi <= lo {
            continue;
        }
        let at = |t: f64| f0 + (f1 - f0) * (t - t0) / (t1 - t0);
        sum += 0.5 * (at(lo) + at(hi)) * (hi - lo);
    }
    sum * 1e-6
}

/// The metrics of one head-force curve.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct CurveMetrics {
    /// Largest per-step force, N.
    pub peak: f64,
    /// Its time, µs (the first sample with that force).
    pub peak_time: f64,
    /// Largest 100-step mean ([`block_average`] with blocks of 100 samples), N.
    pub peak_avg100: f64,
    /// Its time (middle of the block), µs.
    pub peak_avg100_time: f64,
    /// Impulse over `[0, 105 µs]`, N·s.
    pub impulse_105us: f64,
    /// Impulse over `[0, 200 µs]`, N·s.
    pub impulse_200us: f64,
    /// Impulse over the whole curve from 0, N·s.
    pub impulse_total: f64,
    /// Time of the last sample, µs (the impulses stop there if it is before 105 or 200 µs).
    pub end_time: f64,
    /// Samples at times ≥ 0.
    pub samples: usize,
}

/// Block length of the averaged curve, steps (the paper's curve 2).
pub const AVERAGE_BLOCK: usize = 100;

/// The metrics of `per_step` (`(time µs from first contact, force N)` every step, increasing
/// time); samples before time 0 are ignored. An empty curve gives zeros.
pub fn metrics(per_step: &[(f64, f64)]) -> CurveMetrics {
    let start = per_step.iter().position(|s| s.0 >= 0.0).unwrap_or(per_step.len());
    let curve = &per_step[start..];
    let mut peak = (0.0, 0.0);
    if let Some(&first) = curve.first() {
        peak = (first.0, first.1);
        for &(t, f) in curve {
            if f > peak.1 {
                peak = (t, f);
            }
        }
    }
    let avg = block_average(curve, AVERAGE_BLOCK);
    let mut peak_avg = avg.first().copied().unwrap_or((0.0, 0.0));
    for &(t, f) in &avg {
        if f > peak_avg.1 {
            peak_avg = (t, f);
        }
    }
    let end_time = curve.last().map_or(0.0, |s| s.0);
    CurveMetrics {
        peak: peak.1,
        peak_time: peak.0,
        peak_avg100: peak_avg.1,
        peak_avg100_time: peak_avg.0,
        impulse_105us: impulse(curve, 0.0, 105.0),
        impulse_200us: impulse(curve, 0.0, 200.0),
        impulse_total: impulse(curve, 0.0, f64::INFINITY),
        end_time,
        samples: curve.len(),
    }
}

/// Reads a force curve from a CSV file with a header: the column named `time_us` (else the
/// first) and the column named `head_force_N` (else the second). `#` lines and blank lines
/// are skipped.
pub fn read_force_csv(path: &Path) -> Result<Vec<(f64, f64)>, ForceCurveError> {
    let text = std::fs::read_to_string(path).map_err(|cause| ForceCurveError::Io { path: path.to_path_buf(), cause })?;
    parse_force_csv(&text).map_err(|(line, message)| ForceCurveError::Format { path: path.to_path_buf(), line, message })
}

/// [`read_force_csv`] on text; errors are `(line, message)`.
pub fn parse_force_csv(text: &str) -> Result<Vec<(f64, f64)>, (usize, String)> {
    let mut columns: Option<(usize, usize)> = None;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let Some((ct, cf)) = columns else {
            let find = |name: &str| fields.iter().position(|f| *f == name);
            if fields.iter().any(|f| f.parse::<f64>().is_err()) {
                columns = Some((find("time_us").unwrap_or(0), find("head_force_N").unwrap_or(1)));
                continue;
            }
            // No header: the first two columns, and this line is data.
            columns = Some((0, 1));
            let (t, f) = pick(&fields, 0, 1).map_err(|m| (k + 1, m))?;
            out.push((t, f));
            continue;
        };
        let (t, f) = pick(&fields, ct, cf).map_err(|m| (k + 1, m))?;
        out.push((t, f));
    }
    if columns.is_none() {
        return Err((1, "no header and no data".into()));
    }
    Ok(out)
}

fn pick(fields: &[&str], ct: usize, cf: usize) -> Result<(f64, f64), String> {
    let get = |c: usize| -> Result<f64, String> {
        let s = fields.get(c).ok_or_else(|| format!("{} columns; column {} missing", fields.len(), c + 1))?;
        let v = s.parse::<f64>().map_err(|_| format!("column {}: \"{s}\" is not a number", c + 1))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("column {}: {v} is not finite", c + 1))
        }
    };
    Ok((get(ct)?, get(cf)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_and_trapezoid() {
        let s: Vec<(f64, f64)> = (0..250).map(|k| (k as f64, 1.0)).collect();
        let b = block_average(&s, 100);
        assert_eq!(b.len(), 3);
        assert_eq!(b[0], (49.5, 1.0));
        assert_eq!(b[2], (224.5, 1.0));
        // 1 N for 200 µs = 2e-4 N·s; cut at 105 µs.
        assert!((impulse(&s, 0.0, 105.0) - 1.05e-4).abs() < 1e-18);
        assert!((impulse(&s, 10.5, 20.25) - 9.75e-6).abs() < 1e-18);
        let m = metrics(&s);
        assert!((m.impulse_200us - 2e-4).abs() < 1e-18);
        assert_eq!(m.end_time, 249.0);
    }

    #[test]
    fn parse_with_and_without_header() {
        let t = "time_us,head_force_N,shaft_force_N\n0,0,0\n0.01,5,1\n";
        assert_eq!(parse_force_csv(t).unwrap(), vec![(0.0, 0.0), (0.01, 5.0)]);
        let t = "shaft_force_N,time_us,head_force_N\n9,0,1\n";
        assert_eq!(parse_force_csv(t).unwrap(), vec![(0.0, 1.0)]);
        assert_eq!(parse_force_csv("1,2\n3,4\n").unwrap(), vec![(1.0, 2.0), (3.0, 4.0)]);
        assert!(parse_force_csv("time_us,head_force_N\n0,x\n").is_err());
    }
}
