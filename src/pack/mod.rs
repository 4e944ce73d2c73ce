//! `granula pack`: forms the benchmark's packing the way the paper did (docs/model.md, "The
//! benchmark scene"; seed paper, section 2) — balls poured into a cylinder under gravity and
//! settled until at rest — and writes it as the packing CSV that `granula impact` reads.
//!
//! # Method
//!
//! The container is an infinite cylinder of inner radius `r` about the z axis (open at the
//! top) on a floor at `z = 0`; gravity points along −z; balls and walls share one material.
//! Each dynamic phase is a [`World`](crate::world::World) built from the previous phase's
//! final state (positions, velocities and spins by ball index).
//!
//! 1. **Pre-placement** ([`PackPhase::Placement`]): the balls are put one by one at uniformly
//!    random positions in the container up to the height `H₀` at which they fill
//!    [`PackOptions::initial_fraction`] of it (random sequential addition, each ball at least
//!    [`PLACEMENT_GAP`]` · R` from every other ball and from the walls): a loose cloud at rest,
//!    about four times as tall as the packing.
//! 2. **Pour** ([`PackPhase::Pour`]): the cloud falls onto the floor under gravity with a
//!    reduced Young's modulus ([`PackOptions::soft_youngs_modulus`], 5e7 Pa), **without
//!    friction** and with a moderate restitution ([`PackOptions::pour_restitution`]).
//!    Frictionless balls slide past each other into a dense random packing (core fraction
//!    ≈ 0.63, where frictional balls jam near 0.60); a dilute cloud, which lands over a
//!    longer time, and some bouncing give a denser pile than a dense cloud or strong
//!    damping (measured on 2000 balls: +0.005 in fraction from `φ₀` = 0.3 to 0.15 and
//!    restitution 0.2 to 0.5). The soft contacts allow a time step 15× longer than steel's.
//!    The pour ends once every ball has had time to land (`t ≥ sqrt(2 H₀/g)`) and the
//!    kinetic energy is below [`PackOptions::pour_kinetic_ratio`]` · E_ref`: the bulk has
//!    settled, while the free surface of a frictionless pile would go on flowing (it has no
//!    angle of repose).
//! 3. **Freeze** ([`PackPhase::Freeze`]): friction ([`PackOptions::friction`]) is switched on
//!    at the same soft stiffness, which stops the flow, and the packing is relaxed to rest
//!    (kinetic energy below [`PackOptions::freeze_kinetic_ratio`]` · E_ref`).
//! 4. **Separation** ([`PackPhase::Separation`]): under the weight of the column the soft
//!    contacts overlap by up to ~1 % of R; at 200 GPa these overlaps would store ~10⁴× more
//!    elastic energy and blow the packing apart. They are removed geometrically by
//!    Gauss–Seidel sweeps that move both balls of each overlapping pair apart along their
//!    line of centres by half the overlap, and push balls out of the floor and the wall,
//!    until the largest overlap is at most [`PackOptions::separation_tolerance`]` · R`
//!    (about the overlap of a ball's weight at 200 GPa). The balls move by micrometres and
//!    the column lengthens by the sum of its soft overlaps, but the sweeps open some
//!    contacts: a few balls are left hanging by up to ~10 µm, and some surface balls lose a
//!    support and slide. Velocities are set to zero.
//! 5. **Settling** ([`PackPhase::Settle`]): with friction, under gravity, until the kinetic
//!    energy is below [`PackOptions::stage_kinetic_ratio`]` · E_ref` and no ball feels an
//!    unbalanced force (contacts and weight) above [`PackOptions::force_tolerance`] of its
//!    weight: the hanging balls drop into place and the sliding ones find a new rest.
//!    Steps 4 and 5 are done first at an intermediate modulus
//!    ([`PackOptions::intermediate_moduli`], 3e9 Pa, where this rearrangement of tens of
//!    milliseconds costs 5× fewer steps than at 200 GPa), then at the real E = 200 GPa, where
//!    the second separation moves the balls only by the ~20× smaller overlaps of 3e9 Pa and
//!    the settling ends at the final thresholds, [`PackOptions::kinetic_ratio`]` · E_ref` and
//!    the same force tolerance: a static packing whose balls sink into their contacts by
//!    the Hertz overlap of their load, ~1e-5 R.
//!
//! In the freeze and the settling the balls are kept from rotating (their angular
//! velocities are set to zero after every step). The contact law has no rolling
//! resistance, so a ball resting in the groove between two others would otherwise roll
//! along it for a long time before it finds a pocket; without spin it can only slide,
//! which friction stops. (A numerical device for reaching rest, like the rolling friction
//! of packing generators; the written packing holds positions only.)
//!
//! Time steps: the shortest Hertz collision ([`PackOptions::dt`]) at the phase's modulus,
//! over [`PackOptions::steps_per_collision`], at the fall speed `sqrt(2 g H₀)` in the pour
//! and the freeze (6.1e-6 s) and at [`PackOptions::settle_speed`] in the settlings
//! (2.4e-6 s at 3e9 Pa, 4.5e-7 s = 0.41 of steel's Rayleigh time at 200 GPa).
//!
//! `E_ref = N m g (2R)` is the energy that lifts every ball by one diameter (7.85e-3 J for
//! the benchmark). The default rest threshold `1e-9 E_ref` (7.9e-12 J, an rms speed of
//! 6e-6 m/s) is 1.5e-15 of the impact's kinetic energy at 160 m/s, and a ball at that speed
//! moves 1e-9 m during the 200 µs of the impact, a tenth of its contact overlap.
//!
//! The written packing is static with friction at 200 GPa. The impact run starts it with
//! zero tangential springs and without gravity; its weight-induced overlaps (~1e-5 R) then
//! relax with an elastic energy ~1e-11 of the impact's.
//!
//! # Fill height and volume fraction
//!
//! The free surface of a random packing is rough, so the height is defined from the
//! horizontal-slab profile of the solid fraction `φ(z)` (each ball's exact volume in slabs
//! of [`PROFILE_SLAB`]` · R` over the container's cross-section `π r²`), smoothed by a moving
//! average over one ball diameter (which removes the layering): the **fill height** `h` is
//! the highest `z` (floor at `z = 0`) where the smoothed profile is half the bulk fraction
//! `φ_b`, its mean over the middle half of the column, `z ∈ [¼, ¾] · z_top` (`z_top`: the
//! highest ball top). The **volume fraction** is `M / (ρ π r² h)` with `M` the total mass.
//! The report also gives `z_top`, `φ_b` and the core fraction (ball volume with centres in
//! `ρ < r − 5R`, `5R < z < h − 5R`, over that volume).
//!
//! # Determinism
//!
//! Every phase is a fixed sequence of floating-point operations on the state: the random
//! numbers come from [`crate::scene::packing::rng`] with the seed, the world's step is bitwise
//! deterministic and independent of its thread count, the spin reset, the separation sweeps
//! and the stopping tests (every [`CHECK_EVERY`] steps, sums in stable-id order) run in a
//! fixed order. So a seed gives the same packing bit for bit on every run of the same build
//! on the same platform; the CSV holds no wall-clock times and no thread count (the JSON
//! report does). Parameters such as the time steps go through `powf`, and the world's
//! damping solve through `ln`/`exp`, whose last bit may differ between C libraries.
//!
//! # Layout
//!
//! The public API and the phase sequence's types are here; [`PackOptions`] and its checks in
//! `options`; the placement in `place`; the dynamic phases (pour, freeze, settlings) in
//! `settle`; the separation in `separate`; the driver that runs the phases in order and
//! checkpoints them in `job`; the measurements and the written files in `report`; the close
//! pairs the placement, the separation and the measurements need, found by the project's
//! neighbour search ([`crate::neighbour::CellSearch`]), in `pairs`.

