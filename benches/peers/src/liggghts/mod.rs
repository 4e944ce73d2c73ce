//! LIGGGHTS 3.8 side by side with granula on the impact benchmark (issue 5, item 4;
//! `benches/peers/liggghts/README.md` documents the command and the measurements).
//!
//! What this module does (one file each: `deck.rs`, `process.rs`, `log.rs`, `granula_run.rs`,
//! `compare.rs`, `one_ball.rs`):
//!
//! - [`write_case`]: an input deck equivalent to a `granula impact` run — the same balls
//!   (radii, positions and velocities written with round-trip precision to a `read_data`
//!   file), the same material, e, μ, Δt, skin and step count, the paper's damping (β formula,
//!   force clipped at zero as in granula: `limitForce on`), and the rod as two STL meshes
//!   written by [`granula::internals::stl`] (head with 0.2 mm cells, shaft), in granula's own frame, so
//!   no coordinate is transformed. The forces on both meshes are printed every step.
//! - [`run`]: runs `liggghts -in deck` serially (one process, one core) and times it.
//! - [`parse_log`]: the `Loop time` line and the timing breakdown (`Pair`, `Neigh`, `Comm`,
//!   `Output`, `Modify`, `Other`) of its log, in either of the two table layouts LAMMPS-based
//!   codes print.
//! - [`compare`] / [`print_comparison`]: both codes' curve metrics
//!   ([`granula::internals::force_curve::metrics`]) with their differences against the targets,
//!   and the wall-clock and contact-stage ratios.
//! - [`one_ball`]: a single ball at 160 m/s onto the head mesh (face, edge or vertex) in
//!   LIGGGHTS and granula against the Hertz peak force and duration.

mod compare;
mod deck;
mod granula_run;
mod log;
mod one_ball;
mod process;

pub use compare::{compare, liggghts_curve, print_comparison, Comparison};
pub use deck::{data_text, deck_text, impact_settings, meshed_length, simulation_box, write_case, Case, DeckSettings};
pub use granula_run::{granula_scene, read_granula, GranulaRun};
pub use log::{parse_forces, parse_log, read_forces, Timing};
pub use one_ball::{aim_direction, one_ball, one_ball_rod, print_one_ball, Aim, OneBall, OneBallSettings};
pub use process::{children_cpu_seconds, parse_process_stat, run, stat_children_cpu_seconds, ProcessTime};

/// Default head cell size, m: the paper's 0.2 mm.
pub const HEAD_CELL: f64 = 0.2e-3;
/// Default axial spacing of the shaft's rings, m (its circumferential spacing is the head's,
/// so its facets are 0.2 mm × 5 mm: smallest angle 2.3°, above LIGGGHTS's `curvature` and its
/// 0.5° warning). LIGGGHTS's cost grows with the facet count whether or not a ball is near.
pub const SHAFT_CELL: f64 = 5e-3;
/// LIGGGHTS's default `curvature` of `fix mesh/surface`, degrees.
pub const DEFAULT_CURVATURE_DEG: f64 = 0.256235;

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
