//! LIGGGHTS 3.8 side by side with granula on the impact benchmark (issue 5, item 4;
//! `benches/peers/liggghts/README.md` documents the command and the measurements).
//!
//! What this module does:
//!
//! - [`write_case`]: an input deck equivalent to a `granula impact` run — the same balls
//!   (radii, positions and velocities written with round-trip precision to a `read_data`
//!   file), the same material, e, μ, Δt, skin and step count, the paper's damping (β formula,
//!   force clipped at zero as in granula: `limitForce on`), and the rod as two STL meshes
//!   written by [`crate::stl`] (head with 0.2 mm cells, shaft), in granula's own frame, so
//!   no coordinate is transformed. The forces on both meshes are printed every step.
//! - [`run`]: runs `liggghts -in deck` serially (one process, one core) and times it.
//! - [`parse_log`]: the `Loop time` line and the timing breakdown (`Pair`, `Neigh`, `Comm`,
//!   `Output`, `Modify`, `Other`) of its log, in either of the two table layouts LAMMPS-based
//!   codes print.
//! - [`compare`] / [`print_comparison`]: both codes' curve metrics
//!   ([`crate::force_curve::metrics`]) with their differences against the targets,
//!   and the wall-clock and contact-stage ratios.
//! - [`one_ball`]: a single ball at 160 m/s onto the head mesh (face, edge or vertex) in
//!   LIGGGHTS and granula against the Hertz peak force and duration.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use granula_kernels::damping::DampingMode;
use granula_kernels::material::{effective_youngs_modulus, sphere_mass};
use granula_kernels::vec3::{add, dot, norm, scale, sub, Vec3};
use serde_json::{json, Value};

use crate::force_curve::{self, CurveMetrics};
use crate::scales::HertzCollision;
use crate::scene::{Material, ParticleSpec, Scene, WallKind};
use crate::stl::{self, RodGeometry, RodMesh, StlError};