mod job;
mod options;
mod pairs;
mod place;
mod report;
mod separate;
mod settle;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;

use crate::checkpoint::{fnv1a, CheckpointError, Decoder};
use crate::scene::SceneError;

use job::{PackJob, State};
use options::decode_options;
pub use options::PackOptions;
pub use report::{measure, write_packing, Measures, FILL_HEIGHT_DEFINITION, KINETIC_THRESHOLD_DEFINITION};

/// Smallest distance between surfaces at pre-placement, as a fraction of the radius: no two
/// balls (and no ball and a wall) touch at the start.
pub const PLACEMENT_GAP: f64 = 0.01;
/// Steps between the stopping tests (and progress reports) of the dynamic phases.
pub const CHECK_EVERY: u64 = 100;
/// Thickness of the slabs of the solid-fraction profile, as a fraction of the radius.
pub const PROFILE_SLAB: f64 = 0.05;
/// Largest number of separation sweeps before [`PackError::Separation`].
pub const MAX_SEPARATION_SWEEPS: u64 = 100_000;
/// Random positions tried per ball on average before pre-placement gives up.
pub const MAX_PLACEMENT_TRIES_PER_BALL: usize = 10_000;

/// Why a packing could not be formed or written.
#[derive(Debug, thiserror::Error)]
pub enum PackError {
    /// An option is out of range; `field` names it.
    #[error("pack option `{field}`: {message}")]
    Option {
        /// The [`PackOptions`] field.
        field: &'static str,
        /// What is wrong and the valid range.
        message: String,
    },
    /// Random sequential addition found no free place for a ball.
    #[error(
        "pre-placement placed only {placed} of {count} balls at initial_fraction = {fraction}; \
         lower `initial_fraction` (random sequential addition jams near 0.38)"
    )]
    Placement {
        /// Balls placed.
        placed: usize,
        /// Balls asked for.
        count: usize,
        /// The initial fraction asked for.
        fraction: f64,
    },
    /// A dynamic phase did not come to rest within its longest time.
    #[error(
        "{phase} not at rest after {time} s: kinetic energy {kinetic_energy:e} J (at rest: ≤ {threshold:e} J), \
         largest unbalanced force {force:e} weights (at rest: ≤ {force_tolerance:e}); raise `{field}`"
    )]
    NotSettled {
        /// The phase.
        phase: PackPhase,
        /// The option bounding its duration.
        field: &'static str,
        /// Simulated time reached, s.
        time: f64,
        /// Kinetic energy then, J.
        kinetic_energy: f64,
        /// The threshold, J.
        threshold: f64,
        /// Largest unbalanced force over the weight then.
        force: f64,
        /// Its tolerance.
        force_tolerance: f64,
    },
    /// The separation sweeps did not remove the overlaps.
    #[error("separation: the largest overlap {overlap:e} m is still above {tolerance:e} m after {sweeps} sweeps")]
    Separation {
        /// Largest overlap left, m.
        overlap: f64,
        /// The tolerance, m.
        tolerance: f64,
        /// Sweeps done.
        sweeps: u64,
    },
    /// The state became non-finite (a time step far too long for the options).
    #[error("{phase}: the state became non-finite; raise `steps_per_collision`")]
    Diverged {
        /// The phase.
        phase: PackPhase,
    },
    /// A phase's scene was refused (a bug: valid options give valid scenes).
    #[error("{phase}: scene refused: {source}")]
    Scene {
        /// The phase.
        phase: PackPhase,
        /// The scene error.
        #[source]
        source: SceneError,
    },
    /// A checkpoint could not be written or read.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The pack stopped before its end as its [`PackControl`] asked, with its checkpoint
    /// written.
    #[error("interrupted in the {at}; the state is saved in {}: continue with `granula resume {}`", checkpoint.display(), checkpoint.display())]
    Halted {
        /// Where: the phase and its step or sweep.
        at: String,
        /// The checkpoint written.
        checkpoint: PathBuf,
    },
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
}

