//! The `granula` command line.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};

use granula::scales::Scales;
use granula::kernels::simd::Width;
use granula::world::{NeighbourMode, WorldOptions};
use granula::Scene;

#[derive(Parser)]
#[command(name = "granula", version, about = "DEM simulator for dense, fast granular impacts")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Checkpoints and stops of a run (`granula::internals::job`).
#[derive(clap::Args, Clone, Copy)]
struct Checkpointing {
    /// Write OUT/checkpoint.bin every T of simulated time, s (atomically: the previous one
    /// stays intact until the new one is complete); `granula resume` continues from it.
    #[arg(long, value_name = "T")]
    checkpoint_every: Option<f64>,
    /// Stop after the step reaching simulated time T, s, with a checkpoint (to run a long job
    /// in pieces); `granula resume` continues it.
    #[arg(long, value_name = "T")]
    stop_at: Option<f64>,
}

/// Raised by SIGINT or SIGTERM: the run stops at the end of the current step.
static INTERRUPT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

impl Checkpointing {
    /// The control of a run with time step `dt`, stopped by [`INTERRUPT`].
    fn control(self, dt: f64) -> anyhow::Result<granula::internals::job::Control<'static>> {
        let steps = |flag: &str, t: Option<f64>| t.map(|t| granula::internals::job::steps_for(flag, t, dt)).transpose().map_err(anyhow::Error::msg);
        Ok(granula::internals::job::Control {
            checkpoint_every: steps("--checkpoint-every", self.checkpoint_every)?,
            stop_at: steps("--stop-at", self.stop_at)?,
            interrupt: Some(&INTERRUPT),
        })
    }
}

/// Installs the SIGINT/SIGTERM handler: the first signal raises [`INTERRUPT`] (the run
/// writes a checkpoint and stops after the current step); a second one ends the process at
/// once, as a user pressing Ctrl-C twice expects.
fn install_interrupt_handler() -> anyhow::Result<()> {
    ctrlc::set_handler(|| {
        if INTERRUPT.swap(true, std::sync::atomic::Ordering::SeqCst) {
            eprintln!("second interrupt: stopping without a checkpoint");
            std::process::exit(130);
        }
        eprintln!("interrupt: stopping after the current step and writing a checkpoint");
    })
    .context("installing the SIGINT/SIGTERM handler")
}

