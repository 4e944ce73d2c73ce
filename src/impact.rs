//! The bundled impact benchmark (docs/model.md, "The benchmark scene"; the paper, section 2):
//! a packing of steel balls thrown at 160 m/s onto a fixed rod with a hemispherical head,
//! the axial force on the head recorded every step.
//!
//! The frame is the rod's: the rod is fixed with its tip at the packing's free surface and
//! its axis pointing from the tip into the rod; every ball starts with `velocity` along the
//! axis, toward the rod. Gravity is left out (docs/model.md: negligible over 200 µs; the packing
//! was formed under gravity).

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::checkpoint::{Decoder, Encoder};
use crate::job::{After, Control};
use crate::kernels::damping::DampingMode;
use crate::scales::Scales;
use crate::scene::{Material, ParticleSpec, Scene, SceneError, WallKind};

/// Rod diameter and head diameter, m (docs/model.md, "The benchmark scene").
pub const ROD_RADIUS: f64 = 0.01;
/// Rod length behind the tip, m: longer than the packing is deep, so no ball reaches its end.
pub const ROD_LENGTH: f64 = 0.1;

/// What the benchmark runs; every field has the paper's value by default.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpactOptions {
    /// Packing CSV (`x,y,z,radius`), m.
    pub packing: PathBuf,
    /// Time step, s; `None`: the recommended step of the scene's scales.
    pub dt: Option<f64>,
    /// Simulated time, s.
    pub t_end: f64,
    /// Speed of every ball toward the rod, m/s.
    pub velocity: f64,
    /// Coefficient of restitution of ball–ball and ball–rod contacts.
    pub restitution: f64,
    /// Friction coefficient of ball–ball and ball–rod contacts.
    pub friction: f64,
    /// Verlet skin, m; `None`: [`default_skin`].
    pub skin: Option<f64>,
    /// Damping model: the paper's (LIGGGHTS's β formula, as the paper's runs used) by default.
    pub damping: DampingMode,
}

impl Default for ImpactOptions {
    fn default() -> Self {
        ImpactOptions {
            packing: PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/packing_400g.csv")),
            dt: None,
            t_end: 200e-6,
            velocity: 160.0,
            restitution: 0.9,
            friction: 0.3,
            skin: None,
            damping: DampingMode::Paper,
        }
    }
}

/// The rod of an impact scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rod {
    /// Tip of the hemispherical head, m.
    pub tip: [f64; 3],
    /// Unit axis from the tip into the rod (the balls move along it).
    pub axis: [f64; 3],
    /// Radius of shaft and head, m.
    pub radius: f64,
    /// Length from the tip to the far end, m.
    pub length: f64,
}

