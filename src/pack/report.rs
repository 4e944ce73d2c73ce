//! What is measured on a packing (module docs of [`super`], "Fill height and volume
//! fraction") and the files it is written to: the packing CSV and its JSON report.

use std::io::Write;
use std::path::Path;

use serde::Serialize;

use super::pairs::close_pairs;
use super::{PackError, PackOptions, PackPhase, PackReport, Packing, PROFILE_SLAB};
use crate::neighbour::CellSearch;

/// Largest ball–ball overlap, largest ball–wall overlap (floor z = 0 and the cylinder of
/// radius `rc` about the z axis), both m, and the number of touching pairs.
fn overlaps(positions: &[[f64; 3]], radii: &[f64], rc: f64) -> (f64, f64, usize) {
    let r_max = radii.iter().fold(0.0f64, |a, &b| a.max(b));
    let mut pair = 0.0f64;
    let mut contacts = 0;
    for (i, j) in close_pairs(&mut CellSearch::default(), positions, 2.0 * r_max) {
        let (a, b) = (positions[i as usize], positions[j as usize]);
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        let overlap = radii[i as usize] + radii[j as usize] - d;
        if overlap > 0.0 {
            contacts += 1;
            pair = pair.max(overlap);
        }
    }
    let mut wall = 0.0f64;
    for (p, &r) in positions.iter().zip(radii) {
        wall = wall.max(r - p[2]).max((p[0] * p[0] + p[1] * p[1]).sqrt() + r - rc);
    }
    (pair, wall, contacts)
}

/// Geometric measurements of a packing in the container (floor z = 0, axis along z).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Measures {
    /// Total mass, kg.
    pub mass: f64,
    /// Largest ball–ball overlap, m.
    pub max_pair_overlap: f64,
    /// Largest ball–wall overlap (floor, cylinder), m.
    pub max_wall_overlap: f64,
    /// Touching pairs.
    pub contacts: usize,
    /// Fill height ([`crate::pack`] docs), m.
    pub fill_height: f64,
    /// Highest ball top, m.
    pub top_height: f64,
    /// `M / (ρ π r² h)`.
    pub volume_fraction: f64,
    /// Mean of the smoothed profile over `z ∈ [¼, ¾] z_top`.
    pub bulk_fraction: f64,
    /// Solid fraction in `ρ < r − 5R`, `5R < z < h − 5R`.
    pub core_fraction: f64,
}