/// Why a LIGGGHTS comparison step failed.
#[derive(Debug, thiserror::Error)]
pub enum PeerError {
    /// Reading or writing a file failed.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause (shown in the message, not chained, so it is printed once).
        cause: std::io::Error,
    },
    /// The mesh could not be built or written.
    #[error(transparent)]
    Stl(#[from] StlError),
    /// A granula output is missing a field or has a wrong one.
    #[error("{}: {message}", path.display())]
    Granula {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// LIGGGHTS could not be started or failed.
    #[error("LIGGGHTS: {0}")]
    Run(String),
    /// A LIGGGHTS output could not be parsed.
    #[error("{}: {message}", path.display())]
    Parse {
        /// The file (or `log` for text).
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A setting is out of range.
    #[error("{0}")]
    Setting(String),
    /// Building the granula side failed.
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// Building the impact scene failed.
    #[error(transparent)]
    Impact(#[from] crate::impact::ImpactError),
    /// A force curve could not be read.
    #[error(transparent)]
    Curve(#[from] force_curve::ForceCurveError),
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> PeerError + '_ {
    move |cause| PeerError::Io { path: path.to_path_buf(), cause }
}

/// Default head cell size, m: the paper's 0.2 mm.
pub const HEAD_CELL: f64 = 0.2e-3;
/// Default axial spacing of the shaft's rings, m (its circumferential spacing is the head's,
/// so its facets are 0.2 mm × 5 mm: smallest angle 2.3°, above LIGGGHTS's `curvature` and its
/// 0.5° warning). LIGGGHTS's cost grows with the facet count whether or not a ball is near.
pub const SHAFT_CELL: f64 = 5e-3;
/// LIGGGHTS's default `curvature` of `fix mesh/surface`, degrees.
pub const DEFAULT_CURVATURE_DEG: f64 = 0.256235;

/// Everything the deck needs besides the balls.
#[derive(Clone, Debug, PartialEq)]
pub struct DeckSettings {
    /// Time step, s.
    pub dt: f64,
    /// Steps to run.
    pub steps: u64,
    /// Neighbour skin, m.
    pub skin: f64,
    /// Young's modulus of balls and rod, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio of balls and rod.
    pub poisson_ratio: f64,
    /// Density of the balls, kg/m³.
    pub density: f64,
    /// Coefficient of restitution (ball–ball and ball–rod).
    pub restitution: f64,
    /// Friction coefficient (ball–ball and ball–rod).
    pub friction: f64,
    /// The rod, in granula's frame (used as is). Its `length` is the meshed length from
    /// the tip, which [`impact_settings`] cuts to what the balls can reach.
    pub rod: RodGeometry,
    /// Head cell size, m.
    pub head_cell: f64,
    /// Shaft ring spacing, m.
    pub shaft_cell: f64,
    /// `curvature` of the head and shaft meshes, degrees; `None`: LIGGGHTS's default.
    pub curvature_deg: Option<f64>,
    /// Steps between thermo lines (and `check/timestep/gran` evaluations, which must match).
    pub thermo_every: u64,
    /// Largest distance a ball can travel during the run, m (sets the box margin).
    pub travel: f64,
    /// A comment line for the deck's header.
    pub title: String,
}

/// File names inside a case directory.
pub mod files {
    /// The input deck.
    pub const DECK: &str = "in.impact";
    /// The balls (`read_data`).
    pub const DATA: &str = "data.balls";
    /// The head mesh (ASCII STL, mm).
    pub const HEAD: &str = "head.stl";
    /// The shaft mesh (ASCII STL, mm).
    pub const SHAFT: &str = "shaft.stl";
    /// Per-step forces printed by the deck: `step hx hy hz sx sy sz`.
    pub const FORCES: &str = "forces.txt";
    /// LIGGGHTS's log.
    pub const LOG: &str = "log.liggghts";
    /// LIGGGHTS's standard output and error.
    pub const SCREEN: &str = "screen.txt";
    /// Wall-clock and CPU seconds of the LIGGGHTS process, measured by granula:
    /// `wall_seconds cpu_seconds` (CPU: user + system, from `/proc/self/stat`; `nan` if
    /// unavailable).
    pub const PROCESS_TIME: &str = "process_seconds.txt";
}

/// The simulation box: the balls (grown by 1.5 × the travel in every direction, so a ball
/// would have to move 1.5 × faster than any ball starts to leave it) and the rod, plus a
/// millimetre. The boundaries are fixed (`f f f`; shrink-wrapping with `m m m` cost 30 % more
/// per step with the mesh); a ball that leaves anyway is lost, which the comparison reports
/// from the atom count at the end.
pub fn simulation_box(balls: &[ParticleSpec], s: &DeckSettings) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for b in balls {
        for d in 0..3 {
            lo[d] = lo[d].min(b.position[d] - b.radius - 1.5 * s.travel);
            hi[d] = hi[d].max(b.position[d] + b.radius + 1.5 * s.travel);
        }
    }
    let a = s.rod.unit_axis();
    let end = add(s.rod.tip, scale(a, s.rod.length));
    for d in 0..3 {
        // A cylinder's extent across axis component a_d is r sqrt(1 − a_d²).
        let half = s.rod.radius * (1.0 - a[d] * a[d]).max(0.0).sqrt();
        let c = s.rod.head_centre();
        for p in [c, end] {
            lo[d] = lo[d].min(p[d] - half);
            hi[d] = hi[d].max(p[d] + half);
        }
        lo[d] = lo[d].min(s.rod.tip[d]);
        hi[d] = hi[d].max(s.rod.tip[d]);
        lo[d] -= 1e-3;
        hi[d] += 1e-3;
    }
    (lo, hi)
}

/// The `read_data` file: header, `Atoms` (`id type diameter density x y z`, type 1) and
/// `Velocities` (`id vx vy vz ωx ωy ωz`), every number in shortest round-trip form.
pub fn data_text(balls: &[ParticleSpec], density: f64, bx: ([f64; 3], [f64; 3]), title: &str) -> String {
    let mut t = String::with_capacity(120 * balls.len() + 400);
    let _ = writeln!(t, "LIGGGHTS data file written by granula: {title}");
    let _ = writeln!(t);
    let _ = writeln!(t, "{} atoms", balls.len());
    let _ = writeln!(t, "2 atom types");
    let _ = writeln!(t);
    for (d, name) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(t, "{:e} {:e} {name}lo {name}hi", bx.0[d], bx.1[d]);
    }
    let _ = writeln!(t);
    let _ = writeln!(t, "Atoms");
    let _ = writeln!(t);
    for (k, b) in balls.iter().enumerate() {
        let p = b.position;
        let _ = writeln!(t, "{} 1 {:e} {:e} {:e} {:e} {:e}", k + 1, 2.0 * b.radius, density, p[0], p[1], p[2]);
    }
    let _ = writeln!(t);
    let _ = writeln!(t, "Velocities");
    let _ = writeln!(t);
    for (k, b) in balls.iter().enumerate() {
        let (v, w) = (b.velocity, b.angular_velocity);
        let _ = writeln!(t, "{} {:e} {:e} {:e} {:e} {:e} {:e}", k + 1, v[0], v[1], v[2], w[0], w[1], w[2]);
    }
    t
}

/// The input deck (see the module documentation and the README for the reasons of each
/// setting). Type 1 is the balls, type 2 the rod; both get the same material.
pub fn deck_text(s: &DeckSettings, atoms: usize) -> String {
    let e = s.restitution;
    let mu = s.friction;
    let curvature = s.curvature_deg.map(|c| format!(" curvature {c:e}")).unwrap_or_default();
    let mut t = String::new();
    let w = &mut t;
    let _ = writeln!(w, "# LIGGGHTS 3.8 deck written by granula (`granula liggghts`): {}", s.title);
    let _ = writeln!(w, "# {atoms} balls from {}, rod meshes {} and {}.", files::DATA, files::HEAD, files::SHAFT);
    let _ = writeln!(w, "# Same balls, material, e, mu, dt, skin and steps as the granula run; paper damping");
    let _ = writeln!(w, "# (beta = ln e / sqrt(ln^2 e + pi^2)) with the normal force clipped at 0 (limitForce on),");
    let _ = writeln!(w, "# as granula's damping = \"paper\".");
    let _ = writeln!(w, "atom_style granular");
    let _ = writeln!(w, "atom_modify map array");
    let _ = writeln!(w, "boundary f f f");
    let _ = writeln!(w, "newton off");
    let _ = writeln!(w, "communicate single vel yes");
    let _ = writeln!(w, "units si");
    let _ = writeln!(w, "read_data {}", files::DATA);
    let _ = writeln!(w, "neighbor {:e} bin", s.skin);
    let _ = writeln!(w, "neigh_modify delay 0");
    let _ = writeln!(w, "hard_particles yes");
    let _ = writeln!(w, "fix m1 all property/global youngsModulus peratomtype {0:e} {0:e}", s.youngs_modulus);
    let _ = writeln!(w, "fix m2 all property/global poissonsRatio peratomtype {0:e} {0:e}", s.poisson_ratio);
    let _ = writeln!(w, "fix m3 all property/global coefficientRestitution peratomtypepair 2 {e:e} {e:e} {e:e} {e:e}");
    let _ = writeln!(w, "fix m4 all property/global coefficientFriction peratomtypepair 2 {mu:e} {mu:e} {mu:e} {mu:e}");
    let _ = writeln!(w, "pair_style gran model hertz tangential history limitForce on");
    let _ = writeln!(w, "pair_coeff * *");
    let _ = writeln!(w, "timestep {:e}", s.dt);
    let _ = writeln!(w, "fix head all mesh/surface/stress file {} type 2 scale 0.001{curvature}", files::HEAD);
    let _ = writeln!(w, "fix shaft all mesh/surface/stress file {} type 2 scale 0.001{curvature}", files::SHAFT);
    let _ = writeln!(w, "fix walls all wall/gran model hertz tangential history mesh n_meshes 2 meshes head shaft limitForce on");
    let _ = writeln!(w, "fix integr all nve/sphere");
    let _ = writeln!(w, "fix ts all check/timestep/gran {} 0.2 0.2", s.thermo_every);
    let _ = writeln!(w, "variable n equal step");
    for (k, c) in ["hx", "hy", "hz"].iter().enumerate() {
        let _ = writeln!(w, "variable {c} equal f_head[{}]", k + 1);
    }
    for (k, c) in ["sx", "sy", "sz"].iter().enumerate() {
        let _ = writeln!(w, "variable {c} equal f_shaft[{}]", k + 1);
    }
    let _ = writeln!(
        w,
        "fix out all print 1 \"${{n}} ${{hx}} ${{hy}} ${{hz}} ${{sx}} ${{sy}} ${{sz}}\" file {} screen no title \"# step head_fx head_fy head_fz shaft_fx shaft_fy shaft_fz (N, force of the balls on the mesh)\"",
        files::FORCES
    );
    let _ = writeln!(w, "thermo_style custom step atoms ke cpu");
    let _ = writeln!(w, "thermo {}", s.thermo_every);
    let _ = writeln!(w, "thermo_modify lost ignore norm no");
    let _ = writeln!(w, "run {}", s.steps);
    t
}

/// The files of a written case.
#[derive(Clone, Debug)]
pub struct Case {
    /// The case directory.
    pub dir: PathBuf,
    /// The mesh that was written.
    pub mesh: RodMesh,
    /// The settings.
    pub settings: DeckSettings,
    /// Balls in the data file.
    pub atoms: usize,
}

/// Writes the deck, the data file and both meshes into `dir` (created if needed), each
/// atomically.
pub fn write_case(dir: &Path, balls: &[ParticleSpec], settings: &DeckSettings) -> Result<Case, PeerError> {
    if !(settings.dt.is_finite() && settings.dt > 0.0) {
        return Err(PeerError::Setting(format!("dt {} must be > 0", settings.dt)));
    }
    if settings.thermo_every == 0 {
        return Err(PeerError::Setting("thermo interval must be ≥ 1".into()));
    }
    if balls.is_empty() {
        return Err(PeerError::Setting("no balls".into()));
    }
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mesh = stl::rod_mesh(&settings.rod, settings.head_cell, settings.shaft_cell)?;
    stl::write_ascii(&dir.join(files::HEAD), "head", &mesh.head, 1e-3)?;
    stl::write_ascii(&dir.join(files::SHAFT), "shaft", &mesh.shaft, 1e-3)?;
    let bx = simulation_box(balls, settings);
    let data = data_text(balls, settings.density, bx, &settings.title);
    stl::write_atomic(&dir.join(files::DATA), |w| w.write_all(data.as_bytes()))?;
    let deck = deck_text(settings, balls.len());
    stl::write_atomic(&dir.join(files::DECK), |w| w.write_all(deck.as_bytes()))?;
    Ok(Case { dir: dir.to_path_buf(), mesh, settings: settings.clone(), atoms: balls.len() })
}

/// CPU seconds (user + system) of this process's waited-for children, from fields 16 and 17
/// of `/proc/self/stat` in clock ticks of 1/100 s (Linux's `USER_HZ`); `None` off Linux.
pub fn children_cpu_seconds() -> Option<f64> {
    stat_children_cpu_seconds(&std::fs::read_to_string("/proc/self/stat").ok()?)
}

/// The children's CPU seconds (`cutime + cstime`) in the text of a `/proc/PID/stat` file.
pub fn stat_children_cpu_seconds(stat: &str) -> Option<f64> {
    // Fields after the command name, which is in parentheses and may contain spaces.
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // `rest` starts at field 3 (state); cutime is field 16, cstime 17.
    let cutime: f64 = f.get(16 - 3)?.parse().ok()?;
    let cstime: f64 = f.get(17 - 3)?.parse().ok()?;
    Some((cutime + cstime) / 100.0)
}

/// Wall-clock and CPU seconds of a LIGGGHTS process.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ProcessTime {
    /// Wall clock, s.
    pub wall: f64,
    /// User + system CPU, s (NaN if unknown).
    pub cpu: f64,
}

/// Runs `liggghts -in in.impact -log log.liggghts` in the case directory as one process
/// (serial, one core; `OMP_NUM_THREADS=1`), its screen output into `screen.txt`; returns
/// the wall-clock and CPU seconds of the process (also written to `process_seconds.txt`).
pub fn run(binary: &Path, dir: &Path) -> Result<ProcessTime, PeerError> {
    let screen_path = dir.join(files::SCREEN);
    let screen = std::fs::File::create(&screen_path).map_err(io_err(&screen_path))?;
    let screen_err = screen.try_clone().map_err(io_err(&screen_path))?;
    let _ = std::fs::remove_file(dir.join(files::LOG));
    let _ = std::fs::remove_file(dir.join(files::FORCES));
    let cpu_before = children_cpu_seconds();
    let start = Instant::now();
    let status = Command::new(binary)
        .args(["-in", files::DECK, "-log", files::LOG])
        .current_dir(dir)
        .env("OMP_NUM_THREADS", "1")
        .stdin(std::process::Stdio::null())
        .stdout(screen)
        .stderr(screen_err)
        .status()
        .map_err(|e| PeerError::Run(format!("cannot start {}: {e} (install it with `apt-get install -y liggghts`)", binary.display())))?;
    let seconds = start.elapsed().as_secs_f64();
    let cpu = match (cpu_before, children_cpu_seconds()) {
        (Some(a), Some(b)) => b - a,
        _ => f64::NAN,
    };
    if !status.success() {
        let tail = std::fs::read_to_string(&screen_path).unwrap_or_default();
        let tail: Vec<&str> = tail.lines().rev().take(15).collect::<Vec<_>>().into_iter().rev().collect();
        return Err(PeerError::Run(format!(
            "{} exited with {status} in {}; last lines of {}:\n{}",
            binary.display(),
            dir.display(),
            screen_path.display(),
            tail.join("\n")
        )));
    }
    let p = dir.join(files::PROCESS_TIME);
    stl::write_atomic(&p, |w| writeln!(w, "{seconds} {cpu}"))?;
    Ok(ProcessTime { wall: seconds, cpu })
}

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

/// Parses `process_stat.txt` as `run.sh` writes it next to granula's outputs: a line
/// `start end` (epoch seconds around the `granula impact` process), then `/proc/PID/stat` of
/// the shell that waited for it (its children's CPU time is granula's). A file without the
/// first line gives a NaN wall time.
pub fn parse_process_stat(text: &str) -> Option<ProcessTime> {
    let mut lines = text.lines();
    let first = lines.next()?;
    let times: Vec<f64> = first.split_whitespace().map(|x| x.parse::<f64>()).collect::<Result<_, _>>().unwrap_or_default();
    if times.len() == 2 {
        let cpu = stat_children_cpu_seconds(lines.next()?)?;
        Some(ProcessTime { wall: times[1] - times[0], cpu })
    } else {
        Some(ProcessTime { wall: f64::NAN, cpu: stat_children_cpu_seconds(first)? })
    }
}

fn field<'a>(v: &'a Value, path: &str) -> Option<&'a Value> {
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