/// Why an impact scene could not be built.
#[derive(Debug, Error)]
pub enum ImpactError {
    /// The packing or a derived parameter is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] crate::output::OutputError),
    /// A plot could not be made.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// A ParaView file could not be written.
    #[error(transparent)]
    Vtk(#[from] crate::vtk::VtkError),
    /// A slice picture could not be made.
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
    /// A checkpoint could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] crate::checkpoint::CheckpointError),
    /// The outputs of a checkpoint could not be restored for a resumed run.
    #[error(transparent)]
    Restore(#[from] crate::output::RestoreError),
    /// The run stopped before its end as its [`Control`] asked, with its checkpoint written.
    #[error(transparent)]
    Halted(crate::job::Halted),
    /// The stability watch stopped the run; the state at the last passed check is in
    /// `last_good` (`state_last_good.csv` in the output directory), no `summary.json` is written.
    #[error("{instability}; the state at step {last_good_step}, the last that passed the watch, is in {}", last_good.display())]
    Unstable {
        /// What was violated.
        instability: Box<crate::watch::Instability>,
        /// Step of the state written to `last_good`.
        last_good_step: u64,
        /// The file.
        last_good: PathBuf,
    },
    /// The stability watch stopped a run whose state is not written (a sweep).
    #[error(transparent)]
    Stopped(Box<crate::watch::Instability>),
    /// An option is out of range.
    #[error("impact option `{field}`: {message}")]
    Option {
        /// The option, as its CLI flag name.
        field: &'static str,
        /// What is wrong and the accepted range.
        message: String,
    },
}

/// Default skin for the impact: half the largest radius, five times the default of other
/// scenes. With the contact horizons a listed candidate that does not touch costs one test
/// per step, so a wider skin trades few such tests for many fewer rebuilds; measured with
/// `granula impact --threads 1 --skin S` from 0.1 R to 1.0 R, 0.5 R was the fastest
/// (docs/performance.md, "Skin"). The trajectory does not depend on the skin (only the
/// Morton re-sort times do).
pub fn default_skin(max_radius: f64) -> f64 {
    0.5 * max_radius
}

/// Builds the impact scene from the packing: the rod on the container axis (`x = y = 0`,
/// axis `+z`) with its tip at the highest ball top under the head, every ball moving at
/// `velocity` along `+z`.
pub fn scene(options: &ImpactOptions) -> Result<(Scene, Rod), ImpactError> {
    let check = |field: &'static str, ok: bool, message: &str| {
        if ok {
            Ok(())
        } else {
            Err(ImpactError::Option { field, message: message.to_string() })
        }
    };
    check("velocity", options.velocity.is_finite() && options.velocity > 0.0, "must be a finite speed > 0 m/s")?;
    check("t-end", options.t_end.is_finite() && options.t_end > 0.0, "must be a finite time > 0 s")?;
    if let Some(dt) = options.dt {
        check("dt", dt.is_finite() && dt > 0.0, "must be a finite time step > 0 s")?;
    }
    if let Some(s) = options.skin {
        check("skin", s.is_finite() && s >= 0.0, "must be a finite length ≥ 0 m")?;
    }
    let steel = Material { restitution: options.restitution, friction: options.friction, ..Material::steel() };
    let mut particles: Vec<ParticleSpec> = Vec::new();
    crate::scene::packing::read_csv(&options.packing, 0, 0, [0.0, 0.0, options.velocity], &mut particles)?;
    // The head just touching the packing: the tip as high as the first ball the head would
    // meet. A ball of radius r at distance ρ < R + r from the axis touches the head's sphere
    // (centre R above the tip) when its centre is √((R + r)² − ρ²) − R below the tip.
    let reach = |p: &ParticleSpec| {
        let rho = p.position[0].hypot(p.position[1]);
        let sum = ROD_RADIUS + p.radius;
        (rho < sum).then(|| p.position[2] + (sum * sum - rho * rho).sqrt() - ROD_RADIUS)
    };
    let top = particles.iter().filter_map(reach).fold(f64::NEG_INFINITY, f64::max);
    if !top.is_finite() {
        return Err(ImpactError::Option { field: "packing", message: "no ball lies under the rod's head (within its radius of the axis x = y = 0)".into() });
    }
    let r_max = particles.iter().map(|p| p.radius).fold(0.0, f64::max);
    let rod = Rod { tip: [0.0, 0.0, top], axis: [0.0, 0.0, 1.0], radius: ROD_RADIUS, length: ROD_LENGTH };
    let mut s = Scene::new(1.0, options.t_end, vec![steel]);
    s.damping = options.damping;
    s.skin = options.skin.unwrap_or(default_skin(r_max));
    s.particles = particles;
    s.add_wall("rod", WallKind::Rod { tip: rod.tip, axis: rod.axis, radius: rod.radius, length: rod.length }, 0);
    s.dt = match options.dt {
        Some(dt) => dt,
        None => Scales::of(&s).recommended_dt,
    };
    s.output.dir = PathBuf::from("out/impact");
    s.validate()?;
    Ok((s, rod))
}

/// The packing the benchmark uses when none is given.
pub fn default_packing() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/packing_400g.csv"))
}

/// What [`run`] measured (also written to `summary.json`).
#[derive(Clone, Debug)]
pub struct ImpactSummary {
    /// Particles in the packing.
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Time of the first step with a force on the head, s (from the start).
    pub first_contact_time: Option<f64>,
    /// Wall-clock seconds of the time loop, without the observers (snapshots, progress).
    pub wall_seconds: f64,
    /// Wall-clock seconds of building the world (list, initial forces).
    pub setup_seconds: f64,
    /// Particle-steps per second of the time loop.
    pub particle_steps_per_second: f64,
    /// Whether the contact stage read the spheres as one size ([`crate::World::uniform_spheres`]).
    pub uniform_spheres: bool,
    /// Phase timers of the world.
    pub phases: crate::world::PhaseSeconds,
    /// Neighbour-list counters.
    pub list: crate::world::ListStats,
    /// Axial force on the head every step, `(time from the start, s; force, N)`.
    pub head_force: Vec<(f64, f64)>,
    /// Axial force on the shaft every step, N.
    pub shaft_force: Vec<f64>,
}