/// Measures a packing of balls (`positions`, `radii`, m; density kg/m³) in the cylinder of
/// radius `container_radius` (m) about the z axis with its floor at z = 0 ([`crate::pack`] docs,
/// "Fill height and volume fraction").
pub fn measure(positions: &[[f64; 3]], radii: &[f64], container_radius: f64, density: f64) -> Measures {
    use std::f64::consts::PI;
    let (pair, wall, contacts) = overlaps(positions, radii, container_radius);
    let volume: f64 = radii.iter().map(|&r| 4.0 / 3.0 * PI * r * r * r).sum();
    let mass = volume * density;
    let r_mean = radii.iter().sum::<f64>() / radii.len().max(1) as f64;
    let top = positions.iter().zip(radii).map(|(p, &r)| p[2] + r).fold(0.0f64, f64::max);
    let area = PI * container_radius * container_radius;

    // Slab profile: the volume of a ball between heights a < b is π ∫ (R² − (z − c)²) dz
    // over the part of [a, b] inside [c − R, c + R].
    let slab = PROFILE_SLAB * r_mean;
    let slabs = (top / slab).ceil() as usize + 1;
    let mut volume_in = vec![0.0f64; slabs];
    let primitive = |r: f64, u: f64| r * r * u - u * u * u / 3.0; // ∫ (R² − u²) du
    for (p, &r) in positions.iter().zip(radii) {
        let (lo, hi) = (p[2] - r, p[2] + r);
        let first = ((lo / slab).floor().max(0.0)) as usize;
        let last = ((hi / slab).floor() as usize).min(slabs - 1);
        for (s, v) in volume_in.iter_mut().enumerate().take(last + 1).skip(first) {
            let a = (s as f64 * slab).max(lo) - p[2];
            let b = ((s + 1) as f64 * slab).min(hi) - p[2];
            if b > a {
                *v += PI * (primitive(r, b) - primitive(r, a));
            }
        }
    }
    let phi: Vec<f64> = volume_in.iter().map(|v| v / (area * slab)).collect();
    // Moving average over one diameter (2R / slab slabs, odd, centred).
    let half = (1.0 / PROFILE_SLAB).round() as usize;
    let smooth: Vec<f64> = (0..slabs)
        .map(|s| {
            let (a, b) = (s.saturating_sub(half), (s + half).min(slabs - 1));
            phi[a..=b].iter().sum::<f64>() / (2 * half + 1) as f64
        })
        .collect();
    let centre = |s: usize| (s as f64 + 0.5) * slab;
    let middle: Vec<f64> = (0..slabs).filter(|&s| centre(s) >= 0.25 * top && centre(s) <= 0.75 * top).map(|s| smooth[s]).collect();
    let bulk = if middle.is_empty() { 0.0 } else { middle.iter().sum::<f64>() / middle.len() as f64 };
    // Highest crossing of bulk/2, from above, interpolated between slab centres.
    let level = 0.5 * bulk;
    let mut fill = top;
    for s in (0..slabs.saturating_sub(1)).rev() {
        if smooth[s] >= level {
            let (z0, z1, f0, f1) = (centre(s), centre(s + 1), smooth[s], smooth[s + 1]);
            fill = if f0 > f1 { z0 + (f0 - level) / (f0 - f1) * (z1 - z0) } else { z0 };
            break;
        }
    }
    // A layer too thin for a bulk can put the crossing above the highest top.
    let fill = fill.min(top);
    // Core: volume of the balls inside ρ < r − 5R, 5R < z < h − 5R, counted by centre
    // (the core is large against a ball, so the surface error is of order R/size).
    let (core_r, core_lo, core_hi) = (container_radius - 5.0 * r_mean, 5.0 * r_mean, fill - 5.0 * r_mean);
    let mut core_volume = 0.0;
    for (p, &r) in positions.iter().zip(radii) {
        if p[0] * p[0] + p[1] * p[1] < core_r * core_r && p[2] > core_lo && p[2] < core_hi {
            core_volume += 4.0 / 3.0 * PI * r * r * r;
        }
    }
    let core_fraction =
        if core_r > 0.0 && core_hi > core_lo { core_volume / (PI * core_r * core_r * (core_hi - core_lo)) } else { 0.0 };
    Measures {
        mass,
        max_pair_overlap: pair,
        max_wall_overlap: wall,
        contacts,
        fill_height: fill,
        top_height: top,
        volume_fraction: mass / (density * area * fill),
        bulk_fraction: bulk,
        core_fraction,
    }
}

/// Writes `packing` to `path` as a packing CSV (`x,y,z,radius`, floats in shortest
/// round-trip form, after `#` comment lines saying how it was made and what was measured),
/// and its report as JSON to `path` with the extension `json`. Each file is written to
/// `NAME.tmp`, synced and renamed, so a reader never sees a partial file. The CSV holds no
/// wall-clock times, so a re-run with the same options gives the same bytes.
pub fn write_packing(path: &Path, packing: &Packing) -> Result<(), PackError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackError::Io { path: path.clone(), source }
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    let o = &packing.options;
    let r = &packing.report;
    let mut text = String::with_capacity(64 * packing.positions.len() + 4096);
    text.push_str(&csv_header(o, r));
    text.push_str("x,y,z,radius\n");
    for (p, radius) in packing.positions.iter().zip(&packing.radii) {
        text.push_str(&format!("{},{},{},{}\n", p[0], p[1], p[2], radius));
    }
    write_atomic(path, text.as_bytes())?;

    let json_path = path.with_extension("json");
    let value = serde_json::json!({
        "granula_version": env!("CARGO_PKG_VERSION"),
        "packing": path.file_name().map(|f| f.to_string_lossy().into_owned()),
        "options": o,
        "report": r,
        "fill_height_definition": FILL_HEIGHT_DEFINITION,
        "kinetic_threshold_definition": KINETIC_THRESHOLD_DEFINITION,
    });
    let mut json = serde_json::to_string_pretty(&value).map_err(|e| PackError::Io { path: json_path.clone(), source: e.into() })?;
    json.push('\n');
    write_atomic(&json_path, json.as_bytes())
}

/// How the fill height is measured (also written into the CSV and JSON).
pub const FILL_HEIGHT_DEFINITION: &str = "fill height h: highest z (floor at z = 0) where the horizontal-slab solid-fraction \
profile (slabs of 0.05 R over the container cross-section, smoothed by a moving average over one diameter) falls to half \
the bulk fraction (its mean over z in [1/4, 3/4] of the highest ball top); volume fraction = M / (rho pi r^2 h)";

