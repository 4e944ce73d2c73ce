//! Running a scene to its end and writing its outputs.

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::json;

use crate::checkpoint::{CheckpointError, Decoder, Encoder};
use crate::job::{self, After, Control, Halted, JobKind};
use crate::output::{energy_row, remove_summary, walls_header, write_json_atomic, write_particles, write_state, AtPath, Csv, OutputError, OutputRecord, RestoreError, ENERGY_HEADER};
use crate::scales::Scales;
use crate::scene::Scene;
use crate::watch::{Guardian, Instability, Watch};
use crate::world::{World, WorldOptions};

/// Why [`run`] failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A checkpoint could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// A ParaView snapshot (`output.vtk_every`) or its collection could not be written.
    #[error(transparent)]
    Vtk(#[from] crate::vtk::VtkError),
    /// The outputs of a checkpoint could not be restored for a resumed run.
    #[error(transparent)]
    Restore(#[from] RestoreError),
    /// The run stopped before its end as its [`Control`] asked, with its checkpoint written.
    #[error(transparent)]
    Halted(Halted),
    /// The stability watch stopped the run (`crate::watch`). The CSV files hold every row up
    /// to the stop, complete; the state at the last passed check is in `last_good`; no
    /// `summary.json` is written.
    #[error("{instability}; the state at step {last_good_step} (t = {last_good_time:.4e} s), the last that passed the watch, is in {}", last_good.display())]
    Unstable {
        /// What was violated.
        instability: Box<Instability>,
        /// Step of the state written to `last_good`.
        last_good_step: u64,
        /// Its time, s.
        last_good_time: f64,
        /// `state_last_good.csv` in the output directory.
        last_good: std::path::PathBuf,
    },
}

/// What a finished run reports (also written to `summary.json`).
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Steps taken.
    pub steps: u64,
    /// Wall-clock time of the time loop, s.
    pub wall_seconds: f64,
    /// Particle-steps per second of wall-clock time.
    pub particle_steps_per_second: f64,
    /// Particle–particle and particle–wall contacts at the end.
    pub contacts: (usize, usize),
    /// The final world.
    pub world: World,
}

/// Runs `scene` and writes `walls.csv`, `energy.csv`, `state.csv` (and intermediate states
/// if asked) and finally `summary.json` into `out`. The stability watch
/// ([`crate::watch::Guardian`]) checks the world every [`crate::watch::WATCH_EVERY`] steps and
/// at the end; see [`RunError::Unstable`].
pub fn run(scene: &Scene, out: &Path, options: WorldOptions) -> Result<RunSummary, RunError> {
    run_with(scene, out, options, &Control::default())
}

/// [`run`] with checkpoints and stops as `control` says ([`crate::internals::job`]): the checkpoint is
/// `out/checkpoint.bin`; a stopped run returns [`RunError::Halted`] after writing it, the
/// complete rows so far and a `summary.json` saying where it stopped.
pub fn run_with(scene: &Scene, out: &Path, options: WorldOptions, control: &Control<'_>) -> Result<RunSummary, RunError> {
    std::fs::create_dir_all(out).at(out)?;
    remove_summary(out)?;
    let parts = part_names(scene);
    let walls_csv = Csv::create(out.join("walls.csv"), &walls_header(&parts))?;
    let energy_csv = Csv::create(out.join("energy.csv"), ENERGY_HEADER)?;
    let world = World::with_options(scene, options);
    let guardian = Guardian::new(&world, scene);
    let mut job = RunJob { scene, options, parts, walls_csv, energy_csv, finished: Vec::new(), guardian, seconds_before: 0.0 };
    job.write_rows(&world)?;
    job.write_periodic(out, &world)?;
    job.advance(out, world, control)
}

/// Continues the `granula run` job of the checkpoint at `checkpoint` into `out` (default:
/// the checkpoint's directory) with `threads` worker threads: the outputs of the checkpoint's
/// directory are checked against the checkpoint and cut back to its step (or copied into
/// `out`), the world is restored, and the run goes on as [`run_with`] would have, bit for bit.
/// `control.checkpoint_every` defaults to the interrupted run's.
pub fn resume(checkpoint: &Path, out: Option<&Path>, threads: usize, control: &Control<'_>) -> Result<RunSummary, RunError> {
    let bytes = job::read_file(checkpoint)?;
    let opened = crate::checkpoint::open(&bytes, checkpoint)?;
    let bad = |problem: String| RunError::from(job::invalid(checkpoint, problem));
    let mut d = Decoder::new(opened.job);
    job::expect_kind(&mut d, JobKind::Run).map_err(bad)?;
    let scene = job::decode_scene(&mut d).map_err(bad)?;
    let options = job::decode_options(&mut d, threads).map_err(bad)?;
    let every = d.option_u64().map_err(bad)?;
    let csvs = job::decode_records(&mut d).map_err(bad)?;
    let finished = job::decode_records(&mut d).map_err(bad)?;
    let initial_energy = d.f64().map_err(bad)?;
    let seconds_before = d.f64().map_err(bad)?;
    if csvs.len() != 2 || !d.finished() {
        return Err(bad("the job section does not hold a run's outputs".into()));
    }
    let world = opened.world(&scene, options)?;
    let from = job::checkpoint_dir(checkpoint);
    let out = out.unwrap_or(from);
    crate::output::restore(&[csvs.as_slice(), finished.as_slice()].concat(), from, out)?;
    remove_summary(out)?;
    let walls_csv = Csv::append(out, &csvs[0])?;
    let energy_csv = Csv::append(out, &csvs[1])?;
    let guardian = Guardian::with_watch(&world, Watch::with_initial_energy(&scene, initial_energy));
    let control = Control { checkpoint_every: control.checkpoint_every.or(every), ..*control };
    let job = RunJob { scene: &scene, options, parts: part_names(&scene), walls_csv, energy_csv, finished, guardian, seconds_before };
    job.advance(out, world, &control)
}