/// What looks at the world during an impact run: at the steps it says are due, it gets the
/// whole world (read-only). Between those steps the run takes its steps in a row
/// ([`crate::world::World::steps_while`]), where the world is not whole.
pub trait Observer {
    /// Whether it wants the world after the step that ended at `time` (s), the time step
    /// being `dt` (s).
    fn due(&self, time: f64, dt: f64) -> bool;
    /// Looks at the world after a step it said was due.
    fn observe(&mut self, world: &crate::world::World);
}

/// An observer that never looks (a run that only needs its summary).
#[derive(Clone, Copy, Debug, Default)]
pub struct Unobserved;

impl Observer for Unobserved {
    fn due(&self, _time: f64, _dt: f64) -> bool {
        false
    }

    fn observe(&mut self, _world: &crate::world::World) {}
}

/// Runs the impact scene to its end with `options`, calling `progress(step, steps)` after
/// every step and `observe` after every step it says is due. The axial force on a part is
/// the force the balls exert on it projected on the rod axis. The stability watch
/// ([`crate::watch::Guardian`]) checks the world every [`crate::watch::WATCH_EVERY`] steps and
/// at the end (its time is part of `wall_seconds`; the observers' is not).
pub fn run(
    scene: &Scene,
    rod: &Rod,
    options: crate::world::WorldOptions,
    progress: &mut dyn FnMut(u64, u64),
    observe: &mut dyn Observer,
) -> Result<ImpactSummary, Box<crate::watch::Stopped>> {
    let mut run = ImpactRun::new(scene, *rod, options);
    while run.advance(&Control::default(), progress, observe)? != Event::Finished {}
    Ok(run.summary())
}

/// Where [`ImpactRun::advance`] stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// After the last step.
    Finished,
    /// At a step where the control asks for a checkpoint; call `advance` again to go on.
    Checkpoint,
    /// At a step where the control asks to stop.
    Halt(crate::job::Halt),
}

/// An impact run in progress: the world and the head and shaft forces so far.
pub struct ImpactRun<'a> {
    scene: &'a Scene,
    rod: Rod,
    world: crate::world::World,
    head_force: Vec<(f64, f64)>,
    shaft_force: Vec<f64>,
    first_contact_time: Option<f64>,
    guardian: crate::watch::Guardian,
    setup_seconds: f64,
    /// Time-loop seconds so far, without the observers.
    wall_seconds: f64,
}

impl<'a> ImpactRun<'a> {
    /// The run of `scene` on `rod` with `options`, at step 0.
    pub fn new(scene: &'a Scene, rod: Rod, options: crate::world::WorldOptions) -> Self {
        let setup = std::time::Instant::now();
        let world = crate::world::World::with_options(scene, options);
        let setup_seconds = setup.elapsed().as_secs_f64();
        let steps = scene.steps() as usize;
        let guardian = crate::watch::Guardian::new(&world, scene);
        ImpactRun { scene, rod, world, head_force: Vec::with_capacity(steps), shaft_force: Vec::with_capacity(steps), first_contact_time: None, guardian, setup_seconds, wall_seconds: 0.0 }
    }

    /// The world.
    pub fn world(&self) -> &crate::world::World {
        &self.world
    }