/// The exit of a run that stopped before its end: 0 if it stopped where it was asked to
/// (`--stop-at`), 130 (128 + SIGINT) if it was interrupted; the message says how to resume.
fn halted(h: &granula::internals::job::Halted) -> ExitCode {
    eprintln!("{h}");
    match h.reason {
        granula::internals::job::Halt::StopAt => ExitCode::SUCCESS,
        granula::internals::job::Halt::Interrupted => ExitCode::from(130),
    }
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
        /// Run even if the time step is above the safe limit (4× the recommended step).
        #[arg(long)]
        force_dt: bool,
        #[command(flatten)]
        checkpointing: Checkpointing,
    },
    /// Continue a run, an impact or a pack from its checkpoint, bit for bit as if it had not
    /// stopped: the outputs in the checkpoint's directory are checked and cut back to its step
    /// (or copied to --out), then the run goes on.
    Resume {
        /// The checkpoint (OUT/checkpoint.bin of a stopped run or impact, PACKING.checkpoint.bin
        /// of a stopped pack).
        checkpoint: PathBuf,
        /// Output directory (default: the checkpoint's directory); for a pack, the packing
        /// CSV to write (default: the one the stopped pack was to write).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all available cores; results do not depend on it).
        #[arg(long)]
        threads: Option<usize>,
        #[command(flatten)]
        checkpointing: Checkpointing,
    },
    /// The bundled benchmark: the packing thrown at 160 m/s onto the fixed rod (docs/model.md, "The benchmark scene");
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
        /// Verlet skin, m (default: half the largest radius, `impact::default_skin`).
        #[arg(long)]
        skin: Option<f64>,
        /// Output directory.
        #[arg(long, default_value = "out/impact")]
        out: PathBuf,
        /// Worker threads (default: all available cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Lanes of the SIMD contact kernel: 4, 8, or auto, the faster of the two on this
        /// machine, timed on the scene's first steps (`world::fastest_lanes`). The same
        /// results; 8 are one AVX-512 register where the CPU has AVX-512 (docs/usage.md, "Threads
        /// and lanes").
        #[arg(long, default_value = "auto", value_parser = ["auto", "4", "8"])]
        lanes: String,
        /// Run even if the time step is above the safe limit (4× the recommended step).
        #[arg(long)]
        force_dt: bool,
        #[command(flatten)]
        checkpointing: Checkpointing,
    },
    /// Form the benchmark's packing the way the paper did: balls poured under gravity into
    /// the 54.5 mm cylinder and settled at rest at E = 200 GPa (granula::pack); writes the
    /// packing CSV and its JSON report next to it.
    Pack {
        /// Seed of the random pre-placement.
        #[arg(long, default_value_t = granula::pack::PackOptions::default().seed)]
        seed: u64,
        /// Number of balls (12 243 balls of 2 mm steel weigh 400 g).
        #[arg(long, default_value_t = granula::pack::PackOptions::default().count)]
        count: usize,
        /// Output CSV (`x,y,z,radius`); the report is written to the same name with `.json`.
        #[arg(long, default_value = "assets/packing_400g.csv")]
        out: PathBuf,
        /// Worker threads, 0: one per core (the packing does not depend on it; on 12 243 balls
        /// two threads of a shared 2-core machine were slower than one).
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Write a checkpoint (OUT with the extension `checkpoint.bin`) after every phase and
        /// every T of simulated time within the dynamic phases, s; SIGINT/SIGTERM write one
        /// in any case. `granula resume` continues from it to the same packing.
        #[arg(long, value_name = "T")]
        checkpoint_every: Option<f64>,
    },
    /// Accuracy against run time on the impact: runs it at several time steps and skins,
    /// times each run, compares it with the run at the smallest step (head impulse to 105 µs,
    /// peak and L2 norm of the window-averaged head force), fits the observed order, marks the
    /// Pareto front; prints the table, writes convergence.csv and convergence.png/svg.
    Convergence {
        /// A two-body scene (two particles, or one particle and walls) instead of the impact:
        /// contact duration, peak force and restitution against Hertz and the prescribed e.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Packing CSV; default: the committed 400 g packing.
        #[arg(long)]
        packing: Option<PathBuf>,
        /// Simulated time of every run, s.
        #[arg(long, default_value_t = 200e-6)]
        t_end: f64,
        /// Time steps as multiples of the recommended step (comma-separated); the smallest is
        /// the reference.
        #[arg(long, value_delimiter = ',', default_values_t = granula::internals::convergence::ConvergenceOptions::default().dt_factors)]
        dt_factors: Vec<f64>,
        /// Skins as multiples of the default skin, each at the recommended step.
        #[arg(long, value_delimiter = ',', default_values_t = granula::internals::convergence::ConvergenceOptions::default().skin_factors)]
        skin_factors: Vec<f64>,
        /// Worker threads of every run (default 1: timings of one core).
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Output directory.
        #[arg(long, default_value = "out/convergence")]
        out: PathBuf,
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

/// `granula pack` (or its resumption): forms the packing by `job` with a progress bar per
/// phase, writes it to `out` (default: where the job says), removes the job's `checkpoint`
/// and prints the packing's report.
fn pack(
    out: Option<&std::path::Path>,
    checkpoint: &std::path::Path,
    job: impl FnOnce(&mut dyn FnMut(granula::pack::PackProgress)) -> Result<(granula::pack::Packing, PathBuf), granula::pack::PackError>,
) -> anyhow::Result<ExitCode> {
    use granula::pack::{PackPhase, PackProgress};
    let bar = indicatif::ProgressBar::new(1);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{prefix:>13} {bar:40} {pos}/{len} {elapsed:>4} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut phase: Option<(PackPhase, std::time::Instant)> = None;
    let mut progress = |p: PackProgress| {
        if phase.map(|(q, _)| q) != Some(p.phase) {
            phase = Some((p.phase, std::time::Instant::now()));
            bar.reset();
            bar.set_length(p.total.max(1));
            bar.set_prefix(p.phase.to_string());
        }
        bar.set_position(p.done.min(p.total));
        let message = match p.phase {
            PackPhase::Placement => "balls placed".to_string(),
            PackPhase::Separation(_) => format!("sweeps, largest overlap {:.2e} m (target {:.2e} m)", p.residual, p.target),
            _ => format!("steps, t = {:.4} s, kinetic energy {:.2e} J (target {:.2e} J)", p.time, p.residual, p.target),
        };
        bar.set_message(message.clone());
        if p.finished {
            let seconds = phase.map_or(0.0, |(_, t)| t.elapsed().as_secs_f64());
            let line = format!("{:>13} done in {seconds:.1} s: {} {message}", p.phase, p.done);
            // A hidden bar (output not a terminal) prints nothing: log the phases anyway.
            if bar.is_hidden() {
                eprintln!("{line}");
            } else {
                bar.println(line);
            }
        }
    };
    let (packing, default_out) = match job(&mut progress) {
        Err(h @ granula::pack::PackError::Halted { .. }) => {
            bar.finish_and_clear();
            eprintln!("{h}");
            return Ok(ExitCode::from(130));
        }
        r => r?,
    };
    bar.finish_and_clear();
    let out = out.unwrap_or(&default_out);
    granula::pack::write_packing(out, &packing)?;
    // The packing is written: its checkpoint has served (a stale one could be resumed by mistake).
    match std::fs::remove_file(checkpoint) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => eprintln!("warning: cannot remove {}: {e}", checkpoint.display()),
        _ => {}
    }
    let options = &packing.options;
    let r = &packing.report;
    println!("{} balls, {:.6} kg, in a cylinder of radius {} m; written to {}", r.count, r.mass, options.container_radius, out.display());
    println!("  largest overlap      {:.3e} R (ball-ball {:.3e} R, ball-wall {:.3e} R), {} contacts", r.max_overlap_over_radius, r.max_pair_overlap_over_radius, r.max_wall_overlap_over_radius, r.contacts);
    println!("  at rest              kinetic energy {:.3e} J <= {:.3e} J ({:e} E_ref), largest speed {:.2e} m/s, largest unbalanced force {:.2e} weights", r.kinetic_energy, r.kinetic_threshold, options.kinetic_ratio, r.max_speed, r.max_unbalanced_force);
    println!("  fill height          h = {:.3} mm (half-bulk point of the fraction profile; highest ball top {:.3} mm)", 1e3 * r.fill_height, 1e3 * r.top_height);
    println!("  volume fraction      M/(rho pi r^2 h) = {:.4} (bulk {:.4}, core {:.4})", r.volume_fraction, r.bulk_fraction, r.core_fraction);
    println!("  time                 {:.1} s ({})", r.seconds, r.phases.iter().map(|p| format!("{} {:.1} s", p.phase, p.seconds)).collect::<Vec<_>>().join(", "));
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so printing to a closed pipe (`granula impact | head -1`) would
    // panic; a command-line tool ends quietly instead, as C tools do. Every output file is
    // complete before the lines that reach stdout are printed.
    #[cfg(unix)]
    // SAFETY: restoring a signal's default disposition at start-up, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match run() {
        Ok(code) => code,
        Err(e) => {
            // The chain of causes on one line; a cause whose text an error already quotes is
            // not repeated (the library's I/O errors name their source in their message).
            let mut text = e.to_string();
            for cause in e.chain().skip(1).map(|c| c.to_string()) {
                if !text.contains(&cause) {
                    text.push_str(": ");
                    text.push_str(&cause);
                }
            }
            eprintln!("error: {text}");
            ExitCode::FAILURE
        }
    }
}

