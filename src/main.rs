//! The `granula` command line.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};

use granula::scales::Scales;
use granula::world::{NeighbourMode, WorldOptions};
use granula::Scene;

#[derive(Parser)]
#[command(name = "granula", version, about = "DEM simulator for dense, fast granular impacts")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene file and write its outputs.
    Run {
        /// The scene (TOML).
        scene: PathBuf,
        /// Output directory (overrides `[output] dir`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Contact detection: the Verlet skin list, or the every-step cell search it is
        /// tested against.
        #[arg(long, value_enum, default_value_t = Neighbours::Verlet)]
        neighbours: Neighbours,
    },
    /// Validate a scene file and print its derived scales and a verdict on its time step.
    Check {
        /// The scene (TOML).
        scene: PathBuf,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Neighbours {
    Verlet,
    Reference,
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> anyhow::Result<ExitCode> {
    let cli = Cli::parse();
    granula::cpu::check().map_err(anyhow::Error::msg)?;
    match cli.command {
        Command::Run { scene, out, neighbours } => {
            let s = Scene::from_file(&scene)?;
            let out = out.unwrap_or_else(|| s.output.dir.clone());
            let options = WorldOptions {
                neighbours: match neighbours {
                    Neighbours::Verlet => NeighbourMode::Verlet,
                    Neighbours::Reference => NeighbourMode::Reference,
                },
                ..WorldOptions::default()
            };
            let summary = granula::run::run(&s, &out, options).with_context(|| format!("running {}", scene.display()))?;
            println!(
                "{} particles, {} steps in {:.3} s ({:.3e} particle-steps/s); outputs in {}",
                summary.world.particles.len(),
                summary.steps,
                summary.wall_seconds,
                summary.particle_steps_per_second,
                out.display()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Check { scene } => {
            let s = Scene::from_file(&scene)?;
            let sc = Scales::of(&s);
            println!("{}: {} particles, {} materials, {} walls", scene.display(), s.particles.len(), s.materials.len(), s.walls.len());
            println!("  time step            Δt = {:.4e} s, {} steps to t_end = {:.4e} s", s.dt, s.steps(), s.t_end);
            println!("  Rayleigh time        t_R = {:.4e} s", sc.rayleigh_time);
            println!("  relative speed bound v = {:.4} m/s (largest particle speed {:.4} m/s)", sc.relative_speed, sc.max_speed);
            match sc.collision {
                Some(c) => println!(
                    "  Hertz collision      t_c = {:.4e} s, peak overlap {:.4e} m ({:.2} % of R), peak force {:.4e} N",
                    c.duration,
                    c.peak_overlap,
                    100.0 * sc.peak_overlap_fraction,
                    c.peak_force
                ),
                None => println!("  Hertz collision      none (no relative motion)"),
            }
            println!("  recommended Δt       {:.4e} s", sc.recommended_dt);
            println!("  skin                 s = {:.4e} m, N_verlet = s/(2 v_max Δt) = {:.1} steps", s.skin, sc.verlet_steps);
            match sc.verdict(s.dt) {
                Ok(v) => {
                    println!("  verdict              {v}");
                    Ok(ExitCode::SUCCESS)
                }
                Err(v) => {
                    println!("  verdict              {v}");
                    Ok(ExitCode::FAILURE)
                }
            }
        }
    }
}