    /// Steps until the end or until `control` asks for a checkpoint or a stop, calling
    /// `progress(step, steps)` after every step and `observe.observe(&world)` after every step
    /// it says is due. The steps between the ones where the world must be whole (the watch's,
    /// the observer's, the control's and the last) are taken in a row by
    /// [`crate::world::World::steps_while`], which records the head and shaft forces of each.
    pub fn advance(&mut self, control: &Control<'_>, progress: &mut dyn FnMut(u64, u64), observe: &mut dyn Observer) -> Result<Event, Box<crate::watch::Stopped>> {
        let steps = self.scene.steps();
        let axis = self.rod.axis;
        let axial = |f: &[f64; 3]| f[0] * axis[0] + f[1] * axis[1] + f[2] * axis[2];
        let mut observer_seconds = 0.0;
        let start = std::time::Instant::now();
        let dt = self.world.dt();
        while self.world.steps() < steps {
            let (head_force, shaft_force, first_contact) = (&mut self.head_force, &mut self.shaft_force, &mut self.first_contact_time);
            let mut after = After::Continue;
            let observer = &*observe;
            self.world.steps_while(steps - self.world.steps(), |s| {
                let (head, shaft) = (axial(&s.wall_forces[granula_kernels::walls::ROD_HEAD as usize]), axial(&s.wall_forces[granula_kernels::walls::ROD_SHAFT as usize]));
                if first_contact.is_none() && head != 0.0 {
                    *first_contact = Some(s.time);
                }
                head_force.push((s.time, head));
                shaft_force.push(shaft);
                let watch = std::time::Instant::now();
                progress(s.step, steps);
                observer_seconds += watch.elapsed().as_secs_f64();
                after = control.after(s.step, steps);
                let whole = s.step.is_multiple_of(crate::watch::WATCH_EVERY) || observer.due(s.time, dt) || !matches!(after, After::Continue);
                if whole { ControlFlow::Break(()) } else { ControlFlow::Continue(()) }
            });
            let world = &self.world;
            if world.steps() == steps { self.guardian.finish(world) } else { self.guardian.after_step(world) }?;
            let watch = std::time::Instant::now();
            if observe.due(world.time(), dt) {
                observe.observe(world);
            }
            observer_seconds += watch.elapsed().as_secs_f64();
            match after {
                After::Continue => {}
                After::Checkpoint => {
                    self.wall_seconds += start.elapsed().as_secs_f64() - observer_seconds;
                    return Ok(Event::Checkpoint);
                }
                After::Halt(reason) => {
                    self.wall_seconds += start.elapsed().as_secs_f64() - observer_seconds;
                    return Ok(Event::Halt(reason));
                }
            }
        }
        self.wall_seconds += start.elapsed().as_secs_f64() - observer_seconds;
        Ok(Event::Finished)
    }

    /// What the run measured so far.
    pub fn summary(&self) -> ImpactSummary {
        let world = &self.world;
        let steps = world.steps();
        ImpactSummary {
            particles: world.particles.len(),
            steps,
            dt: self.scene.dt,
            first_contact_time: self.first_contact_time,
            wall_seconds: self.wall_seconds,
            setup_seconds: self.setup_seconds,
            particle_steps_per_second: world.particles.len() as f64 * steps as f64 / self.wall_seconds.max(1e-12),
            uniform_spheres: world.uniform_spheres(),
            phases: world.phase_seconds(),
            list: world.list_stats(),
            head_force: self.head_force.clone(),
            shaft_force: self.shaft_force.clone(),
        }
    }

    /// Writes what the run holds beside its world, for a checkpoint.
    fn encode(&self, e: &mut Encoder) {
        e.u64(self.head_force.len() as u64);
        for &(t, f) in &self.head_force {
            e.f64(t);
            e.f64(f);
        }
        e.f64s(&self.shaft_force);
        e.option_f64(self.first_contact_time);
        e.f64(self.guardian.initial_energy());
        e.f64(self.setup_seconds);
        e.f64(self.wall_seconds);
    }

    /// The run of `scene` on `rod` in the state `world` read from a checkpoint, with the rest
    /// of its state read from `d` (what [`ImpactRun::encode`] wrote).
    fn decode(scene: &'a Scene, rod: Rod, world: crate::world::World, d: &mut Decoder<'_>) -> Result<Self, String> {
        let head_force = (0..d.count(16)?).map(|_| Ok((d.f64()?, d.f64()?))).collect::<Result<Vec<_>, String>>()?;
        let shaft_force = d.f64s()?;
        let first_contact_time = d.option_f64()?;
        let watch = crate::watch::Watch::with_initial_energy(scene, d.f64()?);
        let (setup_seconds, wall_seconds) = (d.f64()?, d.f64()?);
        if head_force.len() as u64 != world.steps() || shaft_force.len() != head_force.len() {
            return Err(format!("{} head-force rows and {} shaft-force rows for a world at step {}", head_force.len(), shaft_force.len(), world.steps()));
        }
        let guardian = crate::watch::Guardian::with_watch(&world, watch);
        Ok(ImpactRun { scene, rod, world, head_force, shaft_force, first_contact_time, guardian, setup_seconds, wall_seconds })
    }
}

/// The per-step head force relative to the first contact: `(µs since the step before the
/// first contact, N)`; every step without a first contact.
pub fn head_curve(summary: &ImpactSummary) -> Vec<(f64, f64)> {
    let t0 = summary.first_contact_time.unwrap_or(summary.dt) - summary.dt;
    summary.head_force.iter().filter(|(t, _)| *t >= t0 - 0.5 * summary.dt).map(|&(t, f)| ((t - t0) * 1e6, f)).collect()
}