/// The impact scene of a granula run, rebuilt with [`crate::impact::scene`] from the options
/// in its `summary.json`, and checked against it (ball count, rod tip, Δt).
pub fn granula_scene(run: &GranulaRun, dir: &Path) -> Result<(Scene, crate::impact::Rod), PeerError> {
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
    let options = crate::impact::ImpactOptions {
        packing,
        dt: Some(run.dt),
        t_end: num("t_end")?,
        velocity: num("velocity")?,
        restitution: num("restitution")?,
        friction: num("friction")?,
        skin: field(s, "skin").and_then(Value::as_f64).or_else(|| field(s, "neighbour_list.skin").and_then(Value::as_f64)),
        damping,
    };
    let (scene, rod) = crate::impact::scene(&options)?;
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

/// Length of the rod to mesh, from the tip: no ball starts beyond the tip, so in free flight
/// none gets further than `travel = v_max t_end` past it; the mesh covers 1.25 × that plus
/// 2 mm (at least the head plus 2 mm), capped at the rod's length. The facets further along
/// could never be touched but would cost LIGGGHTS time every step.
pub fn meshed_length(radius: f64, length: f64, travel: f64) -> f64 {
    (radius + 2e-3).max(1.25 * travel + 2e-3).min(length)
}

/// The deck settings for an impact scene.
pub fn impact_settings(scene: &Scene, rod: &crate::impact::Rod, head_cell: f64, shaft_cell: f64, curvature_deg: Option<f64>) -> DeckSettings {
    let m = &scene.materials[0];
    let (e, mu) = scene.pair_values(0, 0);
    let vmax = scene.particles.iter().map(|p| norm(p.velocity)).fold(0.0, f64::max);
    DeckSettings {
        dt: scene.dt,
        steps: scene.steps(),
        skin: scene.skin,
        youngs_modulus: m.youngs_modulus,
        poisson_ratio: m.poisson_ratio,
        density: m.density,
        restitution: e,
        friction: mu,
        rod: RodGeometry { tip: rod.tip, axis: rod.axis, radius: rod.radius, length: meshed_length(rod.radius, rod.length, vmax * scene.t_end) },
        head_cell,
        shaft_cell,
        curvature_deg,
        thermo_every: 1000,
        travel: vmax * scene.t_end,
        title: format!("impact of {} balls at {vmax} m/s, dt {:e} s, {} steps", scene.particles.len(), scene.dt, scene.steps()),
    }
}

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
    /// The CPU of the machine the comparison ran on ([`crate::cpu::model`]): LIGGGHTS's, unless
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
        cpu: crate::cpu::model(),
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

/// Where a one-ball case aims on the head mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
pub enum Aim {
    /// The centroid of a facet.
    Face,
    /// The midpoint of a facet edge.
    Edge,
    /// A mesh vertex (where about six facets meet).
    Vertex,
}

/// One single-ball impact on the head, both codes against Hertz.
#[derive(Clone, Debug, serde::Serialize)]
pub struct OneBall {
    /// Where it aimed.
    pub aim: Aim,
    /// Polar angle of the aim point from the tip, degrees.
    pub polar_deg: f64,
    /// Undamped Hertz, ball on a rigid sphere of the head's radius (`R* = r R/(r + R)`).
    pub hertz_sphere: HertzCollision,
    /// Undamped Hertz, ball on a flat wall (`R* = r`): what a flat facet and granula's
    /// locally flat analytic head compute.
    pub hertz_flat: HertzCollision,
    /// LIGGGHTS: largest force on the head along the ball's path, N.
    pub liggghts_peak: f64,
    /// LIGGGHTS: steps with a nonzero head force × Δt, s.
    pub liggghts_duration: f64,
    /// granula: largest force on the head along the ball's path, N.
    pub granula_peak: f64,
    /// granula: steps with a nonzero head force × Δt, s.
    pub granula_duration: f64,
    /// The restitution both codes were given.
    pub restitution: f64,
}

/// Settings of the one-ball case.
#[derive(Clone, Debug, PartialEq)]
pub struct OneBallSettings {
    /// Impact speed, m/s.
    pub velocity: f64,
    /// Time step, s.
    pub dt: f64,
    /// Coefficient of restitution (1: undamped, comparable with Hertz).
    pub restitution: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Ball radius, m.
    pub radius: f64,
    /// Polar angle of the aim point from the tip, degrees.
    pub polar_deg: f64,
    /// Head cell size, m.
    pub head_cell: f64,
    /// `curvature`, degrees; None: LIGGGHTS's default.
    pub curvature_deg: Option<f64>,
}

impl Default for OneBallSettings {
    fn default() -> Self {
        OneBallSettings {
            velocity: 160.0,
            dt: 1e-8,
            restitution: 1.0,
            friction: 0.3,
            radius: 1e-3,
            polar_deg: 30.0,
            head_cell: HEAD_CELL,
            curvature_deg: None,
        }
    }
}

/// The benchmark rod with its tip at the origin, axis +z.
pub fn one_ball_rod() -> RodGeometry {
    RodGeometry { tip: [0.0; 3], axis: [0.0, 0.0, 1.0], radius: crate::impact::ROD_RADIUS, length: 3.0 * crate::impact::ROD_RADIUS }
}

/// The aim point on the head mesh for `aim`, near polar angle `polar_deg`: returns the unit
/// direction from the head centre through it.
pub fn aim_direction(mesh: &RodMesh, rod: &RodGeometry, aim: Aim, polar_deg: f64) -> Vec3 {
    let c = rod.head_centre();
    let a = rod.unit_axis();
    let unit = |p: Vec3| {
        let d = sub(p, c);
        scale(d, 1.0 / norm(d))
    };
    let polar = |p: Vec3| (-dot(unit(p), a)).clamp(-1.0, 1.0).acos().to_degrees();
    let centroid = |t: &stl::Triangle| scale(add(add(t[0], t[1]), t[2]), 1.0 / 3.0);
    let best = mesh
        .head
        .iter()
        .min_by(|x, y| (polar(centroid(x)) - polar_deg).abs().total_cmp(&(polar(centroid(y)) - polar_deg).abs()))
        .copied()
        .unwrap_or([rod.tip; 3]);
    match aim {
        Aim::Face => unit(centroid(&best)),
        Aim::Edge => unit(scale(add(best[0], best[1]), 0.5)),
        Aim::Vertex => unit(best[0]),
    }
}

/// Runs the one-ball case for `aim` in `dir`: LIGGGHTS through the same deck writer (one
/// ball, the head mesh) and granula with its analytic rod.
pub fn one_ball(binary: &Path, dir: &Path, s: &OneBallSettings, aim: Aim, run_liggghts: bool) -> Result<OneBall, PeerError> {
    let steel = Material { restitution: s.restitution, friction: s.friction, ..Material::steel() };
    let rod = one_ball_rod();
    let mesh = stl::rod_mesh(&rod, s.head_cell, SHAFT_CELL)?;
    let n = aim_direction(&mesh, &rod, aim, s.polar_deg);
    let c = rod.head_centre();
    let gap = 0.01 * s.radius;
    let position = add(c, scale(n, rod.radius + s.radius + gap));
    let velocity = scale(n, -s.velocity);
    let mass = sphere_mass(s.radius, steel.density);
    let y = effective_youngs_modulus(steel.youngs_modulus, steel.poisson_ratio, steel.youngs_modulus, steel.poisson_ratio);
    let r_sphere = s.radius * rod.radius / (s.radius + rod.radius);
    let hertz_sphere = HertzCollision::new(r_sphere, mass, y, s.velocity);
    let hertz_flat = HertzCollision::new(s.radius, mass, y, s.velocity);
    let t_end = gap / s.velocity + 3.0 * hertz_flat.duration;
    let steps = (t_end / s.dt).ceil() as u64;
    let ball = ParticleSpec { material: 0, radius: s.radius, position, velocity, angular_velocity: [0.0; 3] };
    let d = scale(n, -1.0); // the ball's direction of travel

    // granula.
    let mut scene = Scene::new(s.dt, steps as f64 * s.dt, vec![steel.clone()]);
    scene.damping = DampingMode::Paper;
    scene.skin = 0.1 * s.radius;
    scene.particles.push(ball);
    scene.add_wall("rod", WallKind::Rod { tip: rod.tip, axis: rod.axis, radius: rod.radius, length: rod.length }, 0);
    scene.validate()?;
    let mut world = crate::world::World::new(&scene);
    let (mut g_peak, mut g_steps) = (0.0f64, 0u64);
    for _ in 0..steps {
        world.step();
        let f = dot(world.wall_forces()[granula_kernels::walls::ROD_HEAD as usize], d);
        g_peak = g_peak.max(f);
        if f != 0.0 {
            g_steps += 1;
        }
    }

    // LIGGGHTS.
    let (mut l_peak, mut l_steps) = (f64::NAN, 0u64);
    let case_dir = dir.join(format!("{aim:?}").to_lowercase());
    let settings = DeckSettings {
        dt: s.dt,
        steps,
        skin: 0.1 * s.radius,
        youngs_modulus: steel.youngs_modulus,
        poisson_ratio: steel.poisson_ratio,
        density: steel.density,
        restitution: s.restitution,
        friction: s.friction,
        rod,
        head_cell: s.head_cell,
        shaft_cell: SHAFT_CELL,
        curvature_deg: s.curvature_deg,
        thermo_every: 100,
        travel: s.velocity * t_end,
        title: format!("one ball at {} m/s onto a head {aim:?}, polar angle {:.1} deg", s.velocity, s.polar_deg),
    };
    write_case(&case_dir, std::slice::from_ref(&ball), &settings)?;
    if run_liggghts {
        run(binary, &case_dir)?;
        let forces = read_forces(&case_dir.join(files::FORCES))?;
        l_peak = 0.0;
        for r in &forces {
            let f = dot(r.1, d);
            l_peak = l_peak.max(f);
            if f != 0.0 {
                l_steps += 1;
            }
        }
    }
    Ok(OneBall {
        aim,
        polar_deg: s.polar_deg,
        hertz_sphere,
        hertz_flat,
        liggghts_peak: l_peak,
        liggghts_duration: l_steps as f64 * s.dt,
        granula_peak: g_peak,
        granula_duration: g_steps as f64 * s.dt,
        restitution: s.restitution,
    })
}

/// The one-ball results as a table.
pub fn print_one_ball(results: &[OneBall], s: &OneBallSettings) -> String {
    let mut t = String::new();
    let w = &mut t;
    let _ = writeln!(
        w,
        "one steel ball (r = {} mm) at {} m/s along the head normal at polar angle ~{} deg, dt = {:e} s, e = {}, mu = {}",
        s.radius * 1e3,
        s.velocity,
        s.polar_deg,
        s.dt,
        s.restitution,
        s.friction
    );
    if let Some(r) = results.first() {
        let _ = writeln!(
            w,
            "  Hertz, ball on rigid sphere R = 10 mm (R* = {:.4} mm): peak {:.1} N, duration {:.3} µs",
            1e3 * s.radius * crate::impact::ROD_RADIUS / (s.radius + crate::impact::ROD_RADIUS),
            r.hertz_sphere.peak_force,
            r.hertz_sphere.duration * 1e6
        );
        let _ = writeln!(
            w,
            "  Hertz, ball on a flat wall (R* = r):               peak {:.1} N, duration {:.3} µs",
            r.hertz_flat.peak_force,
            r.hertz_flat.duration * 1e6
        );
    }
    let _ = writeln!(w, "{:<8} {:>14} {:>10} {:>10} {:>14} {:>10} {:>10}", "aim", "LIGGGHTS peak", "/Hertz", "duration", "granula peak", "/Hertz", "duration");
    for r in results {
        let h = r.hertz_sphere;
        let _ = writeln!(
            w,
            "{:<8} {:>12.1} N {:>10.3} {:>7.3} µs {:>12.1} N {:>10.3} {:>7.3} µs",
            format!("{:?}", r.aim).to_lowercase(),
            r.liggghts_peak,
            r.liggghts_peak / h.peak_force,
            r.liggghts_duration * 1e6,
            r.granula_peak,
            r.granula_peak / h.peak_force,
            r.granula_duration * 1e6
        );
    }
    let _ = writeln!(w, "  (ratios against the ball-on-sphere Hertz peak; durations are steps with a nonzero force × dt)");
    t
}

/// `granula liggghts`: the LIGGGHTS side-by-side command (see the README of
/// `benches/peers/liggghts`).
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Output directory of a finished `granula impact` run (summary.json, head_force.csv);
    /// the deck reproduces that run. Not needed with --one-ball.
    #[arg(long)]
    pub granula: Option<PathBuf>,
    /// Directory for the LIGGGHTS case (deck, data, meshes, log, forces, comparison.json).
    #[arg(long, default_value = "out/peers/liggghts")]
    pub work: PathBuf,
    /// The LIGGGHTS executable.
    #[arg(long, default_value = "liggghts")]
    pub liggghts: PathBuf,
    /// Write the deck, data and meshes only; do not run LIGGGHTS.
    #[arg(long)]
    pub deck_only: bool,
    /// Do not run LIGGGHTS; compare with the log and forces already in --work.
    #[arg(long)]
    pub reuse: bool,
    /// The one-ball case instead of the impact: one ball onto a facet, an edge and a vertex
    /// of the head mesh, LIGGGHTS and granula against Hertz.
    #[arg(long)]
    pub one_ball: bool,
    /// Head mesh cell size, m.
    #[arg(long, default_value_t = HEAD_CELL)]
    pub head_cell: f64,
    /// Shaft ring spacing along the axis, m.
    #[arg(long, default_value_t = SHAFT_CELL)]
    pub shaft_cell: f64,
    /// `curvature` of the meshes, degrees (default: LIGGGHTS's own, 0.256°).
    #[arg(long)]
    pub curvature: Option<f64>,
    /// One-ball only: impact speed, m/s.
    #[arg(long, default_value_t = 160.0)]
    pub velocity: f64,
    /// One-ball only: time step, s.
    #[arg(long, default_value_t = 1e-8)]
    pub dt: f64,
    /// One-ball only: restitution (1 = undamped, comparable with Hertz).
    #[arg(long, default_value_t = 1.0)]
    pub restitution: f64,
    /// One-ball only: polar angle of the aim point from the tip, degrees.
    #[arg(long, default_value_t = 30.0)]
    pub polar: f64,
}