/// How the kinetic-energy threshold is defined (also written into the CSV and JSON).
pub const KINETIC_THRESHOLD_DEFINITION: &str =
    "at rest: kinetic energy (translational + rotational) below kinetic_ratio * E_ref, E_ref = N m g (2R), the energy that \
lifts every ball by one diameter, and no unbalanced force (contacts + weight) above force_tolerance weights";

fn csv_header(o: &PackOptions, r: &PackReport) -> String {
    let mut h = String::new();
    let mut line = |s: String| {
        h.push_str("# ");
        h.push_str(&s);
        h.push('\n');
    };
    line(format!(
        "granula pack {}: {} balls of radius {:?} m poured under gravity {:?} m/s^2 into a cylinder of inner radius {:?} m and settled until at rest",
        env!("CARGO_PKG_VERSION"),
        o.count,
        o.radius,
        o.gravity,
        o.container_radius
    ));
    line(format!("frame: container axis along z through the origin, floor at z = 0; seed {}", o.seed));
    line(format!(
        "written at rest at E = {:?} Pa, nu = {:?}, rho = {:?} kg/m^3, friction {:?}, restitution {:?}",
        o.youngs_modulus, o.poisson_ratio, o.density, o.friction, o.restitution
    ));
    line(format!(
        "method (granula::pack): random sequential addition at fraction {:?} below z = {:?} m; frictionless pour at E = {:?} Pa, \
         restitution {:?}, until KE <= {:?} E_ref; freeze with friction to KE <= {:?} E_ref; then for E = {:?} Pa: overlaps \
         removed by Gauss-Seidel projection to <= {:?} R, settling with friction and balls kept from rotating to KE <= {:?} E_ref \
         ({:?} E_ref at the last) and unbalanced forces <= {:?} weights",
        o.initial_fraction,
        o.initial_height(),
        o.soft_youngs_modulus,
        o.pour_restitution,
        o.pour_kinetic_ratio,
        o.freeze_kinetic_ratio,
        o.settle_moduli(),
        o.separation_tolerance,
        o.stage_kinetic_ratio,
        o.kinetic_ratio,
        o.force_tolerance,
    ));
    for p in &r.phases[1..] {
        line(match p.phase {
            PackPhase::Separation(_) => format!(
                "phase {}: {} sweeps, largest overlap {:?} m (target {:?} m)",
                p.phase, p.steps, p.residual, p.target
            ),
            _ => format!(
                "phase {}: E = {:?} Pa, friction {:?}, restitution {:?}, dt = {:?} s, {} steps, {:?} s simulated, kinetic energy \
                 {:?} J (target {:?} J), largest unbalanced force {:?} weights",
                p.phase, p.youngs_modulus, p.friction, p.restitution, p.dt, p.steps, p.simulated_time, p.residual, p.target,
                p.max_unbalanced_force
            ),
        });
    }
    line(format!(
        "mass = {:?} kg; largest overlap = {:?} R (ball-ball {:?} R, ball-wall {:?} R); {} ball-ball contacts",
        r.mass, r.max_overlap_over_radius, r.max_pair_overlap_over_radius, r.max_wall_overlap_over_radius, r.contacts
    ));
    line(format!(
        "kinetic energy = {:?} J <= threshold {:?} J = {:?} E_ref, E_ref = N m g (2R) = {:?} J; largest speed {:?} m/s; largest unbalanced force {:?} weights",
        r.kinetic_energy, r.kinetic_threshold, o.kinetic_ratio, r.reference_energy, r.max_speed, r.max_unbalanced_force
    ));
    line(format!(
        "fill height h = {:?} m; highest ball top {:?} m; volume fraction M/(rho pi r^2 h) = {:?}; bulk fraction {:?}; core fraction {:?}",
        r.fill_height, r.top_height, r.volume_fraction, r.bulk_fraction, r.core_fraction
    ));
    line(FILL_HEIGHT_DEFINITION.to_string());
    h
}

/// Writes `bytes` to `path` atomically ([`crate::atomic`]); an error names `path`.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PackError> {
    crate::atomic::write_atomic(path, |w| w.write_all(bytes)).map_err(|e| PackError::Io { path: path.to_path_buf(), source: e.source })
}