/// Writes `head_force.csv` (`time_us,head_force_N,shaft_force_N` every step, time from the
/// step before the first contact) and `head_force_avg100.csv` (means of blocks of 100 steps,
/// [`crate::force_curve::block_average`]) into `out`; returns the curve.
pub fn write_force_csvs(out: &Path, summary: &ImpactSummary) -> Result<Vec<(f64, f64)>, crate::output::OutputError> {
    use crate::output::Csv;
    let curve = head_curve(summary);
    let skipped = summary.head_force.len() - curve.len();
    let mut per_step = Csv::create(out.join("head_force.csv"), "time_us,head_force_N,shaft_force_N")?;
    for (k, &(t, f)) in curve.iter().enumerate() {
        per_step.row(&[t, f, summary.shaft_force[skipped + k]])?;
    }
    per_step.finish()?;
    let mut averaged = Csv::create(out.join("head_force_avg100.csv"), "time_us,head_force_N")?;
    for (t, f) in crate::force_curve::block_average(&curve, crate::force_curve::AVERAGE_BLOCK) {
        averaged.row(&[t, f])?;
    }
    averaged.finish()?;
    Ok(curve)
}

/// Snapshot times of the benchmark, s: the paper's Figures 4 and 5 (35, 45, 100, 200 µs).
pub const SNAPSHOT_TIMES: [f64; 4] = [35e-6, 45e-6, 100e-6, 200e-6];

/// Writes, when the run passes each time of `times` (s), `snapshot_NNNNNNN.vtp` (particles
/// for ParaView) and `slice_NNNNNNN.png` (the mid-plane `y = 0` through the rod axis,
/// coloured by speed, 0 to 1.25 × the impact speed) into `out`, and records them for
/// `particles.pvd`.
pub struct Snapshots<'a> {
    out: &'a Path,
    rod: Rod,
    speed_max: f64,
    times: Vec<f64>,
    next: usize,
    written: Vec<(f64, String)>,
    /// The files written, for a checkpoint.
    records: Vec<crate::output::OutputRecord>,
    error: Option<ImpactError>,
}

impl Observer for Snapshots<'_> {
    /// A snapshot is due at the first step at or after each of its times, within half a step.
    fn due(&self, time: f64, dt: f64) -> bool {
        self.error.is_none() && self.next < self.times.len() && time >= self.times[self.next] - 0.5 * dt
    }

    /// Writes the snapshots that are due at the world's time.
    fn observe(&mut self, world: &crate::world::World) {
        while self.due(world.time(), world.dt()) {
            if let Err(e) = self.write(world) {
                self.error = Some(e);
            }
            self.next += 1;
        }
    }
}

impl<'a> Snapshots<'a> {
    /// Snapshots at `times` (sorted, s) of an impact at `speed` m/s on `rod`.
    pub fn new(out: &'a Path, rod: Rod, speed: f64, mut times: Vec<f64>) -> Self {
        times.sort_by(f64::total_cmp);
        Snapshots { out, rod, speed_max: 1.25 * speed, times, next: 0, written: Vec::new(), records: Vec::new(), error: None }
    }

    /// Writes the snapshots' progress, for a checkpoint.
    fn encode(&self, e: &mut Encoder) {
        e.f64s(&self.times);
        e.u64(self.next as u64);
        e.u64(self.written.len() as u64);
        for (t, name) in &self.written {
            e.f64(*t);
            e.str(name);
        }
        crate::job::encode_records(e, &self.records);
    }

    /// The snapshots into `out` of a run on `rod` at `speed` m/s, in the progress `d` holds
    /// (what [`Snapshots::encode`] wrote).
    fn decode(out: &'a Path, rod: Rod, speed: f64, d: &mut Decoder<'_>) -> Result<Self, String> {
        let times = d.f64s()?;
        let next = d.u64()? as usize;
        let written = (0..d.count(16)?).map(|_| Ok((d.f64()?, d.str()?))).collect::<Result<Vec<_>, String>>()?;
        let records = crate::job::decode_records(d)?;
        if next > times.len() || written.len() > next {
            return Err(format!("{next} snapshots due of {} times, {} written", times.len(), written.len()));
        }
        Ok(Snapshots { out, rod, speed_max: 1.25 * speed, times, next, written, records, error: None })
    }

