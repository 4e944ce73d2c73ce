//! Resumable jobs (issue 9): what `granula run` and `granula impact` put into a checkpoint
//! beyond the world's state, when they write one, and how they stop.
//!
//! A job's checkpoint ([`crate::checkpoint`], the job section) holds its [`JobKind`], then the
//! scene itself (so the scene file or packing it came from is not needed to resume, and the
//! checkpoint's scene fingerprint is checked against it), the world options that change
//! results (everything but the thread count, which does not), and the bookkeeping of its
//! outputs: the length and hash of every file at the checkpoint's step
//! ([`crate::output::OutputRecord`]), so that a resumed run cuts the CSV files back to that
//! step and appends, and the stability watch's reference energy. `run.rs` and `impact.rs`
//! add what their outputs are made from.
//!
//! A [`Control`] says when to checkpoint (every N steps, counted from step 0, so a resumed
//! run keeps the cadence) and when to stop: at a step asked for, or at the end of the step
//! during which the `interrupt` flag was raised (by the CLI's SIGINT/SIGTERM handler). A
//! stopped job writes its checkpoint, flushes its outputs (whole rows), writes a
//! `summary.json` saying it was interrupted, where, and how to resume ([`Halted`]), and
//! returns; `granula resume CHECKPOINT` continues it bit for bit.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use crate::checkpoint::{Decoder, Encoder};
use crate::kernels::damping::DampingMode;
use crate::kernels::simd::{Variant, Width};
use crate::scene::{Material, OutputSpec, PairOverride, ParticleSpec, Scene, WallKind, WallSpec};
use crate::world::{Kernel, NeighbourMode, Resort, WorldOptions};

/// The checkpoint file of a job, in its output directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

/// Which command wrote a checkpoint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JobKind {
    /// `granula run SCENE`.
    Run,
    /// `granula impact`.
    Impact,
    /// `granula pack`.
    Pack,
}

impl JobKind {
    fn code(self) -> u64 {
        match self {
            JobKind::Run => 1,
            JobKind::Impact => 2,
            JobKind::Pack => 3,
        }
    }

    /// Writes the kind at the start of a job section.
    pub fn encode(self, e: &mut Encoder) {
        e.u64(self.code());
    }

    /// The kind at the start of the job section `d` reads.
    pub fn decode(d: &mut Decoder<'_>) -> Result<JobKind, String> {
        if d.finished() {
            return Err("a bare world's checkpoint (no job section): it was written by the library, read it with granula::checkpoint::read".into());
        }
        match d.u64()? {
            1 => Ok(JobKind::Run),
            2 => Ok(JobKind::Impact),
            3 => Ok(JobKind::Pack),
            k => Err(format!("unknown job kind {k}")),
        }
    }
}

/// The kind of job the checkpoint at `path` belongs to and its scene (the job sections of
/// runs and impacts begin with them; a pack has a scene per phase: `None`), the header and
/// checksum verified.
pub fn peek(path: &Path) -> Result<(JobKind, Option<Scene>), crate::checkpoint::CheckpointError> {
    let bytes = read_file(path)?;
    let opened = crate::checkpoint::open(&bytes, path)?;
    let mut d = Decoder::new(opened.job);
    let kind = JobKind::decode(&mut d).map_err(|problem| invalid(path, problem))?;
    if kind == JobKind::Pack {
        return Ok((kind, None));
    }
    let scene = decode_scene(&mut d).map_err(|problem| invalid(path, problem))?;
    Ok((kind, Some(scene)))
}

/// Reads `kind` at the start of a job section, refusing another kind.
pub fn expect_kind(d: &mut Decoder<'_>, kind: JobKind) -> Result<(), String> {
    let found = JobKind::decode(d)?;
    if found != kind {
        return Err(format!("a checkpoint of a {found:?} job, not of {kind:?}"));
    }
    Ok(())
}