fn part_names(scene: &Scene) -> Vec<String> {
    scene.walls.iter().flat_map(crate::scene::walls::part_names).collect()
}

/// A run in progress: its outputs and what its checkpoints hold beside the world.
struct RunJob<'a> {
    scene: &'a Scene,
    options: WorldOptions,
    parts: Vec<String>,
    walls_csv: Csv,
    energy_csv: Csv,
    /// Intermediate state files and snapshots written so far.
    finished: Vec<OutputRecord>,
    guardian: Guardian,
    /// Wall-clock seconds of the time loop before this piece of the run.
    seconds_before: f64,
}

/// The name of the ParaView snapshot of step `step`.
fn snapshot_name(step: u64) -> String {
    format!("particles_{step:08}.vtp")
}

impl RunJob<'_> {
    /// Writes `particles_NNNNNNNN.vtp`, and `contacts_NNNNNNNN.csv` with (in a scene with
    /// walls) `wall_contacts_NNNNNNNN.csv`, if the world's step is a multiple of
    /// `output.vtk_every` and `output.contacts_every` (0: never).
    fn write_periodic(&mut self, out: &Path, world: &World) -> Result<(), RunError> {
        let due = |every: u64| every > 0 && world.steps().is_multiple_of(every);
        if due(self.scene.output.vtk_every) {
            let name = snapshot_name(world.steps());
            crate::vtk::write_particles_of(&out.join(&name), &world.particles, crate::vtk::Encoding::Base64)?;
            self.finished.push(OutputRecord::of_file(out, &name)?);
        }
        if due(self.scene.output.contacts_every) {
            let name = format!("contacts_{:08}.csv", world.steps());
            crate::output::write_contacts(&out.join(&name), world)?;
            self.finished.push(OutputRecord::of_file(out, &name)?);
            if !self.parts.is_empty() {
                let name = format!("wall_contacts_{:08}.csv", world.steps());
                crate::output::write_wall_contacts(&out.join(&name), world, &self.parts)?;
                self.finished.push(OutputRecord::of_file(out, &name)?);
            }
        }
        Ok(())
    }

    /// Writes `particles.pvd` listing the snapshots written (before and after any resume),
    /// at their times `step Δt`; nothing without snapshots.
    fn snapshot_collection(&self, out: &Path) -> Result<(), RunError> {
        let every = self.scene.output.vtk_every;
        if every == 0 {
            return Ok(());
        }
        let entries: Vec<(f64, &str)> = self
            .finished
            .iter()
            .filter_map(|r| {
                let step: u64 = r.name.strip_prefix("particles_")?.strip_suffix(".vtp")?.parse().ok()?;
                Some((step as f64 * self.scene.dt, r.name.as_str()))
            })
            .collect();
        if !entries.is_empty() {
            crate::vtk::write_collection(&out.join("particles.pvd"), &entries)?;
        }
        Ok(())
    }

    fn write_rows(&mut self, world: &World) -> Result<(), OutputError> {
        let mut row = Vec::with_capacity(1 + 3 * self.parts.len());
        row.push(world.time());
        for f in world.wall_forces() {
            row.extend_from_slice(f);
        }
        self.walls_csv.row(&row)?;
        self.energy_csv.row(&energy_row(world.time(), &world.energy()))
    }

    /// Flushes the CSV files and writes `out/checkpoint.bin` describing them, with the
    /// checkpoint period `every` and `loop_seconds` of time loop so far.
    fn checkpoint(&mut self, out: &Path, world: &World, every: Option<u64>, loop_seconds: f64) -> Result<PathBuf, RunError> {
        let path = out.join(job::CHECKPOINT_FILE);
        let mut e = Encoder::default();
        JobKind::Run.encode(&mut e);
        job::encode_scene(&mut e, self.scene).map_err(|problem| job::invalid(&path, format!("cannot checkpoint this scene: {problem}")))?;
        job::encode_options(&mut e, &self.options);
        e.option_u64(every);
        job::encode_records(&mut e, &[self.walls_csv.record()?, self.energy_csv.record()?]);
        job::encode_records(&mut e, &self.finished);
        e.f64(self.guardian.initial_energy());
        e.f64(loop_seconds);
        crate::checkpoint::write_with(&path, world, self.scene, &e.0)?;
        Ok(path)
    }

    fn advance(mut self, out: &Path, mut world: World, control: &Control<'_>) -> Result<RunSummary, RunError> {
        let scene = self.scene;
        let start = Instant::now();
        // Time spent writing checkpoints: I/O, left out of the time loop's `wall_seconds`.
        let mut checkpoint_seconds = 0.0;
        let seconds_before = self.seconds_before;
        let loop_seconds = |checkpoint_seconds: f64| seconds_before + start.elapsed().as_secs_f64() - checkpoint_seconds;
        let steps = scene.steps();
        let every = scene.output.wall_every;
        while world.steps() < steps {
            world.step();
            let s = world.steps();
            if s.is_multiple_of(every) {
                self.write_rows(&world)?;
            }
            let watched = if s == steps { self.guardian.finish(&world) } else { self.guardian.after_step(&world) };
            if let Err(stopped) = watched {
                self.walls_csv.finish()?;
                self.energy_csv.finish()?;
                let last_good = out.join("state_last_good.csv");
                write_particles(&last_good, &stopped.last_good)?;
                return Err(RunError::Unstable {
                    instability: Box::new(stopped.instability),
                    last_good_step: stopped.last_good_step,
                    last_good_time: stopped.last_good_time,
                    last_good,
                });
            }
            if scene.output.state_every > 0 && s.is_multiple_of(scene.output.state_every) {
                let name = format!("state_{s:08}.csv");
                write_state(&out.join(&name), &world)?;
                self.finished.push(OutputRecord::of_file(out, &name)?);
            }
            self.write_periodic(out, &world)?;
            match control.after(s, steps) {
                After::Continue => {}
                After::Checkpoint => {
                    let writing = Instant::now();
                    self.checkpoint(out, &world, control.checkpoint_every, loop_seconds(checkpoint_seconds))?;
                    checkpoint_seconds += writing.elapsed().as_secs_f64();
                }
                After::Halt(reason) => {
                    let checkpoint = self.checkpoint(out, &world, control.checkpoint_every, loop_seconds(checkpoint_seconds))?;
                    self.walls_csv.finish()?;
                    self.energy_csv.finish()?;
                    let halted = Halted { reason, step: s, steps, time: world.time(), checkpoint };
                    write_json_atomic(&out.join("summary.json"), &halted.summary())?;
                    return Err(RunError::Halted(halted));
                }
            }
        }
        let wall_seconds = loop_seconds(checkpoint_seconds);
        self.snapshot_collection(out)?;
        self.walls_csv.finish()?;
        self.energy_csv.finish()?;
        write_state(&out.join("state.csv"), &world)?;
        let summary_path = out.join("summary.json");
        let options = self.options;
        let scales = Scales::of(scene);

        let n = world.particles.len();
        let summary = RunSummary {
            steps,
            wall_seconds,
            particle_steps_per_second: (n as f64 * steps as f64) / wall_seconds.max(1e-12),
            contacts: world.contacts(),
            world,
        };
        let stats = summary.world.list_stats();
        write_json_atomic(
            &summary_path,
            &json!({
                "granula_version": env!("CARGO_PKG_VERSION"),
                "status": "finished",
                "instruction_set": crate::cpu::compiled_level(),
                "contact_registers": crate::cpu::contact_registers(),
                "cpu": crate::cpu::model(),
                "horizon_travel_reads": crate::cpu::horizon_travel_reads(),
                "kernel": format!("{:?}", options.kernel).to_lowercase(),
                "particles": n,
                "steps": summary.steps,
                "dt": scene.dt,
                "t_end": summary.world.time(),
                "wall_seconds": summary.wall_seconds,
                "particle_steps_per_second": summary.particle_steps_per_second,
                "contacts": { "particle_particle": summary.contacts.0, "particle_wall": summary.contacts.1 },
                "neighbour_list": {
                    "mode": format!("{:?}", options.neighbours).to_lowercase(),
                    "skin": scene.skin,
                    "builds": stats.builds,
                    "rebuilds": stats.builds.saturating_sub(1),
                    "mean_steps_per_rebuild": summary.steps as f64 / stats.builds.saturating_sub(1).max(1) as f64,
                    "morton_resorts": stats.resorts,
                },
                "scales": scales,
            }),
        )?;
        Ok(summary)
    }
}