    fn write(&mut self, world: &crate::world::World) -> Result<(), ImpactError> {
        let step = world.steps();
        let name = format!("snapshot_{step:07}.vtp");
        let columns = crate::vtk::ParticleColumns::from_particles(&world.particles);
        crate::vtk::write_particles(&self.out.join(&name), &columns, crate::vtk::Encoding::Base64)?;
        let r = self.rod;
        let plane = crate::render::SlicePlane { point: r.tip, normal: [0.0, -1.0, 0.0], up: [0.0, 0.0, 1.0] };
        let outline = crate::render::RodOutline { tip: r.tip, axis: r.axis, radius: r.radius, length: r.length };
        let options = crate::render::SliceOptions { speed_max: Some(self.speed_max), ..Default::default() };
        let slice = format!("slice_{step:07}.png");
        crate::render::slice_png(&self.out.join(&slice), &columns, &plane, Some(&outline), world.time() * 1e6, &options)?;
        self.records.push(crate::output::OutputRecord::of_file(self.out, &name)?);
        self.records.push(crate::output::OutputRecord::of_file(self.out, &slice)?);
        self.written.push((world.time(), name));
        Ok(())
    }

    /// Writes `particles.pvd` listing the snapshots and `rod.vtp` (the rod's surface), and
    /// returns the first error met while writing snapshots, if any.
    pub fn finish(self) -> Result<Vec<(f64, String)>, ImpactError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let entries: Vec<(f64, &str)> = self.written.iter().map(|(t, n)| (*t, n.as_str())).collect();
        if !entries.is_empty() {
            crate::vtk::write_collection(&self.out.join("particles.pvd"), &entries)?;
        }
        let r = self.rod;
        crate::vtk::write_rod(&self.out.join("rod.vtp"), r.tip, r.axis, r.radius, r.length, 96)?;
        Ok(self.written)
    }
}

/// Runs the whole benchmark into `out`: the scene of `options`, the run with `world`
/// options, `head_force.csv`, `head_force_avg100.csv`, `head_force.png`/`.svg`, the
/// snapshots at `snapshot_times` (s) and `summary.json` (written last: a directory with a
/// `summary.json` holds a finished run). Returns the summary.
pub fn benchmark(
    options: &ImpactOptions,
    out: &Path,
    world: crate::world::WorldOptions,
    snapshot_times: &[f64],
    progress: &mut dyn FnMut(u64, u64),
) -> Result<serde_json::Value, ImpactError> {
    benchmark_with(options, out, world, snapshot_times, &Control::default(), progress)
}

/// [`benchmark`] with checkpoints and stops as `control` says ([`crate::internals::job`]): the
/// checkpoint is `out/checkpoint.bin`; a stopped run returns [`ImpactError::Halted`] after
/// writing it, the force CSV files up to its step and a `summary.json` saying where it stopped.
pub fn benchmark_with(
    options: &ImpactOptions,
    out: &Path,
    world: crate::world::WorldOptions,
    snapshot_times: &[f64],
    control: &Control<'_>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<serde_json::Value, ImpactError> {
    let (scene, rod) = scene(options)?;
    prepare(out)?;
    let snapshots = Snapshots::new(out, rod, options.velocity, snapshot_times.to_vec());
    let run = ImpactRun::new(&scene, rod, world);
    let job = BenchmarkJob { options, world, snapshots, run };
    job.advance(out, control, progress)
}