/// The bytes of the checkpoint file at `path`.
pub fn read_file(path: &Path) -> Result<Vec<u8>, crate::checkpoint::CheckpointError> {
    std::fs::read(path).map_err(|source| crate::checkpoint::CheckpointError::Io { path: path.to_path_buf(), source })
}

/// The directory of the checkpoint file `checkpoint`: where its job's outputs are.
pub fn checkpoint_dir(checkpoint: &Path) -> &Path {
    checkpoint.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// The error for a checkpoint at `path` whose job section is unusable.
pub fn invalid(path: &Path, problem: String) -> crate::checkpoint::CheckpointError {
    crate::checkpoint::CheckpointError::Invalid { path: path.to_path_buf(), problem }
}

/// Why a job stopped before its end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Halt {
    /// The interrupt flag was raised (SIGINT or SIGTERM in the CLI).
    Interrupted,
    /// The step asked for ([`Control::stop_at`]) was reached.
    StopAt,
}

/// When a job checkpoints and stops.
#[derive(Clone, Copy, Debug, Default)]
pub struct Control<'a> {
    /// Steps between checkpoints (at every multiple of it); `None`: only when stopping.
    pub checkpoint_every: Option<u64>,
    /// Stop after this step with a checkpoint; `None`: run to the end.
    pub stop_at: Option<u64>,
    /// Stop at the end of the step during which this was set.
    pub interrupt: Option<&'a AtomicBool>,
}

/// What a job does after a step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum After {
    /// Go on.
    Continue,
    /// Write a checkpoint and go on.
    Checkpoint,
    /// Write a checkpoint and stop.
    Halt(Halt),
}

impl Control<'_> {
    /// What to do after step `step` of `steps` (the last step always finishes the job).
    pub fn after(&self, step: u64, steps: u64) -> After {
        if step >= steps {
            After::Continue
        } else if self.interrupt.is_some_and(|f| f.load(Ordering::Relaxed)) {
            After::Halt(Halt::Interrupted)
        } else if self.stop_at.is_some_and(|s| step >= s) {
            After::Halt(Halt::StopAt)
        } else if self.checkpoint_every.is_some_and(|n| step.is_multiple_of(n)) {
            After::Checkpoint
        } else {
            After::Continue
        }
    }
}

/// Steps for a simulated time `t` (s) given on the command line as `flag`: `round(t / dt)`,
/// at least 1; an error naming the flag if `t` is not a finite time > 0.
pub fn steps_for(flag: &str, t: f64, dt: f64) -> Result<u64, String> {
    if !(t.is_finite() && t > 0.0) {
        return Err(format!("{flag} {t}: must be a finite time > 0 s"));
    }
    Ok(((t / dt).round() as u64).max(1))
}

/// A job stopped before its end, with its state in `checkpoint`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{} at step {step} of {steps} (t = {time:.4e} s); the state is saved in {}: continue with `granula resume {}`", match .reason { Halt::Interrupted => "interrupted", Halt::StopAt => "stopped as asked (--stop-at)" }, checkpoint.display(), checkpoint.display())]
pub struct Halted {
    /// Why.
    pub reason: Halt,
    /// The last step taken.
    pub step: u64,
    /// The steps of the whole job.
    pub steps: u64,
    /// Time after that step, s.
    pub time: f64,
    /// The checkpoint written.
    pub checkpoint: PathBuf,
}

impl Halted {
    /// `summary.json` of the stopped job: says it did not finish, where it stopped and how
    /// to continue.
    pub fn summary(&self) -> serde_json::Value {
        serde_json::json!({
            "granula_version": env!("CARGO_PKG_VERSION"),
            "status": "interrupted",
            "reason": match self.reason { Halt::Interrupted => "signal", Halt::StopAt => "stop-at" },
            "step": self.step,
            "steps": self.steps,
            "time": self.time,
            "checkpoint": self.checkpoint,
            "resume": format!("granula resume {}", self.checkpoint.display()),
        })
    }
}

