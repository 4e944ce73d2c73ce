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
        /// Worker threads (default: all available cores; results do not depend on it).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// The bundled benchmark: the packing thrown at 160 m/s onto the fixed rod (MODEL.md);
    /// writes the head force every step and averaged over 100 steps, and summary.json.
    Impact {
        /// Packing CSV (`x,y,z,radius`); default: the committed 400 g packing.
        #[arg(long)]
        packing: Option<PathBuf>,
        /// Time step, s (default: the recommended step of the scene's scales).
        #[arg(long)]
        dt: Option<f64>,
        /// Simulated time, s.
        #[arg(long, default_value_t = 200e-6)]
        t_end: f64,
        /// Speed of the balls toward the rod, m/s.
        #[arg(long, default_value_t = 160.0)]
        velocity: f64,
        /// Coefficient of restitution.
        #[arg(long, default_value_t = 0.9)]
        restitution: f64,
        /// Friction coefficient.
        #[arg(long, default_value_t = 0.3)]
        friction: f64,
        /// Verlet skin, m (default: 5 % of the ball diameter).
        #[arg(long)]
        skin: Option<f64>,
        /// Output directory.
        #[arg(long, default_value = "out/impact")]
        out: PathBuf,
        /// Worker threads (default: all available cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// LIGGGHTS 3.8 side by side: writes an equivalent deck for a `granula impact` run (head
    /// as a 0.2 mm STL mesh), runs it serially and compares the head-force curves and timings;
    /// or, with --one-ball, one ball onto the head mesh against Hertz (benches/peers/liggghts).
    Liggghts(granula::peers::liggghts::Args),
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
        Command::Run { scene, out, neighbours, threads } => {
            let s = Scene::from_file(&scene)?;
            let out = out.unwrap_or_else(|| s.output.dir.clone());
            let options = WorldOptions {
                neighbours: match neighbours {
                    Neighbours::Verlet => NeighbourMode::Verlet,
                    Neighbours::Reference => NeighbourMode::Reference,
                },
                threads: threads.unwrap_or(0),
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
        Command::Impact { packing, dt, t_end, velocity, restitution, friction, skin, out, threads } => {
            let options = granula::impact::ImpactOptions {
                packing: packing.unwrap_or_else(|| granula::impact::default_packing().to_path_buf()),
                dt,
                t_end,
                velocity,
                restitution,
                friction,
                skin,
                ..Default::default()
            };
            impact(&options, &out, threads)?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Liggghts(args) => {
            granula::peers::liggghts::main(&args)?;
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

/// The `impact` command: builds the scene, runs it with a progress bar, writes the outputs.
fn impact(options: &granula::impact::ImpactOptions, out: &std::path::Path, threads: Option<usize>) -> anyhow::Result<()> {
    use granula::impact;
    let (scene, rod) = impact::scene(options).with_context(|| format!("building the impact scene from {}", options.packing.display()))?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let summary_path = out.join("summary.json");
    match std::fs::remove_file(&summary_path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e).with_context(|| format!("removing {}", summary_path.display())),
        _ => {}
    }
    // The impact writes no energy columns: the ledger's pass would be work the outputs never read.
    let world_options = WorldOptions { energy_ledger: false, threads: threads.unwrap_or(0), ..WorldOptions::default() };
    let bar = indicatif::ProgressBar::new(scene.steps());
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {per_sec}  ETA {eta}  {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut progress = |s: u64, _n: u64| {
        if s % 100 == 0 {
            bar.set_position(s);
        }
    };
    let s = impact::run(&scene, &rod, world_options, &mut progress, &mut |_| {});
    bar.finish_and_clear();
    impact::write_force_csvs(out, &s)?;
    let curve = impact::head_curve(&s);
    let (peak_t, peak) = curve.iter().fold((0.0, f64::NEG_INFINITY), |a, &(t, f)| if f > a.1 { (t, f) } else { a });
    let ph = s.phases;
    let summary = serde_json::json!({
        "granula_version": env!("CARGO_PKG_VERSION"),
        "instruction_set": granula::cpu::compiled_level(),
        "kernel": format!("{:?}", world_options.kernel).to_lowercase(),
        "packing": options.packing,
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
        "peak_head_force_N": peak,
        "peak_head_force_time_us": peak_t,
        "wall_seconds": s.wall_seconds,
        "setup_seconds": s.setup_seconds,
        "particle_steps_per_second": s.particle_steps_per_second,
        "phase_seconds": { "integrate": ph.integrate, "neighbour": ph.neighbour, "pair_forces": ph.pair_forces, "accumulate": ph.accumulate, "wall_forces": ph.wall_forces, "energy": ph.energy },
        "neighbour_list": { "builds": s.list.builds, "rebuilds": s.list.builds.saturating_sub(1), "morton_resorts": s.list.resorts, "candidates_per_step": s.list.listed as f64 / (s.steps + 1) as f64, "evaluated_per_step": s.list.evaluated as f64 / (s.steps + 1) as f64 },
    });
    granula::output::write_json_atomic(&summary_path, &summary)?;
    println!(
        "{} balls, {} steps of {:.3e} s in {:.2} s ({:.3e} particle-steps/s); peak head force {:.1} kN at {:.1} µs; outputs in {}",
        s.particles, s.steps, s.dt, s.wall_seconds, s.particle_steps_per_second, peak / 1e3, peak_t, out.display()
    );
    Ok(())
}