/// Continues the `granula impact` job of the checkpoint at `checkpoint` into `out` (default:
/// the checkpoint's directory) with `threads` worker threads, bit for bit as the uninterrupted
/// run ([`crate::run::resume`] explains the outputs' restoration). `control.checkpoint_every`
/// defaults to the interrupted run's.
pub fn resume(checkpoint: &Path, out: Option<&Path>, threads: usize, control: &Control<'_>, progress: &mut dyn FnMut(u64, u64)) -> Result<serde_json::Value, ImpactError> {
    use crate::job::JobKind;
    let bytes = crate::job::read_file(checkpoint)?;
    let opened = crate::checkpoint::open(&bytes, checkpoint)?;
    let bad = |problem: String| ImpactError::from(crate::job::invalid(checkpoint, problem));
    let mut d = Decoder::new(opened.job);
    crate::job::expect_kind(&mut d, JobKind::Impact).map_err(bad)?;
    let scene = crate::job::decode_scene(&mut d).map_err(bad)?;
    let options = decode_options(&mut d).map_err(bad)?;
    let rod = match scene.walls.as_slice() {
        [crate::scene::WallSpec { kind: WallKind::Rod { tip, axis, radius, length }, .. }] => Rod { tip: *tip, axis: *axis, radius: *radius, length: *length },
        _ => return Err(bad("the impact's scene does not hold exactly one rod".into())),
    };
    let world_options = crate::job::decode_options(&mut d, threads).map_err(bad)?;
    let every = d.option_u64().map_err(bad)?;
    let from = crate::job::checkpoint_dir(checkpoint);
    let out = out.unwrap_or(from);
    let snapshots = Snapshots::decode(out, rod, options.velocity, &mut d).map_err(bad)?;
    let world = opened.world(&scene, world_options)?;
    let run = ImpactRun::decode(&scene, rod, world, &mut d).map_err(bad)?;
    if !d.finished() {
        return Err(bad("bytes left after the impact's job section".into()));
    }
    crate::output::restore(&snapshots.records, from, out)?;
    prepare(out)?;
    let control = Control { checkpoint_every: control.checkpoint_every.or(every), ..*control };
    let job = BenchmarkJob { options: &options, world: world_options, snapshots, run };
    job.advance(out, &control, progress)
}

/// Creates `out` and removes a `summary.json` of an earlier run from it.
fn prepare(out: &Path) -> Result<(), ImpactError> {
    use crate::output::AtPath;
    std::fs::create_dir_all(out).at(out)?;
    Ok(crate::output::remove_summary(out)?)
}

fn encode_options(e: &mut Encoder, o: &ImpactOptions) {
    e.str(&o.packing.to_string_lossy());
    e.option_f64(o.dt);
    [o.t_end, o.velocity, o.restitution, o.friction].into_iter().for_each(|x| e.f64(x));
    e.option_f64(o.skin);
    e.bool(o.damping == DampingMode::Exact);
}

fn decode_options(d: &mut Decoder<'_>) -> Result<ImpactOptions, String> {
    Ok(ImpactOptions {
        packing: PathBuf::from(d.str()?),
        dt: d.option_f64()?,
        t_end: d.f64()?,
        velocity: d.f64()?,
        restitution: d.f64()?,
        friction: d.f64()?,
        skin: d.option_f64()?,
        damping: if d.bool()? { DampingMode::Exact } else { DampingMode::Paper },
    })
}

/// The benchmark in progress: its run, its snapshots and what its checkpoints hold.
struct BenchmarkJob<'a> {
    options: &'a ImpactOptions,
    world: crate::world::WorldOptions,
    snapshots: Snapshots<'a>,
    run: ImpactRun<'a>,
}