/// The phases of [`pack`], in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PackPhase {
    /// Random sequential addition of the loose cloud.
    Placement,
    /// Soft frictionless fall and settling under gravity.
    Pour,
    /// Soft relaxation with friction.
    Freeze,
    /// Geometric removal of the overlaps before settling step k (1, 2, …).
    Separation(u8),
    /// Settling step k with friction at a higher stiffness (the last at the real one).
    Settle(u8),
}

impl std::fmt::Display for PackPhase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            PackPhase::Placement => "placement",
            PackPhase::Pour => "pour",
            PackPhase::Freeze => "freeze",
            PackPhase::Separation(k) => return write!(f, "separation {k}"),
            PackPhase::Settle(k) => return write!(f, "settling {k}"),
        })
    }
}

/// A progress report of [`pack`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackProgress {
    /// The current phase.
    pub phase: PackPhase,
    /// Work done in the phase: balls placed, steps taken or sweeps done.
    pub done: u64,
    /// Upper bound of `done` for the phase (the phase usually ends earlier, when `residual`
    /// falls below `target`).
    pub total: u64,
    /// Simulated time of the phase, s (0 for placement and separation).
    pub time: f64,
    /// What the phase drives down: the kinetic energy (J) in the dynamic phases, the largest
    /// overlap (m) in the separation, 0 in the placement.
    pub residual: f64,
    /// The `residual` that ends the phase (same unit).
    pub target: f64,
    /// Whether the phase has just ended.
    pub finished: bool,
}

