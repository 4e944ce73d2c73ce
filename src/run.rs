//! Running a scene to its end and writing its outputs.

use std::path::Path;
use std::time::Instant;

use serde_json::json;

use crate::output::{energy_row, walls_header, write_json_atomic, write_particles, write_state, AtPath, Csv, OutputError, ENERGY_HEADER};
use crate::scales::Scales;
use crate::scene::Scene;
use crate::watch::{Guardian, Instability};
use crate::world::{World, WorldOptions};

/// Why [`run`] failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The stability watch stopped the run (`crate::watch`). The CSV files hold every row up
    /// to the stop, complete; the state at the last passed check is in `last_good`; no
    /// `summary.json` is written.
    #[error("{instability}; the state at step {last_good_step} (t = {last_good_time:.4e} s), the last that passed the watch, is in {}", last_good.display())]
    Unstable {
        /// What was violated.
        instability: Instability,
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
    std::fs::create_dir_all(out).at(out)?;
    // A summary from an earlier run must not make this directory look complete.
    let summary_path = out.join("summary.json");
    match std::fs::remove_file(&summary_path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e).at(&summary_path).map_err(RunError::from),
        _ => {}
    }
    let scales = Scales::of(scene);
    let parts: Vec<String> = scene.walls.iter().flat_map(crate::walls::part_names).collect();
    let mut walls_csv = Csv::create(out.join("walls.csv"), &walls_header(&parts))?;
    let mut energy_csv = Csv::create(out.join("energy.csv"), ENERGY_HEADER)?;

    let start = Instant::now();
    let mut world = World::with_options(scene, options);
    let steps = scene.steps();
    let every = scene.output.wall_every;
    let write_rows = |world: &World, walls_csv: &mut Csv, energy_csv: &mut Csv| -> Result<(), OutputError> {
        let mut row = Vec::with_capacity(1 + 3 * parts.len());
        row.push(world.time());
        for f in world.wall_forces() {
            row.extend_from_slice(f);
        }
        walls_csv.row(&row)?;
        energy_csv.row(&energy_row(world.time(), &world.energy()))
    };
    write_rows(&world, &mut walls_csv, &mut energy_csv)?;
    let mut guardian = Guardian::new(&world, scene);
    for k in 0..steps {
        world.step();
        let s = world.steps();
        if s % every == 0 {
            write_rows(&world, &mut walls_csv, &mut energy_csv)?;
        }
        let watched = if k + 1 == steps { guardian.finish(&world) } else { guardian.after_step(&world) };
        if let Err(stopped) = watched {
            walls_csv.finish()?;
            energy_csv.finish()?;
            let last_good = out.join("state_last_good.csv");
            write_particles(&last_good, &stopped.last_good)?;
            return Err(RunError::Unstable {
                instability: stopped.instability,
                last_good_step: stopped.last_good_step,
                last_good_time: stopped.last_good_time,
                last_good,
            });
        }
        if scene.output.state_every > 0 && s % scene.output.state_every == 0 {
            write_state(&out.join(format!("state_{s:08}.csv")), &world)?;
        }
    }
    let wall_seconds = start.elapsed().as_secs_f64();
    walls_csv.finish()?;
    energy_csv.finish()?;
    write_state(&out.join("state.csv"), &world)?;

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
            "instruction_set": crate::cpu::compiled_level(),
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