impl BenchmarkJob<'_> {
    /// Writes `out/checkpoint.bin`, with the checkpoint period `every`.
    fn checkpoint(&self, out: &Path, every: Option<u64>) -> Result<PathBuf, ImpactError> {
        let path = out.join(crate::job::CHECKPOINT_FILE);
        let mut e = Encoder::default();
        crate::job::JobKind::Impact.encode(&mut e);
        crate::job::encode_scene(&mut e, self.run.scene).map_err(|problem| crate::job::invalid(&path, format!("cannot checkpoint this scene: {problem}")))?;
        encode_options(&mut e, self.options);
        crate::job::encode_options(&mut e, &self.world);
        e.option_u64(every);
        self.snapshots.encode(&mut e);
        self.run.encode(&mut e);
        crate::checkpoint::write_with(&path, self.run.world(), self.run.scene, &e.0)?;
        Ok(path)
    }

    fn advance(mut self, out: &Path, control: &Control<'_>, progress: &mut dyn FnMut(u64, u64)) -> Result<serde_json::Value, ImpactError> {
        loop {
            let snapshots = &mut self.snapshots;
            let event = match self.run.advance(control, progress, snapshots) {
                Ok(event) => event,
                Err(stopped) => {
                    let last_good = out.join("state_last_good.csv");
                    crate::output::write_particles(&last_good, &stopped.last_good)?;
                    return Err(ImpactError::Unstable { instability: Box::new(stopped.instability), last_good_step: stopped.last_good_step, last_good });
                }
            };
            match event {
                Event::Finished => break,
                Event::Checkpoint => {
                    self.checkpoint(out, control.checkpoint_every)?;
                }
                Event::Halt(reason) => {
                    let checkpoint = self.checkpoint(out, control.checkpoint_every)?;
                    write_force_csvs(out, &self.run.summary())?;
                    let w = self.run.world();
                    let halted = crate::job::Halted { reason, step: w.steps(), steps: self.run.scene.steps(), time: w.time(), checkpoint };
                    crate::output::write_json_atomic(&out.join("summary.json"), &halted.summary())?;
                    return Err(ImpactError::Halted(halted));
                }
            }
        }
        let (options, world, rod, scene) = (self.options, self.world, self.run.rod, self.run.scene);
        let s = self.run.summary();
        let snapshots = self.snapshots.finish()?;
        let output_clock = std::time::Instant::now();
        let curve = write_force_csvs(out, &s)?;
        let averaged = crate::force_curve::block_average(&curve, crate::force_curve::AVERAGE_BLOCK);
        let title = format!("Axial force on the hemispherical head ({} balls at {} m/s)", s.particles, options.velocity);
        crate::plot::force_curves(&out.join("head_force.png"), &out.join("head_force.svg"), &curve, &averaged, &title)?;
        let metrics = crate::force_curve::metrics(&curve);
        // The head is a third of its diameter deep when the packing has moved 2R/3 past the tip.
        let third_deep_us = 2.0 * rod.radius / 3.0 / options.velocity * 1e6;
        let ph = s.phases;
        let summary = serde_json::json!({
            "granula_version": env!("CARGO_PKG_VERSION"),
            "status": "finished",
            "instruction_set": crate::cpu::compiled_level(),
            "contact_registers": crate::cpu::contact_registers(),
            "cpu": crate::cpu::model(),
            "horizon_travel_reads": crate::cpu::horizon_travel_reads(),
            "kernel": format!("{:?}", world.kernel).to_lowercase(),
            "kernel_variant": granula_kernels::simd::Variant::for_laws(&crate::world::law_table(scene)).to_string(),
            "sphere_sizes": if s.uniform_spheres { "uniform" } else { "mixed" },
            "lanes": format!("{:?}", world.lanes).to_lowercase(),
            "threads": crate::world::resolved_threads(world.threads),
            "packing": std::fs::canonicalize(&options.packing).unwrap_or_else(|_| options.packing.clone()),
            "particles": s.particles,
            "steps": s.steps,
            "dt": s.dt,
            "t_end": scene.t_end,
            "velocity": options.velocity,
            "restitution": options.restitution,
            "friction": options.friction,
            "damping": format!("{:?}", options.damping).to_lowercase(),
            "skin": scene.skin,
            "material": { "youngs_modulus": scene.materials[0].youngs_modulus, "poisson_ratio": scene.materials[0].poisson_ratio, "density": scene.materials[0].density },
            "rod": { "tip": rod.tip, "axis": rod.axis, "radius": rod.radius, "length": rod.length },
            "first_contact_time_s": s.first_contact_time,
            "head_force": metrics,
            "peak_head_force_N": metrics.peak,
            "peak_head_force_time_us": metrics.peak_time,
            "impulse_105us_Ns": metrics.impulse_105us,
            "impulse_200us_Ns": metrics.impulse_200us,
            "head_third_deep_time_us": third_deep_us,
            "wall_seconds": s.wall_seconds,
            "setup_seconds": s.setup_seconds,
            "output_seconds": output_clock.elapsed().as_secs_f64(),
            "particle_steps_per_second": s.particle_steps_per_second,
            "phase_seconds": { "integrate": ph.integrate, "neighbour": ph.neighbour, "pair_forces": ph.pair_forces, "accumulate": ph.accumulate, "wall_forces": ph.wall_forces, "energy": ph.energy },
            "neighbour_list": {
                "builds": s.list.builds,
                "rebuilds": s.list.builds.saturating_sub(1),
                "morton_resorts": s.list.resorts,
                "candidates_per_step": s.list.listed as f64 / (s.steps + 1) as f64,
                "evaluated_per_step": s.list.evaluated as f64 / (s.steps + 1) as f64,
            },
            "snapshots": snapshots.iter().map(|(t, n)| serde_json::json!({ "time_us": t * 1e6, "file": n })).collect::<Vec<_>>(),
        });
        crate::output::write_json_atomic(&out.join("summary.json"), &summary)?;
        Ok(summary)
    }
}