/// What one phase did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhaseReport {
    /// The phase.
    pub phase: PackPhase,
    /// Young's modulus, Pa (0 for placement and separation).
    pub youngs_modulus: f64,
    /// Friction coefficient (0 for placement and separation).
    pub friction: f64,
    /// Coefficient of restitution (0 for placement and separation).
    pub restitution: f64,
    /// Steps (dynamic phases), sweeps (separation) or random positions tried (placement).
    pub steps: u64,
    /// Time step, s (0 for placement and separation).
    pub dt: f64,
    /// Simulated time, s.
    pub simulated_time: f64,
    /// Wall-clock time, s.
    pub seconds: f64,
    /// The phase's residual at its end (see [`PackProgress::residual`]).
    pub residual: f64,
    /// The target that ended the phase (see [`PackProgress::target`]).
    pub target: f64,
    /// Largest unbalanced force on a ball at the end over its weight (dynamic phases).
    pub max_unbalanced_force: f64,
    /// Largest ball speed at the end, m/s.
    pub max_speed: f64,
}

/// Measured properties of the written packing.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PackReport {
    /// Balls.
    pub count: usize,
    /// Total mass `Σ 4/3 π R³ ρ`, kg.
    pub mass: f64,
    /// Largest ball–ball or ball–wall overlap over the radius.
    pub max_overlap_over_radius: f64,
    /// Largest ball–ball overlap over the radius.
    pub max_pair_overlap_over_radius: f64,
    /// Largest ball–wall (floor or cylinder) overlap over the radius.
    pub max_wall_overlap_over_radius: f64,
    /// Ball–ball contacts (overlap > 0).
    pub contacts: usize,
    /// Kinetic energy (translational + rotational) at the end, J.
    pub kinetic_energy: f64,
    /// The threshold it is below: `kinetic_ratio · E_ref`, J.
    pub kinetic_threshold: f64,
    /// `E_ref = N m g (2R)`, J.
    pub reference_energy: f64,
    /// Largest ball speed at the end, m/s.
    pub max_speed: f64,
    /// Largest unbalanced force `|F + m g|` on a ball (contacts and weight) over its weight.
    pub max_unbalanced_force: f64,
    /// Fill height `h` (half-bulk-fraction point of the smoothed profile), m.
    pub fill_height: f64,
    /// Highest ball top `max(z + R)`, m.
    pub top_height: f64,
    /// `M / (ρ π r² h)`.
    pub volume_fraction: f64,
    /// Bulk fraction `φ_b` of the profile (mean over `z ∈ [¼, ¾] z_top`, whole cross-section).
    pub bulk_fraction: f64,
    /// Fraction of the core `ρ < r − 5R`, `5R < z < h − 5R` (balls counted by centre).
    pub core_fraction: f64,
    /// Phases in order.
    pub phases: Vec<PhaseReport>,
    /// Wall-clock time of the whole pack, s.
    pub seconds: f64,
}