fn run() -> anyhow::Result<ExitCode> {
    let cli = Cli::parse();
    granula::internals::cpu::check().map_err(anyhow::Error::msg)?;
    match cli.command {
        Command::Run { scene, out, neighbours, threads, force_dt, checkpointing } => {
            let s = Scene::from_file(&scene)?;
            granula::watch::guard_time_step(&s, force_dt).with_context(|| format!("{}", scene.display()))?;
            let out = out.unwrap_or_else(|| s.output.dir.clone());
            let options = WorldOptions {
                neighbours: match neighbours {
                    Neighbours::Verlet => NeighbourMode::Verlet,
                    Neighbours::Reference => NeighbourMode::Reference,
                },
                threads: threads.unwrap_or(0),
                ..WorldOptions::default()
            };
            let control = checkpointing.control(s.dt)?;
            install_interrupt_handler()?;
            let summary = match granula::run::run_with(&s, &out, options, &control) {
                Err(granula::run::RunError::Halted(h)) => return Ok(halted(&h)),
                r => r.with_context(|| format!("running {}", scene.display()))?,
            };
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
        Command::Impact { packing, dt, t_end, velocity, restitution, friction, skin, out, threads, lanes, force_dt, checkpointing } => {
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
            let (scene, _) = granula::impact::scene(&options).with_context(|| format!("impact from {}", options.packing.display()))?;
            granula::watch::guard_time_step(&scene, force_dt).context("impact")?;
            let control = checkpointing.control(scene.dt)?;
            install_interrupt_handler()?;
            let world = impact_world_options(threads);
            let lanes = match lanes.as_str() {
                "4" => Width::X4,
                "8" => Width::X8,
                _ => {
                    let choice = granula::world::fastest_lanes(&scene, world);
                    let [x4, x8] = choice.seconds_per_step.map(|s| s * 1e6);
                    println!("lanes: {:?} (auto: contact stage {x4:.0} µs per step with 4 lanes, {x8:.0} µs with 8)", choice.lanes);
                    choice.lanes
                }
            };
            impact(&out, WorldOptions { lanes, ..world }, |world, progress| granula::impact::benchmark_with(&options, &out, world, &granula::impact::SNAPSHOT_TIMES, &control, progress))
        }
        Command::Resume { checkpoint, out, threads, checkpointing } => resume(&checkpoint, out.as_deref(), threads, checkpointing),
        Command::Convergence { scene: Some(scene), dt_factors, out, .. } => {
            let s = Scene::from_file(&scene)?;
            let started = std::time::Instant::now();
            let report = granula::internals::convergence::two_body_sweep(&s, &dt_factors, &mut |line| eprintln!("{line}")).with_context(|| format!("{}", scene.display()))?;
            granula::internals::convergence::write_two_body(&out, &report)?;
            print!("{}", granula::internals::convergence::two_body_table(&report));
            println!("sweep took {:.1} s; outputs in {}", started.elapsed().as_secs_f64(), out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Convergence { scene: None, packing, t_end, dt_factors, skin_factors, threads, out } => {
            let options = granula::internals::convergence::ConvergenceOptions {
                impact: granula::impact::ImpactOptions {
                    packing: packing.unwrap_or_else(|| granula::impact::default_packing().to_path_buf()),
                    t_end,
                    ..Default::default()
                },
                dt_factors,
                skin_factors,
                threads,
                out: out.clone(),
            };
            let started = std::time::Instant::now();
            let report = granula::internals::convergence::impact_sweep(&options, &mut |line| eprintln!("{line}"))?;
            granula::internals::convergence::write(&out, &report)?;
            print!("{}", granula::internals::convergence::table(&report));
            println!("sweep took {:.0} s; outputs in {}", started.elapsed().as_secs_f64(), out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Pack { seed, count, out, threads, checkpoint_every } => {
            let options = granula::pack::PackOptions { seed, count, threads, ..Default::default() };
            if let Some(t) = checkpoint_every.filter(|t| !(t.is_finite() && *t > 0.0)) {
                anyhow::bail!("--checkpoint-every {t}: must be a finite time > 0 s");
            }
            let checkpoint = out.with_extension("checkpoint.bin");
            let control = granula::pack::PackControl { checkpoint: Some(&checkpoint), packing: Some(&out), checkpoint_every, interrupt: Some(&INTERRUPT) };
            install_interrupt_handler()?;
            pack(Some(&out), &checkpoint, |progress| Ok((granula::pack::pack_with(&options, &control, progress)?, out.clone())))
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
            println!("  skin                 s = {:.4e} m, N_verlet = {:.1} steps at the start", s.skin, sc.verlet_steps);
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

/// `granula resume`: continues the job of the checkpoint, a run or an impact.
fn resume(checkpoint: &std::path::Path, out: Option<&std::path::Path>, threads: Option<usize>, checkpointing: Checkpointing) -> anyhow::Result<ExitCode> {
    use granula::internals::job::JobKind;
    let (kind, scene) = granula::internals::job::peek(checkpoint)?;
    install_interrupt_handler()?;
    let dir = || out.unwrap_or(granula::internals::job::checkpoint_dir(checkpoint)).to_path_buf();
    match (kind, scene) {
        (JobKind::Pack, _) => {
            if checkpointing.stop_at.is_some() {
                anyhow::bail!("--stop-at: a pack has no single time line (each phase has its own); interrupt it instead");
            }
            // Its checkpoints go where it was writing them; one thread by default, as `pack`.
            let control = granula::pack::PackControl { checkpoint: Some(checkpoint), packing: None, checkpoint_every: checkpointing.checkpoint_every, interrupt: Some(&INTERRUPT) };
            pack(out, checkpoint, |progress| granula::pack::resume(checkpoint, threads.unwrap_or(1), &control, progress))
        }
        (JobKind::Run, Some(scene)) => {
            // The flags' times are converted to steps with the time step of the checkpoint's scene.
            let control = checkpointing.control(scene.dt)?;
            let summary = match granula::run::resume(checkpoint, out, threads.unwrap_or(0), &control) {
                Err(granula::run::RunError::Halted(h)) => return Ok(halted(&h)),
                r => r.with_context(|| format!("resuming {}", checkpoint.display()))?,
            };
            println!("{} particles, {} steps (resumed) in {:.3} s of time loop in all pieces; outputs in {}", summary.world.particles.len(), summary.steps, summary.wall_seconds, dir().display());
            Ok(ExitCode::SUCCESS)
        }
        (JobKind::Impact, Some(scene)) => {
            let control = checkpointing.control(scene.dt)?;
            // The checkpoint holds the other options of the stopped run, its lane width among them.
            impact(&dir(), impact_world_options(threads), |world, progress| granula::impact::resume(checkpoint, out, world.threads, &control, progress))
        }
        (kind, None) => anyhow::bail!("{}: a {kind:?} checkpoint without its scene", checkpoint.display()),
    }
}

/// The world options of an impact with `threads` worker threads (default: one per core).
fn impact_world_options(threads: Option<usize>) -> WorldOptions {
    // The impact writes no energy columns: the ledger's pass would be work the outputs never read.
    WorldOptions { energy_ledger: false, threads: threads.unwrap_or(0), ..WorldOptions::default() }
}

/// The `impact` command (and the resumption of one): runs `job` with `world_options` and a
/// progress bar and prints its figures.
fn impact(
    out: &std::path::Path,
    world_options: WorldOptions,
    job: impl FnOnce(WorldOptions, &mut dyn FnMut(u64, u64)) -> Result<serde_json::Value, granula::impact::ImpactError>,
) -> anyhow::Result<ExitCode> {
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {per_sec}  ETA {eta}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut progress = |s: u64, n: u64| {
        if s.is_multiple_of(100) || s == n {
            bar.set_length(n);
            bar.set_position(s);
        }
    };
    let summary = match job(world_options, &mut progress) {
        Err(granula::impact::ImpactError::Halted(h)) => {
            bar.finish_and_clear();
            return Ok(halted(&h));
        }
        r => r.context("impact benchmark")?,
    };
    bar.finish_and_clear();
    let f = |k: &str| summary[k].as_f64().unwrap_or(f64::NAN);
    println!(
        "{} balls, {} steps of {:.3e} s in {:.2} s ({:.3e} particle-steps/s, {} threads)",
        summary["particles"], summary["steps"], f("dt"), f("wall_seconds"), f("particle_steps_per_second"), summary["threads"]
    );
    println!(
        "head force: peak {:.1} kN at {:.1} µs, peak of the 100-step average {:.1} kN at {:.1} µs; impulse {:.3} N·s to 105 µs, {:.3} N·s to 200 µs",
        f("peak_head_force_N") / 1e3,
        f("peak_head_force_time_us"),
        summary["head_force"]["peak_avg100"].as_f64().unwrap_or(f64::NAN) / 1e3,
        summary["head_force"]["peak_avg100_time"].as_f64().unwrap_or(f64::NAN),
        f("impulse_105us_Ns"),
        f("impulse_200us_Ns")
    );
    println!("outputs in {}", out.display());
    Ok(ExitCode::SUCCESS)
}