/// Runs the `granula liggghts` command; prints the comparison.
pub fn main(args: &Args) -> Result<(), PeerError> {
    if let Some(c) = args.curvature {
        if !(c.is_finite() && c > 0.0 && c < 90.0) {
            return Err(PeerError::Setting(format!("--curvature {c}: must be an angle in (0, 90) degrees")));
        }
    }
    if args.one_ball {
        let s = OneBallSettings {
            velocity: args.velocity,
            dt: args.dt,
            restitution: args.restitution,
            polar_deg: args.polar,
            head_cell: args.head_cell,
            curvature_deg: args.curvature,
            ..OneBallSettings::default()
        };
        if !(s.velocity.is_finite() && s.velocity > 0.0 && s.dt.is_finite() && s.dt > 0.0) {
            return Err(PeerError::Setting("--velocity and --dt must be > 0".into()));
        }
        if !(s.restitution > 0.0 && s.restitution <= 1.0) {
            return Err(PeerError::Setting(format!("--restitution {} must be in (0, 1]", s.restitution)));
        }
        let mut results = Vec::new();
        for aim in [Aim::Face, Aim::Edge, Aim::Vertex] {
            results.push(one_ball(&args.liggghts, &args.work, &s, aim, !args.deck_only)?);
        }
        let table = print_one_ball(&results, &s);
        print!("{table}");
        let p = args.work.join("one_ball.json");
        let v = serde_json::to_string_pretty(&results).map_err(|e| PeerError::Setting(e.to_string()))?;
        stl::write_atomic(&p, |w| writeln!(w, "{v}"))?;
        let p = args.work.join("one_ball.txt");
        stl::write_atomic(&p, |w| w.write_all(table.as_bytes()))?;
        return Ok(());
    }
    let gdir = args.granula.as_deref().ok_or_else(|| PeerError::Setting("--granula DIR (a `granula impact` output) is required".into()))?;
    let g = read_granula(gdir)?;
    let (scene, rod) = granula_scene(&g, gdir)?;
    if !args.reuse {
        let settings = impact_settings(&scene, &rod, args.head_cell, args.shaft_cell, args.curvature);
        let case = write_case(&args.work, &scene.particles, &settings)?;
        println!(
            "LIGGGHTS case in {}: {} balls, head {} facets ({} rings, {} rim points), shaft {} facets, {} steps of {:e} s",
            args.work.display(),
            case.atoms,
            case.mesh.head.len(),
            case.mesh.head_rings,
            case.mesh.rim_points,
            case.mesh.shaft.len(),
            settings.steps,
            settings.dt
        );
        if args.deck_only {
            return Ok(());
        }
        println!("running {} -in {} (serial) ...", args.liggghts.display(), files::DECK);
        let t = run(&args.liggghts, &args.work)?;
        println!("LIGGGHTS finished in {:.1} s ({:.1} s CPU)", t.wall, t.cpu);
    }
    let c = compare(&g, rod.axis, &args.work)?;
    let table = print_comparison(&c);
    print!("{table}");
    let v = serde_json::to_string_pretty(&json!({ "comparison": c, "head_cell": args.head_cell, "curvature_deg": args.curvature }))
        .map_err(|e| PeerError::Setting(e.to_string()))?;
    stl::write_atomic(&args.work.join("comparison.json"), |w| writeln!(w, "{v}"))?;
    stl::write_atomic(&args.work.join("comparison.txt"), |w| w.write_all(table.as_bytes()))?;
    Ok(())
}