/// A formed packing: ball centres and radii by ball index, and what was measured.
#[derive(Clone, Debug, PartialEq)]
pub struct Packing {
    /// Centres, m (container axis along z through the origin, floor at z = 0).
    pub positions: Vec<[f64; 3]>,
    /// Radii, m.
    pub radii: Vec<f64>,
    /// The options it was formed with.
    pub options: PackOptions,
    /// Its measured properties.
    pub report: PackReport,
}

/// Forms the packing described by `options`, reporting progress to `progress`.
pub fn pack(options: &PackOptions, progress: &mut dyn FnMut(PackProgress)) -> Result<Packing, PackError> {
    pack_with(options, &PackControl::default(), progress)
}

/// Checkpoints and stops of [`pack_with`] (`granula pack --checkpoint-every T`, SIGINT and
/// SIGTERM in the CLI; see [`crate::internals::job`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct PackControl<'a> {
    /// The checkpoint file; `None`: no checkpoints, and the pack does not stop early.
    pub checkpoint: Option<&'a Path>,
    /// The packing file the CLI writes at the end, recorded in the checkpoint so that
    /// `granula resume` writes it there.
    pub packing: Option<&'a Path>,
    /// Simulated time between checkpoints within a dynamic phase, s (there is also one
    /// after every phase); `None`: a checkpoint only when stopping.
    pub checkpoint_every: Option<f64>,
    /// Stop with a checkpoint at the next point where the pack can be continued exactly:
    /// the end of a block of [`CHECK_EVERY`] steps of a dynamic phase, of a separation
    /// sweep, or of the placement.
    pub interrupt: Option<&'a AtomicBool>,
}

impl PackControl<'_> {
    fn interrupted(&self) -> bool {
        self.checkpoint.is_some() && self.interrupt.is_some_and(|f| f.load(Ordering::Relaxed))
    }
}

/// [`pack`] with checkpoints and stops as `control` says: a stopped pack returns
/// [`PackError::Halted`] after writing its checkpoint; [`resume`] continues it to the same
/// packing, bit for bit.
pub fn pack_with(options: &PackOptions, control: &PackControl<'_>, progress: &mut dyn FnMut(PackProgress)) -> Result<Packing, PackError> {
    options.validate()?;
    let packing = control.packing.map(Path::to_path_buf).unwrap_or_default();
    PackJob { options: options.clone(), packing, phases: Vec::new(), state: State::default(), paused: None, seconds_before: 0.0 }.run(control, progress)
}

/// Continues the pack of the checkpoint at `checkpoint` with `threads` worker threads (the
/// packing does not depend on them); returns the packing and the file the interrupted pack
/// was to write it to.
pub fn resume(checkpoint: &Path, threads: usize, control: &PackControl<'_>, progress: &mut dyn FnMut(PackProgress)) -> Result<(Packing, PathBuf), PackError> {
    let bytes = crate::job::read_file(checkpoint)?;
    let opened = crate::checkpoint::open(&bytes, checkpoint)?;
    let bad = |problem: String| PackError::Checkpoint(crate::job::invalid(checkpoint, problem));
    let mut d = Decoder::new(opened.job);
    crate::job::expect_kind(&mut d, crate::job::JobKind::Pack).map_err(bad)?;
    let at = d.bytes().map_err(bad)?;
    if fnv1a(at) != opened.fingerprint() {
        return Err(bad("the options do not match the fingerprint".into()));
    }
    let options = PackOptions { threads, ..decode_options(&mut Decoder::new(at)).map_err(bad)? };
    options.validate()?;
    let job = PackJob::decode(options, &mut d).map_err(bad)?;
    if !d.finished() {
        return Err(bad("bytes left after the pack's job section".into()));
    }
    let packing = job.packing.clone();
    let control = PackControl { packing: Some(&packing), ..*control };
    Ok((job.run(&control, progress)?, packing.clone()))
}