/// Writes the world options that change results (not the thread count).
pub fn encode_options(e: &mut Encoder, o: &WorldOptions) {
    e.bool(o.neighbours == NeighbourMode::Reference);
    match o.resort {
        Resort::Never => e.option_f64(None),
        Resort::AfterCells(c) => e.option_f64(Some(c)),
    }
    e.bool(o.kernel == Kernel::Reference);
    e.bool(o.skip_skin_check);
    e.bool(o.horizons);
    e.bool(o.energy_ledger);
    e.bool(o.lanes == Width::X8);
    e.bool(o.variant.is_some());
    let v = o.variant.unwrap_or(Variant::GENERAL);
    [v.friction, v.damping, v.single_material].into_iter().for_each(|b| e.bool(b));
}

/// Reads what [`encode_options`] wrote, with `threads` worker threads.
pub fn decode_options(d: &mut Decoder<'_>, threads: usize) -> Result<WorldOptions, String> {
    let neighbours = if d.bool()? { NeighbourMode::Reference } else { NeighbourMode::Verlet };
    let resort = d.option_f64()?.map_or(Resort::Never, Resort::AfterCells);
    let kernel = if d.bool()? { Kernel::Reference } else { Kernel::Simd };
    let (skip_skin_check, horizons, energy_ledger) = (d.bool()?, d.bool()?, d.bool()?);
    let lanes = if d.bool()? { Width::X8 } else { Width::X4 };
    let has_variant = d.bool()?;
    let variant = Variant { friction: d.bool()?, damping: d.bool()?, single_material: d.bool()? };
    Ok(WorldOptions { neighbours, resort, kernel, skip_skin_check, horizons, energy_ledger, threads, lanes, variant: has_variant.then_some(variant) })
}

fn vec3(e: &mut Encoder, v: &[f64; 3]) {
    v.iter().for_each(|&x| e.f64(x));
}

fn read_vec3(d: &mut Decoder<'_>) -> Result<[f64; 3], String> {
    Ok([d.f64()?, d.f64()?, d.f64()?])
}

/// Writes the scene by value; a scene with a custom wall (a library user's shape, which has
/// no stored form) cannot be.
pub fn encode_scene(e: &mut Encoder, s: &Scene) -> Result<(), String> {
    e.f64(s.dt);
    e.f64(s.t_end);
    vec3(e, &s.gravity);
    e.f64(s.skin);
    e.bool(s.bounds.is_some());
    let [lo, hi] = s.bounds.unwrap_or([[0.0; 3]; 2]);
    vec3(e, &lo);
    vec3(e, &hi);
    e.bool(s.damping == DampingMode::Exact);
    e.u64(s.materials.len() as u64);
    for m in &s.materials {
        e.str(&m.name);
        [m.youngs_modulus, m.poisson_ratio, m.density, m.restitution, m.friction].into_iter().for_each(|x| e.f64(x));
    }
    e.u64(s.pairs.len() as u64);
    for p in &s.pairs {
        e.u64(p.materials[0] as u64);
        e.u64(p.materials[1] as u64);
        e.f64(p.restitution);
        e.f64(p.friction);
    }
    e.u64(s.particles.len() as u64);
    for p in &s.particles {
        e.u64(p.material as u64);
        e.f64(p.radius);
        [&p.position, &p.velocity, &p.angular_velocity].into_iter().for_each(|v| vec3(e, v));
    }
    e.u64(s.walls.len() as u64);
    for w in &s.walls {
        e.str(&w.name);
        e.u64(w.material as u64);
        match &w.kind {
            WallKind::Plane { point, normal } => {
                e.u64(0);
                vec3(e, point);
                vec3(e, normal);
            }
            WallKind::Cylinder { point, axis, radius, inside, length } => {
                e.u64(1);
                vec3(e, point);
                vec3(e, axis);
                e.f64(*radius);
                e.bool(*inside);
                e.f64(*length);
            }
            WallKind::Sphere { centre, radius, inside } => {
                e.u64(2);
                vec3(e, centre);
                e.f64(*radius);
                e.bool(*inside);
            }
            WallKind::Rod { tip, axis, radius, length } => {
                e.u64(3);
                vec3(e, tip);
                vec3(e, axis);
                e.f64(*radius);
                e.f64(*length);
            }
            WallKind::Custom(_) => return Err(format!("wall `{}` is a custom shape, which a checkpoint cannot hold", w.name)),
        }
    }
    e.str(&s.output.dir.to_string_lossy());
    e.u64(s.output.wall_every);
    e.u64(s.output.state_every);
    e.u64(s.output.vtk_every);
    e.u64(s.output.contacts_every);
    Ok(())
}

