//! `granula-peers`: LIGGGHTS and LAMMPS side by side with granula on the impact benchmark
//! (`benches/peers/liggghts/README.md`, `benches/peers/lammps/README.md`).
//!
//! `cargo run --release -p granula-peers -- liggghts …` / `-- lammps deck|compare|one-ball …`.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use serde_json::json;

use granula::internals::stl;
use granula_peers::liggghts::{self, files, Aim, OneBallSettings, HEAD_CELL, SHAFT_CELL};
use granula_peers::{lammps, PeerError};

#[derive(Parser)]
#[command(name = "granula-peers", version, about = "LIGGGHTS and LAMMPS side by side with granula on the impact benchmark")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// LIGGGHTS 3.8 side by side: writes an equivalent deck for a `granula impact` run (head
    /// as a 0.2 mm STL mesh), runs it serially and compares the head-force curves and timings;
    /// or, with --one-ball, one ball onto the head mesh against Hertz (benches/peers/liggghts).
    Liggghts(LiggghtsArgs),
    /// LAMMPS (2021, GRANULAR) side by side, the rod exact in both (benches/peers/lammps).
    Lammps {
        #[command(subcommand)]
        command: Lammps,
    },
}

#[derive(Subcommand)]
enum Lammps {
    /// Write WORK/in.impact, the LAMMPS deck of the `granula impact` run in GRANULA_OUT (the
    /// balls are WORK/data.balls, written by `liggghts --deck-only`).
    Deck {
        /// Output directory of a finished `granula impact` run.
        granula_out: PathBuf,
        /// The LAMMPS case directory.
        work: PathBuf,
    },
    /// Compare the axial rod force and the time loops of the run in GRANULA_OUT with the LAMMPS
    /// run in WORK (forces.txt, log.lammps).
    Compare {
        /// Output directory of a finished `granula impact` run.
        granula_out: PathBuf,
        /// The LAMMPS case directory.
        work: PathBuf,
    },
    /// One elastic ball onto a plane and a sphere region in LAMMPS (`lmp`), the wall's E as given
    /// and divided by 1 + ν, against Hertz.
    OneBall {
        /// Directory for the decks and forces.
        work: PathBuf,
    },
}

/// `granula-peers liggghts`: the LIGGGHTS side-by-side command (see the README of
/// `benches/peers/liggghts`).
#[derive(clap::Args, Debug, Clone)]
struct LiggghtsArgs {
    /// Output directory of a finished `granula impact` run (summary.json, head_force.csv);
    /// the deck reproduces that run. Not needed with --one-ball.
    #[arg(long)]
    granula: Option<PathBuf>,
    /// Directory for the LIGGGHTS case (deck, data, meshes, log, forces, comparison.json).
    #[arg(long, default_value = "out/peers/liggghts")]
    work: PathBuf,
    /// The LIGGGHTS executable.
    #[arg(long, default_value = "liggghts")]
    liggghts: PathBuf,
    /// Write the deck, data and meshes only; do not run LIGGGHTS.
    #[arg(long)]
    deck_only: bool,
    /// Do not run LIGGGHTS; compare with the log and forces already in --work.
    #[arg(long)]
    reuse: bool,
    /// The one-ball case instead of the impact: one ball onto a facet, an edge and a vertex
    /// of the head mesh, LIGGGHTS and granula against Hertz.
    #[arg(long)]
    one_ball: bool,
    /// Head mesh cell size, m.
    #[arg(long, default_value_t = HEAD_CELL)]
    head_cell: f64,
    /// Shaft ring spacing along the axis, m.
    #[arg(long, default_value_t = SHAFT_CELL)]
    shaft_cell: f64,
    /// `curvature` of the meshes, degrees (default: LIGGGHTS's own, 0.256°).
    #[arg(long)]
    curvature: Option<f64>,
    /// One-ball only: impact speed, m/s.
    #[arg(long, default_value_t = 160.0)]
    velocity: f64,
    /// One-ball only: time step, s.
    #[arg(long, default_value_t = 1e-8)]
    dt: f64,
    /// One-ball only: restitution (1 = undamped, comparable with Hertz).
    #[arg(long, default_value_t = 1.0)]
    restitution: f64,
    /// One-ball only: polar angle of the aim point from the tip, degrees.
    #[arg(long, default_value_t = 30.0)]
    polar: f64,
}

/// Runs `granula-peers liggghts`; prints the comparison (or the one-ball table).
fn liggghts(args: &LiggghtsArgs) -> Result<(), PeerError> {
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
            results.push(liggghts::one_ball(&args.liggghts, &args.work, &s, aim, !args.deck_only)?);
        }
        let table = liggghts::print_one_ball(&results, &s);
        print!("{table}");
        let p = args.work.join("one_ball.json");
        let v = serde_json::to_string_pretty(&results).map_err(|e| PeerError::Setting(e.to_string()))?;
        stl::write_atomic(&p, |w| writeln!(w, "{v}"))?;
        let p = args.work.join("one_ball.txt");
        stl::write_atomic(&p, |w| w.write_all(table.as_bytes()))?;
        return Ok(());
    }
    let gdir = args.granula.as_deref().ok_or_else(|| PeerError::Setting("--granula DIR (a `granula impact` output) is required".into()))?;
    let g = liggghts::read_granula(gdir)?;
    let (scene, rod) = liggghts::granula_scene(&g, gdir)?;
    if !args.reuse {
        let settings = liggghts::impact_settings(&scene, &rod, args.head_cell, args.shaft_cell, args.curvature);
        let case = liggghts::write_case(&args.work, &scene.particles, &settings)?;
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
        let t = liggghts::run(&args.liggghts, &args.work)?;
        println!("LIGGGHTS finished in {:.1} s ({:.1} s CPU)", t.wall, t.cpu);
    }
    let c = liggghts::compare(&g, rod.axis, &args.work)?;
    let table = liggghts::print_comparison(&c);
    print!("{table}");
    let v = serde_json::to_string_pretty(&json!({ "comparison": c, "head_cell": args.head_cell, "curvature_deg": args.curvature }))
        .map_err(|e| PeerError::Setting(e.to_string()))?;
    stl::write_atomic(&args.work.join("comparison.json"), |w| writeln!(w, "{v}"))?;
    stl::write_atomic(&args.work.join("comparison.txt"), |w| w.write_all(table.as_bytes()))?;
    Ok(())
}

fn main() -> ExitCode {
    // As granula's own CLI: printing to a closed pipe ends the process quietly.
    #[cfg(unix)]
    // SAFETY: restoring a signal's default disposition at start-up, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // The chain of causes on one line, a cause the message already quotes left out.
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

fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    granula::internals::cpu::check().map_err(anyhow::Error::msg)?;
    match cli.command {
        Command::Liggghts(args) => liggghts(&args)?,
        Command::Lammps { command: Lammps::Deck { granula_out, work } } => {
            let path = lammps::write_deck(&granula_out, &work)?;
            println!("wrote {}", path.display());
        }
        Command::Lammps { command: Lammps::Compare { granula_out, work } } => print!("{}", lammps::comparison(&granula_out, &work)?),
        Command::Lammps { command: Lammps::OneBall { work } } => print!("{}", lammps::one_ball(&work)?),
    }
    Ok(())
}
