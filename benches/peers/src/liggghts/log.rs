//! LIGGGHTS's outputs: the timing table of its log and the per-step mesh forces.

use std::path::Path;

use granula::kernels::vec3::Vec3;

use crate::error::{io_err, PeerError};

/// The timing summary of a LIGGGHTS (LAMMPS-style) log.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Timing {
    /// `Loop time of X on P procs for N steps with M atoms`: X, s.
    pub loop_time: f64,
    /// P.
    pub procs: u64,
    /// N.
    pub steps: u64,
    /// M.
    pub atoms: u64,
    /// `Pair` (ball–ball contacts), s.
    pub pair: f64,
    /// `Neigh`, s.
    pub neigh: f64,
    /// `Comm`, s.
    pub comm: f64,
    /// `Output`/`Outpt`, s.
    pub output: f64,
    /// `Modify` (fixes: integration, mesh walls), s; 0 if the log has no such line.
    pub modify: f64,
    /// `Other`, s.
    pub other: f64,
}

/// Parses the last run's timing from a log. Accepts the old layout
/// (`Pair  time (%) = 1.23 (45.6)`) and the table layout (`Pair | min | avg | max | %varavg |
/// %total`, the average taken).
pub fn parse_log(text: &str) -> Result<Timing, String> {
    let start = text.rfind("Loop time of").ok_or("no \"Loop time of\" line (did the run finish?)")?;
    let rest = &text[start..];
    let first = rest.lines().next().unwrap_or("");
    // Loop time of 12.3 on 1 procs for 1000 steps with 4000 atoms
    let words: Vec<&str> = first.split_whitespace().collect();
    let num_after = |key: &str| -> Option<&str> { words.iter().position(|w| *w == key).and_then(|k| words.get(k + 1).copied()) };
    let loop_time: f64 = num_after("of").and_then(|s| s.parse().ok()).ok_or_else(|| format!("bad line: {first}"))?;
    let procs: u64 = num_after("on").and_then(|s| s.parse().ok()).ok_or_else(|| format!("bad line: {first}"))?;
    let steps: u64 = num_after("for").and_then(|s| s.parse().ok()).ok_or_else(|| format!("bad line: {first}"))?;
    let atoms: u64 = num_after("with").and_then(|s| s.parse().ok()).ok_or_else(|| format!("bad line: {first}"))?;
    let mut t = Timing { loop_time, procs, steps, atoms, ..Timing::default() };
    let mut seen_pair = false;
    for line in rest.lines().skip(1).take(40) {
        let line = line.trim();
        let Some(name) = line.split(|c: char| c.is_whitespace() || c == '|').next() else { continue };
        let value = if line.contains('|') {
            // name | min | avg | max | %varavg | %total
            line.split('|').nth(2).and_then(|s| s.trim().parse::<f64>().ok())
        } else if let Some(eq) = line.find('=') {
            line[eq + 1..].split_whitespace().next().and_then(|s| s.parse::<f64>().ok())
        } else {
            None
        };
        let Some(value) = value else { continue };
        match name {
            "Pair" => {
                t.pair = value;
                seen_pair = true;
            }
            "Neigh" => t.neigh = value,
            "Comm" => t.comm = value,
            "Output" | "Outpt" => t.output = value,
            "Modify" => t.modify = value,
            "Other" => t.other = value,
            _ => {}
        }
    }
    if !seen_pair {
        return Err("no `Pair` line after \"Loop time of\"".into());
    }
    Ok(t)
}

/// Reads the per-step forces printed by the deck: `(step, head force, shaft force)`.
pub fn read_forces(path: &Path) -> Result<Vec<(u64, Vec3, Vec3)>, PeerError> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    parse_forces(&text).map_err(|message| PeerError::Parse { path: path.to_path_buf(), message })
}

/// [`read_forces`] on text.
pub fn parse_forces(text: &str) -> Result<Vec<(u64, Vec3, Vec3)>, String> {
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() != 7 {
            return Err(format!("line {}: {} fields, expected 7 (step and six force components)", k + 1, f.len()));
        }
        let step = f[0].parse::<f64>().map_err(|_| format!("line {}: bad step \"{}\"", k + 1, f[0]))?;
        let mut v = [0.0; 6];
        for (j, x) in v.iter_mut().enumerate() {
            *x = f[j + 1].parse::<f64>().map_err(|_| format!("line {}: bad number \"{}\"", k + 1, f[j + 1]))?;
        }
        out.push((step.round() as u64, [v[0], v[1], v[2]], [v[3], v[4], v[5]]));
    }
    Ok(out)
}