/// Reads what [`encode_scene`] wrote and validates it.
pub fn decode_scene(d: &mut Decoder<'_>) -> Result<Scene, String> {
    let (dt, t_end, gravity, skin) = (d.f64()?, d.f64()?, read_vec3(d)?, d.f64()?);
    let has_bounds = d.bool()?;
    let bounds = [read_vec3(d)?, read_vec3(d)?];
    let damping = if d.bool()? { DampingMode::Exact } else { DampingMode::Paper };
    let materials = (0..d.count(8)?)
        .map(|_| {
            let name = d.str()?;
            let [youngs_modulus, poisson_ratio, density, restitution, friction] = [d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?];
            Ok(Material { name, youngs_modulus, poisson_ratio, density, restitution, friction })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let pairs = (0..d.count(32)?)
        .map(|_| Ok(PairOverride { materials: [d.u64()? as usize, d.u64()? as usize], restitution: d.f64()?, friction: d.f64()? }))
        .collect::<Result<Vec<_>, String>>()?;
    let particles = (0..d.count(88)?)
        .map(|_| {
            Ok(ParticleSpec { material: d.u64()? as usize, radius: d.f64()?, position: read_vec3(d)?, velocity: read_vec3(d)?, angular_velocity: read_vec3(d)? })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let walls = (0..d.count(24)?)
        .map(|_| {
            let name = d.str()?;
            let material = d.u64()? as usize;
            let kind = match d.u64()? {
                0 => WallKind::Plane { point: read_vec3(d)?, normal: read_vec3(d)? },
                1 => WallKind::Cylinder { point: read_vec3(d)?, axis: read_vec3(d)?, radius: d.f64()?, inside: d.bool()?, length: d.f64()? },
                2 => WallKind::Sphere { centre: read_vec3(d)?, radius: d.f64()?, inside: d.bool()? },
                3 => WallKind::Rod { tip: read_vec3(d)?, axis: read_vec3(d)?, radius: d.f64()?, length: d.f64()? },
                k => return Err(format!("wall `{name}` has an unknown kind {k}")),
            };
            Ok(WallSpec { name, kind, material })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let output = OutputSpec { dir: PathBuf::from(d.str()?), wall_every: d.u64()?, state_every: d.u64()?, vtk_every: d.u64()?, contacts_every: d.u64()? };
    let scene = Scene { dt, t_end, gravity, skin, bounds: has_bounds.then_some(bounds), damping, materials, pairs, particles, walls, output };
    scene.validate().map_err(|e| format!("the scene it holds is not valid: {e}"))?;
    Ok(scene)
}

/// Writes output records.
pub fn encode_records(e: &mut Encoder, records: &[crate::output::OutputRecord]) {
    e.u64(records.len() as u64);
    for r in records {
        e.str(&r.name);
        e.u64(r.length);
        e.u64(r.hash);
    }
}

/// Reads what [`encode_records`] wrote; a name that is not a plain file name is refused
/// (a resumed run writes only inside its output directory).
pub fn decode_records(d: &mut Decoder<'_>) -> Result<Vec<crate::output::OutputRecord>, String> {
    (0..d.count(24)?)
        .map(|_| {
            let name = d.str()?;
            if Path::new(&name).file_name().map(|n| n.to_string_lossy() == name.as_str()) != Some(true) {
                return Err(format!("output record `{name}` is not a file name"));
            }
            Ok(crate::output::OutputRecord { name, length: d.u64()?, hash: d.u64()? })
        })
        .collect()
}
