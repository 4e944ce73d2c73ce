//! `granula pack`: forms the benchmark's packing the way the paper did (MODEL.md, "The
//! benchmark scene"; seed paper, section 2) — balls poured into a cylinder under gravity and
//! settled until at rest — and writes it as the packing CSV that `granula impact` reads.
//!
//! # Method
//!
//! The container is an infinite cylinder of inner radius `r` about the z axis (open at the
//! top) on a floor at `z = 0`; gravity points along −z; balls and walls share one material.
//! Each dynamic phase is a [`World`] built from the previous phase's final state (positions,
//! velocities and spins by ball index).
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
//! numbers come from [`crate::packing::rng`] with the seed, the world's step is bitwise
//! deterministic and independent of its thread count, the spin reset, the separation sweeps
//! and the stopping tests (every [`CHECK_EVERY`] steps, sums in stable-id order) run in a
//! fixed order. So a seed gives the same packing bit for bit on every run of the same build
//! on the same platform; the CSV holds no wall-clock times and no thread count (the JSON
//! report does). Parameters such as the time steps go through `powf`, and the world's
//! damping solve through `ln`/`exp`, whose last bit may differ between C libraries.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use std::sync::atomic::{AtomicBool, Ordering};

use crate::checkpoint::{fnv1a, CheckpointError, Decoder, Encoder};
use crate::kernels::material::{effective_youngs_modulus, sphere_mass};
use crate::packing::{rng, uniform};
use crate::scales::{rayleigh_time, HertzCollision};
use crate::scene::{Material, ParticleSpec, Scene, SceneError, WallKind};
use crate::world::{World, WorldOptions};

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

/// How the packing is formed. Every field has the benchmark's value by default (SI units).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PackOptions {
    /// Number of balls (12 243: 400 g of 2 mm steel balls, MODEL.md).
    pub count: usize,
    /// Ball radius, m (1e-3).
    pub radius: f64,
    /// Inner radius of the container, m (27.25e-3: inner diameter 54.5 mm).
    pub container_radius: f64,
    /// Young's modulus of the written packing, Pa (steel, 200e9).
    pub youngs_modulus: f64,
    /// Poisson's ratio (0.3).
    pub poisson_ratio: f64,
    /// Density, kg/m³ (7800).
    pub density: f64,
    /// Gravitational acceleration, m/s², along −z (9.81).
    pub gravity: f64,
    /// Seed of the pre-placement.
    pub seed: u64,
    /// Solid fraction of the loose pre-placed cloud, of the container volume below its top
    /// `H₀` (0.15: a cloud about four times as tall as the packing; random sequential
    /// addition cannot go much above 0.35).
    pub initial_fraction: f64,
    /// Young's modulus of the pour and the freeze, Pa (5e7).
    pub soft_youngs_modulus: f64,
    /// Coefficient of restitution of the pour, ball–ball and ball–wall (0.5): the pile
    /// keeps some agitation while it forms, which lets it rearrange into a denser packing
    /// than a strongly damped pour.
    pub pour_restitution: f64,
    /// Coefficient of restitution of the freeze and the settlings (0.2), which damps them
    /// quickly.
    pub restitution: f64,
    /// Friction coefficient of the freeze and the settlings, ball–ball and ball–wall (0.3,
    /// the benchmark's); the pour is frictionless.
    pub friction: f64,
    /// Steps per shortest Hertz collision that set the time steps ([`PackOptions::dt`], 25).
    pub steps_per_collision: f64,
    /// Collision speed that sets the time step of the settlings, m/s (0.05): the balls there
    /// fall at most through the gaps the separation leaves, up to a few tens of µm
    /// (0.02 m/s after 20 µm), or slide off a lost support.
    pub settle_speed: f64,
    /// The pour ends when the kinetic energy is below this times `E_ref` (2e-3).
    pub pour_kinetic_ratio: f64,
    /// The freeze ends when the kinetic energy is below this times `E_ref` (1e-7).
    pub freeze_kinetic_ratio: f64,
    /// The written packing (the last settling) has a kinetic energy below this times `E_ref`
    /// (1e-9).
    pub kinetic_ratio: f64,
    /// At the end of every settling no ball feels an unbalanced force (contacts and weight)
    /// above this times its weight (1e-2).
    pub force_tolerance: f64,
    /// Largest overlap left by a separation, as a fraction of the radius (1e-5, about the
    /// overlap of a ball's weight at 200 GPa).
    pub separation_tolerance: f64,
    /// Longest simulated pour, s (1); beyond it [`PackError::NotSettled`].
    pub max_pour_time: f64,
    /// Longest simulated freeze, s (0.5).
    pub max_freeze_time: f64,
    /// Young's moduli of the settling steps before the real one, Pa (`vec![3e9]`); each is preceded
    /// by a separation (module docs, steps 4 and 5).
    pub intermediate_moduli: Vec<f64>,
    /// A settling step before the last ends when the kinetic energy is below this times
    /// `E_ref` (1e-8) and the unbalanced forces are below `force_tolerance`.
    pub stage_kinetic_ratio: f64,
    /// Longest simulated settling step, s (0.1).
    pub max_settle_time: f64,
    /// Worker threads of the worlds (0: one per core). The packing does not depend on it.
    pub threads: usize,
}

impl Default for PackOptions {
    fn default() -> Self {
        PackOptions {
            count: 12_243,
            radius: 1e-3,
            container_radius: 27.25e-3,
            youngs_modulus: 200e9,
            poisson_ratio: 0.3,
            density: 7800.0,
            gravity: 9.81,
            seed: 1,
            initial_fraction: 0.15,
            soft_youngs_modulus: 5e7,
            pour_restitution: 0.5,
            restitution: 0.2,
            friction: 0.3,
            steps_per_collision: 25.0,
            settle_speed: 0.05,
            pour_kinetic_ratio: 2e-3,
            freeze_kinetic_ratio: 1e-7,
            kinetic_ratio: 1e-9,
            force_tolerance: 1e-2,
            separation_tolerance: 1e-5,
            max_pour_time: 1.0,
            max_freeze_time: 0.5,
            intermediate_moduli: vec![3e9],
            stage_kinetic_ratio: 1e-8,
            max_settle_time: 0.1,
            threads: 1,
        }
    }
}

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

impl PackOptions {
    /// Checks every option; the error names the field and the valid range.
    pub fn validate(&self) -> Result<(), PackError> {
        let bad = |field: &'static str, message: String| Err(PackError::Option { field, message });
        let positive = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                bad(field, format!("{v} must be a finite number > 0 (SI units)"))
            }
        };
        if self.count == 0 {
            return bad("count", "0 balls; give at least 1".into());
        }
        if self.count > u32::MAX as usize / 2 {
            return bad("count", format!("{} balls is more than the world can index", self.count));
        }
        positive("radius", self.radius)?;
        positive("container_radius", self.container_radius)?;
        if self.container_radius <= 2.0 * self.radius * (1.0 + PLACEMENT_GAP) {
            return bad(
                "container_radius",
                format!("{} m is too narrow for balls of radius {} m (needs > 2.02 R)", self.container_radius, self.radius),
            );
        }
        positive("youngs_modulus", self.youngs_modulus)?;
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return bad("poisson_ratio", format!("{} is outside the physical range −1 < ν < 0.5", self.poisson_ratio));
        }
        positive("density", self.density)?;
        positive("gravity", self.gravity)?;
        if !(self.initial_fraction > 0.0 && self.initial_fraction <= 0.35) {
            return bad("initial_fraction", format!("{} is outside (0, 0.35]", self.initial_fraction));
        }
        positive("soft_youngs_modulus", self.soft_youngs_modulus)?;
        if self.soft_youngs_modulus > self.youngs_modulus {
            return bad(
                "soft_youngs_modulus",
                format!("{} Pa is stiffer than youngs_modulus = {} Pa", self.soft_youngs_modulus, self.youngs_modulus),
            );
        }
        if !(self.pour_restitution > 0.0 && self.pour_restitution <= 1.0) {
            return bad("pour_restitution", format!("{} is outside (0, 1]", self.pour_restitution));
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return bad("restitution", format!("{} is outside (0, 1]", self.restitution));
        }
        if !(self.friction.is_finite() && self.friction >= 0.0) {
            return bad("friction", format!("{} must be a finite coefficient ≥ 0", self.friction));
        }
        if !(self.steps_per_collision.is_finite() && self.steps_per_collision >= 10.0) {
            return bad("steps_per_collision", format!("{} must be ≥ 10", self.steps_per_collision));
        }
        positive("settle_speed", self.settle_speed)?;
        positive("stage_kinetic_ratio", self.stage_kinetic_ratio)?;
        let mut below = self.soft_youngs_modulus;
        for &e in &self.intermediate_moduli {
            if !(e.is_finite() && e > below && e < self.youngs_modulus) {
                return bad(
                    "intermediate_moduli",
                    format!("{e} Pa: the moduli must rise strictly from soft_youngs_modulus to youngs_modulus"),
                );
            }
            below = e;
        }
        positive("pour_kinetic_ratio", self.pour_kinetic_ratio)?;
        positive("freeze_kinetic_ratio", self.freeze_kinetic_ratio)?;
        positive("kinetic_ratio", self.kinetic_ratio)?;
        positive("force_tolerance", self.force_tolerance)?;
        if !(self.separation_tolerance > 0.0 && self.separation_tolerance <= 1e-4) {
            return bad("separation_tolerance", format!("{} is outside (0, 1e-4]", self.separation_tolerance));
        }
        positive("max_pour_time", self.max_pour_time)?;
        positive("max_freeze_time", self.max_freeze_time)?;
        positive("max_settle_time", self.max_settle_time)?;
        Ok(())
    }

    /// Mass of one ball, kg.
    pub fn ball_mass(&self) -> f64 {
        sphere_mass(self.radius, self.density)
    }

    /// `E_ref = N m g (2R)`, J: the energy that lifts every ball by one diameter.
    pub fn reference_energy(&self) -> f64 {
        self.count as f64 * self.ball_mass() * self.gravity * 2.0 * self.radius
    }

    /// Height `H₀ = N V / (φ₀ π r²)` of the pre-placed cloud, m.
    pub fn initial_height(&self) -> f64 {
        let v = 4.0 / 3.0 * std::f64::consts::PI * self.radius.powi(3);
        self.count as f64 * v / (self.initial_fraction * std::f64::consts::PI * self.container_radius * self.container_radius)
    }

    /// Largest fall speed of the pour, `sqrt(2 g H₀)`, m/s.
    pub fn fall_speed(&self) -> f64 {
        (2.0 * self.gravity * self.initial_height()).sqrt()
    }

    /// Time step at Young's modulus `e` (Pa) for collisions at up to `speed` (m/s), s: the
    /// shortest Hertz collision (ball–ball or ball–wall, MODEL.md
    /// `t_c ≈ 2.868 (m*²/(R* Y*² v))^(1/5)`) over `steps_per_collision`.
    ///
    /// The pour and the freeze use the fall speed (4.1e-6 s at 5e7 Pa), the final settling
    /// [`PackOptions::settle_speed`] (4.5e-7 s = 0.41 t_Rayleigh at 200 GPa). Near rest the
    /// fastest motion is a contact vibration: for steel at the largest overlap allowed in the
    /// written packing, 1e-4 R, a pair has `k_n = 4/3 Y* sqrt(R* δ) ≈ 1.0e6 N/m` and
    /// `ω = sqrt(k_n/m*) ≈ 2.5e5 rad/s`, so ωΔt = 0.11, far inside velocity Verlet's limit
    /// ωΔt < 2 even for a ball with twelve such contacts.
    pub fn dt(&self, e: f64, speed: f64) -> f64 {
        let y = effective_youngs_modulus(e, self.poisson_ratio, e, self.poisson_ratio);
        let m = self.ball_mass();
        let pair = HertzCollision::new(0.5 * self.radius, 0.5 * m, y, speed).duration;
        let wall = HertzCollision::new(self.radius, m, y, speed).duration;
        pair.min(wall) / self.steps_per_collision
    }

    /// The Young's moduli of the settling steps: the intermediate ones, then the real one, Pa.
    pub fn settle_moduli(&self) -> Vec<f64> {
        let mut m = self.intermediate_moduli.clone();
        m.push(self.youngs_modulus);
        m
    }

    /// Rayleigh time of a ball at Young's modulus `e` (Pa), s (for the report).
    pub fn rayleigh_time(&self, e: f64) -> f64 {
        rayleigh_time(self.radius, self.density, e, self.poisson_ratio)
    }
}

/// The state carried from one phase to the next, by ball index (stable id).
#[derive(Default)]
struct State {
    position: Vec<[f64; 3]>,
    velocity: Vec<[f64; 3]>,
    spin: Vec<[f64; 3]>,
}

/// Forms the packing described by `options`, reporting progress to `progress`.
pub fn pack(options: &PackOptions, progress: &mut dyn FnMut(PackProgress)) -> Result<Packing, PackError> {
    pack_with(options, &PackControl::default(), progress)
}

/// Checkpoints and stops of [`pack_with`] (`granula pack --checkpoint-every T`, SIGINT and
/// SIGTERM in the CLI; see [`crate::job`]).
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

/// A phase stopped before its end, to be continued.
enum Paused {
    /// A dynamic phase: its world (the phase's scene is rebuilt from the state at its start,
    /// which the phase leaves untouched until it ends).
    Settle(Box<World>),
    /// A separation: its sweep bookkeeping (the positions are the state's).
    Separation(Sweeps),
}

/// What a phase ended with.
enum PhaseEnd {
    Done(PhaseReport),
    /// Stopped within the phase, with its wall-clock seconds so far; `true`: to halt the
    /// pack, `false`: for a periodic checkpoint.
    Paused(Paused, f64, bool),
}

/// The loop state of a separation between sweeps.
struct Sweeps {
    pairs: Vec<(u32, u32)>,
    moved: Vec<f64>,
    rebuild: bool,
    sweeps: u64,
}

/// A pack in progress.
struct PackJob {
    options: PackOptions,
    packing: PathBuf,
    /// The phases done, in order.
    phases: Vec<PhaseReport>,
    /// The state after them (during a separation: its current positions).
    state: State,
    /// The phase in progress, if stopped within it, and its wall-clock seconds so far.
    paused: Option<(Paused, f64)>,
    /// Wall-clock seconds of the pieces before this one.
    seconds_before: f64,
}

/// The phases of a pack of `o`, in order: placement, pour, freeze, then a separation and a
/// settling per modulus of [`PackOptions::settle_moduli`].
fn phases(o: &PackOptions) -> Vec<PackPhase> {
    let mut v = vec![PackPhase::Placement, PackPhase::Pour, PackPhase::Freeze];
    for k in 0..o.settle_moduli().len() {
        v.push(PackPhase::Separation(k as u8 + 1));
        v.push(PackPhase::Settle(k as u8 + 1));
    }
    v
}

/// The dynamic phase `phase` (pour, freeze or a settling) of a pack of `o`.
fn settle_phase(o: &PackOptions, phase: PackPhase) -> Settle {
    let e_ref = o.reference_energy();
    match phase {
        // Soft and frictionless, from rest, until landed and nearly at rest.
        PackPhase::Pour => Settle {
            phase,
            youngs_modulus: o.soft_youngs_modulus,
            friction: 0.0,
            restitution: o.pour_restitution,
            gravity: o.gravity,
            speed: o.fall_speed(),
            min_time: (2.0 * o.initial_height() / o.gravity).sqrt(),
            max_time: o.max_pour_time,
            field: "max_pour_time",
            threshold: o.pour_kinetic_ratio * e_ref,
            force_tolerance: f64::INFINITY,
        },
        // Friction on, same stiffness, to rest.
        PackPhase::Freeze => Settle {
            phase,
            youngs_modulus: o.soft_youngs_modulus,
            friction: o.friction,
            restitution: o.restitution,
            gravity: o.gravity,
            speed: o.fall_speed(),
            min_time: 0.0,
            max_time: o.max_freeze_time,
            field: "max_freeze_time",
            threshold: o.freeze_kinetic_ratio * e_ref,
            force_tolerance: f64::INFINITY,
        },
        // Settling with friction at each stiffness of the ladder, the last the real one
        // with the final thresholds.
        _ => {
            let moduli = o.settle_moduli();
            let stage = match phase {
                PackPhase::Settle(k) => usize::from(k).clamp(1, moduli.len()),
                _ => 1,
            };
            Settle {
                phase,
                youngs_modulus: moduli[stage - 1],
                friction: o.friction,
                restitution: o.restitution,
                gravity: o.gravity,
                speed: o.settle_speed,
                min_time: 0.0,
                max_time: o.max_settle_time,
                field: "max_settle_time",
                threshold: if stage == moduli.len() { o.kinetic_ratio * e_ref } else { o.stage_kinetic_ratio * e_ref },
                force_tolerance: o.force_tolerance,
            }
        }
    }
}

impl PackJob {
    fn run(mut self, control: &PackControl<'_>, progress: &mut dyn FnMut(PackProgress)) -> Result<Packing, PackError> {
        let start = Instant::now();
        let o = self.options.clone();
        let sequence = phases(&o);
        while self.phases.len() < sequence.len() {
            let phase = sequence[self.phases.len()];
            let (paused, seconds) = match self.paused.take() {
                Some((p, s)) => (Some(p), s),
                None => (None, 0.0),
            };
            let end = match phase {
                PackPhase::Placement => {
                    let t = Instant::now();
                    let (position, tries) = place(&o, progress)?;
                    let n = position.len();
                    self.state = State { position, velocity: vec![[0.0; 3]; n], spin: vec![[0.0; 3]; n] };
                    PhaseEnd::Done(PhaseReport {
                        phase,
                        youngs_modulus: 0.0,
                        friction: 0.0,
                        restitution: 0.0,
                        steps: tries,
                        dt: 0.0,
                        simulated_time: 0.0,
                        seconds: t.elapsed().as_secs_f64(),
                        residual: 0.0,
                        target: 0.0,
                        max_unbalanced_force: f64::NAN,
                        max_speed: 0.0,
                    })
                }
                PackPhase::Separation(stage) => {
                    let sweeps = match paused {
                        Some(Paused::Separation(s)) => Some(s),
                        _ => None,
                    };
                    separate(&o, stage, &mut self.state, sweeps, seconds, control, progress)?
                }
                _ => {
                    let world = match paused {
                        Some(Paused::Settle(w)) => Some(w),
                        _ => None,
                    };
                    settle(&o, &settle_phase(&o, phase), &mut self.state, world, seconds, control, progress)?
                }
            };
            let halt = match end {
                PhaseEnd::Done(report) => {
                    self.phases.push(report);
                    control.interrupted() && self.phases.len() < sequence.len()
                }
                PhaseEnd::Paused(p, seconds, halt) => {
                    self.paused = Some((p, seconds));
                    halt
                }
            };
            if let Some(path) = control.checkpoint.filter(|_| halt || control.checkpoint_every.is_some()) {
                if self.phases.len() < sequence.len() {
                    crate::checkpoint::write_bytes(path, &self.to_bytes(self.seconds_before + start.elapsed().as_secs_f64()))?;
                }
                if halt {
                    let at = match &self.paused {
                        Some((Paused::Settle(w), _)) => format!("{phase} at step {}", w.steps()),
                        Some((Paused::Separation(s), _)) => format!("{phase} at sweep {}", s.sweeps),
                        None => format!("after the {phase}"),
                    };
                    return Err(PackError::Halted { at, checkpoint: path.to_path_buf() });
                }
            }
        }
        let o = &self.options;
        let n = self.state.position.len();
        // The last settling's end: kinetic energy, largest speed, largest unbalanced force.
        let last = self.phases.last().map_or((0.0, 0.0, 0.0), |r| (r.residual, r.max_speed, r.max_unbalanced_force));
        let (kinetic_energy, max_speed, unbalanced_force) = last;
        let radii = vec![o.radius; n];
        let m = measure(&self.state.position, &radii, o.container_radius, o.density);
        let report = PackReport {
            count: n,
            mass: m.mass,
            max_overlap_over_radius: m.max_pair_overlap.max(m.max_wall_overlap) / o.radius,
            max_pair_overlap_over_radius: m.max_pair_overlap / o.radius,
            max_wall_overlap_over_radius: m.max_wall_overlap / o.radius,
            contacts: m.contacts,
            kinetic_energy,
            kinetic_threshold: o.kinetic_ratio * o.reference_energy(),
            reference_energy: o.reference_energy(),
            max_speed,
            max_unbalanced_force: unbalanced_force,
            fill_height: m.fill_height,
            top_height: m.top_height,
            volume_fraction: m.volume_fraction,
            bulk_fraction: m.bulk_fraction,
            core_fraction: m.core_fraction,
            phases: self.phases,
            seconds: self.seconds_before + start.elapsed().as_secs_f64(),
        };
        Ok(Packing { positions: self.state.position, radii, options: self.options, report })
    }

    /// The checkpoint of the pack: kind, options (their hash is the fingerprint), output,
    /// phases done, state, the phase in progress, and `seconds` of wall-clock time so far.
    fn to_bytes(&self, seconds: f64) -> Vec<u8> {
        let mut options = Encoder::default();
        encode_options(&mut options, &self.options);
        let mut e = Encoder::default();
        crate::job::JobKind::Pack.encode(&mut e);
        e.bytes(&options.0);
        e.str(&self.packing.to_string_lossy());
        e.u64(self.phases.len() as u64);
        for r in &self.phases {
            let (code, stage) = match r.phase {
                PackPhase::Placement => (0, 0),
                PackPhase::Pour => (1, 0),
                PackPhase::Freeze => (2, 0),
                PackPhase::Separation(k) => (3, k),
                PackPhase::Settle(k) => (4, k),
            };
            e.u64(code);
            e.u64(u64::from(stage));
            e.u64(r.steps);
            [r.youngs_modulus, r.friction, r.restitution, r.dt, r.simulated_time, r.seconds, r.residual, r.target, r.max_unbalanced_force, r.max_speed]
                .into_iter()
                .for_each(|x| e.f64(x));
        }
        for v in [&self.state.position, &self.state.velocity, &self.state.spin] {
            e.vec3s(v);
        }
        match &self.paused {
            None => e.u64(0),
            Some((Paused::Settle(world), seconds)) => {
                e.u64(1);
                let phase = phases(&self.options)[self.phases.len()];
                let scene = settle_scene(&self.options, &settle_phase(&self.options, phase), &self.state);
                e.bytes(&crate::checkpoint::to_bytes(world, &scene));
                e.f64(*seconds);
            }
            Some((Paused::Separation(s), seconds)) => {
                e.u64(2);
                e.u32s(&s.pairs.iter().map(|p| p.0).collect::<Vec<_>>());
                e.u32s(&s.pairs.iter().map(|p| p.1).collect::<Vec<_>>());
                e.f64s(&s.moved);
                e.bool(s.rebuild);
                e.u64(s.sweeps);
                e.f64(*seconds);
            }
        }
        e.f64(seconds);
        crate::checkpoint::seal(fnv1a(&options.0), &e.0, &[])
    }

    /// The pack of `options` in the progress `d` holds (what [`PackJob::to_bytes`] wrote
    /// after the options).
    fn decode(options: PackOptions, d: &mut Decoder<'_>) -> Result<PackJob, String> {
        let packing = PathBuf::from(d.str()?);
        let sequence = phases(&options);
        let done = d.count(13 * 8)?;
        if done >= sequence.len() {
            return Err(format!("{done} phases done of {}: nothing to resume", sequence.len()));
        }
        let mut reports = Vec::with_capacity(done);
        for expected in &sequence[..done] {
            let (code, stage, steps) = (d.u64()?, d.u64()?, d.u64()?);
            let phase = match (code, u8::try_from(stage)) {
                (0, Ok(0)) => PackPhase::Placement,
                (1, Ok(0)) => PackPhase::Pour,
                (2, Ok(0)) => PackPhase::Freeze,
                (3, Ok(k)) => PackPhase::Separation(k),
                (4, Ok(k)) => PackPhase::Settle(k),
                _ => return Err(format!("unknown phase {code}/{stage}")),
            };
            if phase != *expected {
                return Err(format!("phase {phase} where {expected} was due"));
            }
            let [youngs_modulus, friction, restitution, dt, simulated_time, seconds, residual, target, max_unbalanced_force, max_speed] =
                [d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?, d.f64()?];
            reports.push(PhaseReport { phase, youngs_modulus, friction, restitution, steps, dt, simulated_time, seconds, residual, target, max_unbalanced_force, max_speed });
        }
        let state = State { position: d.vec3s()?, velocity: d.vec3s()?, spin: d.vec3s()? };
        let n = if done == 0 { 0 } else { options.count };
        let finite = |v: &[[f64; 3]]| v.iter().flatten().all(|x| x.is_finite());
        if state.position.len() != n || state.velocity.len() != n || state.spin.len() != n {
            return Err(format!("the state holds {} balls, the pack has {n}", state.position.len()));
        }
        if !(finite(&state.position) && finite(&state.velocity) && finite(&state.spin)) {
            return Err("the state holds a non-finite number".into());
        }
        let phase = sequence[done];
        let paused = match d.u64()? {
            0 => None,
            1 if matches!(phase, PackPhase::Pour | PackPhase::Freeze | PackPhase::Settle(_)) => {
                let bytes = d.bytes()?;
                let scene = settle_scene(&options, &settle_phase(&options, phase), &state);
                let world_options = WorldOptions { threads: options.threads, energy_ledger: false, ..WorldOptions::default() };
                let world = crate::checkpoint::from_bytes(bytes, &scene, world_options, Path::new("the phase's world")).map_err(|e| e.to_string())?;
                Some((Paused::Settle(Box::new(world)), d.f64()?))
            }
            2 if matches!(phase, PackPhase::Separation(_)) => {
                let (first, second, moved) = (d.u32s()?, d.u32s()?, d.f64s()?);
                if first.len() != second.len() || moved.len() != n || first.iter().chain(&second).any(|&k| k as usize >= n) {
                    return Err("the separation's pairs or displacements do not match the balls".into());
                }
                let sweeps = Sweeps { pairs: first.into_iter().zip(second).collect(), moved, rebuild: d.bool()?, sweeps: d.u64()? };
                Some((Paused::Separation(sweeps), d.f64()?))
            }
            k => return Err(format!("in-phase state {k} for the phase {phase}")),
        };
        let seconds_before = d.f64()?;
        Ok(PackJob { options, packing, phases: reports, state, paused, seconds_before })
    }
}

/// Writes the options that shape the packing (every field but the thread count).
fn encode_options(e: &mut Encoder, o: &PackOptions) {
    e.u64(o.count as u64);
    e.u64(o.seed);
    for x in [
        o.radius, o.container_radius, o.youngs_modulus, o.poisson_ratio, o.density, o.gravity, o.initial_fraction, o.soft_youngs_modulus,
        o.pour_restitution, o.restitution, o.friction, o.steps_per_collision, o.settle_speed, o.pour_kinetic_ratio, o.freeze_kinetic_ratio,
        o.kinetic_ratio, o.force_tolerance, o.separation_tolerance, o.max_pour_time, o.max_freeze_time, o.stage_kinetic_ratio, o.max_settle_time,
    ] {
        e.f64(x);
    }
    e.f64s(&o.intermediate_moduli);
}

/// Reads what [`encode_options`] wrote (one thread).
fn decode_options(d: &mut Decoder<'_>) -> Result<PackOptions, String> {
    let count = usize::try_from(d.u64()?).map_err(|_| "a ball count beyond this machine's".to_string())?;
    let seed = d.u64()?;
    let mut f = [0.0; 22];
    for x in &mut f {
        *x = d.f64()?;
    }
    let [radius, container_radius, youngs_modulus, poisson_ratio, density, gravity, initial_fraction, soft_youngs_modulus, pour_restitution, restitution, friction, steps_per_collision, settle_speed, pour_kinetic_ratio, freeze_kinetic_ratio, kinetic_ratio, force_tolerance, separation_tolerance, max_pour_time, max_freeze_time, stage_kinetic_ratio, max_settle_time] =
        f;
    let intermediate_moduli = d.f64s()?;
    if !d.finished() {
        return Err("bytes left after the pack options".into());
    }
    Ok(PackOptions {
        count,
        radius,
        container_radius,
        youngs_modulus,
        poisson_ratio,
        density,
        gravity,
        seed,
        initial_fraction,
        soft_youngs_modulus,
        pour_restitution,
        restitution,
        friction,
        steps_per_collision,
        settle_speed,
        pour_kinetic_ratio,
        freeze_kinetic_ratio,
        kinetic_ratio,
        force_tolerance,
        separation_tolerance,
        max_pour_time,
        max_freeze_time,
        intermediate_moduli,
        stage_kinetic_ratio,
        max_settle_time,
        threads: 1,
    })
}

/// One dynamic phase: a settling under gravity in the container.
struct Settle {
    phase: PackPhase,
    /// Young's modulus of balls and walls, Pa.
    youngs_modulus: f64,
    /// Friction coefficient.
    friction: f64,
    /// Coefficient of restitution.
    restitution: f64,
    /// Gravitational acceleration along −z, m/s².
    gravity: f64,
    /// Collision speed that sets the time step ([`PackOptions::dt`]), m/s.
    speed: f64,
    /// The stopping test is not applied before this simulated time, s.
    min_time: f64,
    /// Longest simulated time, s, and the option that sets it.
    max_time: f64,
    field: &'static str,
    /// Kinetic energy at rest, J.
    threshold: f64,
    /// Largest unbalanced force at rest over a ball's weight.
    force_tolerance: f64,
}

/// Runs the phase `s` from `state` until the simulated time is at least `s.min_time`, the
/// kinetic energy at most `s.threshold` and the largest unbalanced force at most
/// `s.force_tolerance` weights (tested every [`CHECK_EVERY`] steps, not at the start: a
/// phase may start at rest but out of equilibrium), and writes the final state back.
/// Returns the phase report and the final kinetic energy (J), largest speed (m/s) and
/// largest unbalanced force over the weight.
///
/// `resumed`: the phase's world where a checkpoint left it (and the phase's wall-clock
/// seconds before). The phase stops early, returning [`PhaseEnd::Paused`], after a block of
/// steps during which `control`'s interrupt was raised or which passed a multiple of its
/// `checkpoint_every`.
fn settle(
    o: &PackOptions,
    s: &Settle,
    state: &mut State,
    resumed: Option<Box<World>>,
    seconds_before: f64,
    control: &PackControl<'_>,
    progress: &mut dyn FnMut(PackProgress),
) -> Result<PhaseEnd, PackError> {
    let t0 = Instant::now();
    let phase = s.phase;
    let dt = o.dt(s.youngs_modulus, s.speed);
    let scene = settle_scene(o, s, state);
    let mut world = match resumed {
        Some(world) => world,
        None => {
            if phase != PackPhase::Freeze {
                scene.validate().map_err(|source| PackError::Scene { phase, source })?;
            } else {
                // The freeze starts from the pour's soft contacts, which overlap by up to a few per
                // cent of R under the weight of the column, by design, while scenes refuse initial
                // overlaps above MAX_INITIAL_OVERLAP (a guard against mistakes in scene files). So
                // its settings are validated with one ball, and the state is checked to be finite.
                let mut probe = scene.clone();
                probe.particles.truncate(1);
                probe.validate().map_err(|source| PackError::Scene { phase, source })?;
                let finite = |v: &[[f64; 3]]| v.iter().all(|a| a.iter().all(|x| x.is_finite()));
                if !(finite(&state.position) && finite(&state.velocity) && finite(&state.spin)) {
                    return Err(PackError::Diverged { phase });
                }
            }
            let options = WorldOptions { threads: o.threads, energy_ledger: false, ..WorldOptions::default() };
            Box::new(World::with_options(&scene, options))
        }
    };
    let max_steps = (s.max_time / dt).ceil() as u64;
    let (mut ke, mut vmax) = kinetic(&world);
    let mut force = unbalanced(&world, s.gravity);
    loop {
        let steps = world.steps();
        let done = steps > 0 && world.time() >= s.min_time && ke <= s.threshold && force <= s.force_tolerance;
        progress(PackProgress {
            phase,
            done: steps,
            total: max_steps,
            time: world.time(),
            residual: ke,
            target: s.threshold,
            finished: done,
        });
        if done {
            break;
        }
        if steps >= max_steps {
            return Err(PackError::NotSettled {
                phase,
                field: s.field,
                time: world.time(),
                kinetic_energy: ke,
                threshold: s.threshold,
                force,
                force_tolerance: s.force_tolerance,
            });
        }
        let before = world.time();
        for _ in 0..CHECK_EVERY {
            world.step();
            if s.friction > 0.0 {
                stop_spins(&mut world);
            }
        }
        (ke, vmax) = kinetic(&world);
        force = unbalanced(&world, s.gravity);
        if !(ke.is_finite() && force.is_finite()) {
            return Err(PackError::Diverged { phase });
        }
        if control.interrupted() {
            return Ok(PhaseEnd::Paused(Paused::Settle(world), seconds_before + t0.elapsed().as_secs_f64(), true));
        }
        if let Some(every) = control.checkpoint_every.filter(|_| control.checkpoint.is_some()) {
            if (world.time() / every).floor() > (before / every).floor() {
                return Ok(PhaseEnd::Paused(Paused::Settle(world), seconds_before + t0.elapsed().as_secs_f64(), false));
            }
        }
    }
    let p = &world.particles;
    for k in 0..p.len() {
        let id = p.id[k] as usize;
        state.position[id] = [p.x[k], p.y[k], p.z[k]];
        state.velocity[id] = [p.vx[k], p.vy[k], p.vz[k]];
        state.spin[id] = [p.wx[k], p.wy[k], p.wz[k]];
    }
    Ok(PhaseEnd::Done(PhaseReport {
        phase,
        youngs_modulus: s.youngs_modulus,
        friction: s.friction,
        restitution: s.restitution,
        steps: world.steps(),
        dt,
        simulated_time: world.time(),
        seconds: seconds_before + t0.elapsed().as_secs_f64(),
        residual: ke,
        target: s.threshold,
        max_unbalanced_force: force,
        max_speed: vmax,
    }))
}

/// The scene of the dynamic phase `s` from `state` (the balls, the container of the balls'
/// material).
fn settle_scene(o: &PackOptions, s: &Settle, state: &State) -> Scene {
    let dt = o.dt(s.youngs_modulus, s.speed);
    let material = Material::new("ball", s.youngs_modulus, o.poisson_ratio, o.density, s.restitution, s.friction);
    let mut scene = Scene::new(dt, s.max_time, vec![material]);
    scene.gravity = [0.0, 0.0, -s.gravity];
    // 5 % of the diameter, as the scene default: the list lives ~s/(2 v Δt) steps.
    scene.skin = 0.1 * o.radius;
    for k in 0..state.position.len() {
        scene.particles.push(ParticleSpec {
            material: 0,
            radius: o.radius,
            position: state.position[k],
            velocity: state.velocity[k],
            angular_velocity: state.spin[k],
        });
    }
    // The walls are of the balls' material: the container is "the same steel".
    let axis = [0.0, 0.0, 1.0];
    let cylinder = WallKind::Cylinder { point: [0.0; 3], axis, radius: o.container_radius, inside: true, length: f64::INFINITY };
    scene.add_wall("container", cylinder, 0);
    scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: axis }, 0);
    scene
}

/// Random sequential addition of `count` balls in the container below the initial height.
fn place(o: &PackOptions, progress: &mut dyn FnMut(PackProgress)) -> Result<(Vec<[f64; 3]>, u64), PackError> {
    let r = o.radius;
    let gap = PLACEMENT_GAP * r;
    let rho_max = o.container_radius - r - gap;
    let (z_lo, z_hi) = (r + gap, (o.initial_height() - r).max(r + gap));
    let d_min2 = (2.0 * r + gap) * (2.0 * r + gap);
    // Cells at least one minimum distance wide: a conflict is in the 27 cells around.
    let mut grid = Grid::new([-rho_max, -rho_max, z_lo], [rho_max, rho_max, z_hi], 2.0 * r + gap);
    let mut g = rng(o.seed);
    let mut out: Vec<[f64; 3]> = Vec::with_capacity(o.count);
    let budget = (o.count as u64).saturating_mul(MAX_PLACEMENT_TRIES_PER_BALL as u64);
    let mut tries = 0u64;
    let report_every = (o.count / 100).max(1);
    while out.len() < o.count {
        if tries >= budget {
            return Err(PackError::Placement { placed: out.len(), count: o.count, fraction: o.initial_fraction });
        }
        tries += 1;
        // Uniform in the disc by rejection from its square (no trigonometry: exact and
        // platform-independent).
        let x = (2.0 * uniform(&mut g) - 1.0) * rho_max;
        let y = (2.0 * uniform(&mut g) - 1.0) * rho_max;
        let z = z_lo + uniform(&mut g) * (z_hi - z_lo);
        if x * x + y * y > rho_max * rho_max {
            continue;
        }
        let c = [x, y, z];
        if grid.any_within(c, d_min2, &out) {
            continue;
        }
        grid.insert(c, out.len() as u32);
        out.push(c);
        if out.len().is_multiple_of(report_every) || out.len() == o.count {
            progress(PackProgress {
                phase: PackPhase::Placement,
                done: out.len() as u64,
                total: o.count as u64,
                time: 0.0,
                residual: 0.0,
                target: 0.0,
                finished: out.len() == o.count,
            });
        }
    }
    Ok((out, tries))
}

/// Sets every angular velocity to zero.
fn stop_spins(world: &mut World) {
    let p = &mut world.particles;
    for col in [&mut p.wx, &mut p.wy, &mut p.wz] {
        col.iter_mut().for_each(|w| *w = 0.0);
    }
}

/// Largest unbalanced force `|F + m g|` on a ball over its weight `m |g|`.
fn unbalanced(world: &World, g: f64) -> f64 {
    let p = &world.particles;
    let mut worst = 0.0f64;
    for k in 0..p.len() {
        let w = p.mass[k] * g;
        let f = [p.fx[k], p.fy[k], p.fz[k] - w];
        worst = worst.max((f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt() / w);
    }
    worst
}

/// Kinetic energy `Σ ½ m v² + ½ I ω²` (J) and the largest speed (m/s), summed in stable-id
/// order so that the value does not depend on the storage order.
fn kinetic(world: &World) -> (f64, f64) {
    let p = &world.particles;
    let n = p.len();
    let mut slot = vec![0usize; n];
    for k in 0..n {
        slot[p.id[k] as usize] = k;
    }
    let mut e = 0.0;
    let mut v2max = 0.0f64;
    for &k in &slot {
        let v2 = p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k] + p.vz[k] * p.vz[k];
        let w2 = p.wx[k] * p.wx[k] + p.wy[k] * p.wy[k] + p.wz[k] * p.wz[k];
        e += 0.5 * p.mass[k] * v2 + 0.5 / p.inv_inertia[k] * w2;
        v2max = v2max.max(v2);
    }
    (e, v2max.sqrt())
}

/// Removes the overlaps geometrically (module docs, step 4) and sets the velocities to zero.
///
/// Each sweep moves the two balls of every overlapping pair apart along their line of
/// centres by half the overlap each, in ascending pair order (Gauss–Seidel: later pairs see
/// the moved balls), then pushes balls out of the floor and the cylinder, until the largest
/// overlap found in a sweep is at most [`PackOptions::separation_tolerance`]` · R`.
///
/// `resumed`: the sweeps' bookkeeping where a checkpoint left them (and the phase's
/// wall-clock seconds before). The phase stops early, returning [`PhaseEnd::Paused`], after a
/// sweep during which `control`'s interrupt was raised.
fn separate(
    o: &PackOptions,
    stage: u8,
    state: &mut State,
    resumed: Option<Sweeps>,
    seconds_before: f64,
    control: &PackControl<'_>,
    progress: &mut dyn FnMut(PackProgress),
) -> Result<PhaseEnd, PackError> {
    let t0 = Instant::now();
    let phase = PackPhase::Separation(stage);
    let positions = &mut state.position[..];
    state.velocity.iter_mut().for_each(|v| *v = [0.0; 3]);
    state.spin.iter_mut().for_each(|v| *v = [0.0; 3]);
    let r = o.radius;
    let rc = o.container_radius;
    let tolerance = o.separation_tolerance * r;
    let n = positions.len();
    // Pairs closer than 2R + margin; rebuilt once a ball may have moved margin/2, so that no
    // unlisted pair can overlap (the skin argument of the world's Verlet list).
    let margin = 0.05 * r;
    let Sweeps { mut pairs, mut moved, mut rebuild, mut sweeps } =
        resumed.unwrap_or_else(|| Sweeps { pairs: Vec::new(), moved: vec![0.0f64; n], rebuild: true, sweeps: 0 });
    loop {
        if rebuild {
            pairs = close_pairs(positions, 2.0 * r + margin);
            moved.iter_mut().for_each(|m| *m = 0.0);
            rebuild = false;
        }
        let mut worst = 0.0f64;
        for &(i, j) in &pairs {
            let (i, j) = (i as usize, j as usize);
            let (a, b) = (positions[i], positions[j]);
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let overlap = 2.0 * r - dist;
            if overlap > 0.0 {
                worst = worst.max(overlap);
                let s = 0.5 * overlap / dist;
                for c in 0..3 {
                    positions[i][c] += s * d[c];
                    positions[j][c] -= s * d[c];
                }
                moved[i] += 0.5 * overlap;
                moved[j] += 0.5 * overlap;
            }
        }
        for (k, p) in positions.iter_mut().enumerate() {
            let floor = r - p[2];
            if floor > 0.0 {
                worst = worst.max(floor);
                p[2] += floor;
                moved[k] += floor;
            }
            let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
            let wall = rho + r - rc;
            if wall > 0.0 {
                worst = worst.max(wall);
                p[0] -= wall * p[0] / rho;
                p[1] -= wall * p[1] / rho;
                moved[k] += wall;
            }
        }
        if moved.iter().any(|&m| m > 0.5 * margin) {
            rebuild = true;
        }
        let finished = worst <= tolerance;
        if finished || sweeps % 100 == 0 {
            progress(PackProgress {
                phase,
                done: sweeps,
                total: MAX_SEPARATION_SWEEPS,
                time: 0.0,
                residual: worst,
                target: tolerance,
                finished,
            });
        }
        if finished {
            return Ok(PhaseEnd::Done(PhaseReport {
                phase,
                youngs_modulus: 0.0,
                friction: 0.0,
                restitution: 0.0,
                steps: sweeps,
                dt: 0.0,
                simulated_time: 0.0,
                seconds: seconds_before + t0.elapsed().as_secs_f64(),
                residual: worst,
                target: tolerance,
                max_unbalanced_force: f64::NAN,
                max_speed: 0.0,
            }));
        }
        if sweeps >= MAX_SEPARATION_SWEEPS {
            return Err(PackError::Separation { overlap: worst, tolerance, sweeps });
        }
        sweeps += 1;
        if control.interrupted() {
            let seconds = seconds_before + t0.elapsed().as_secs_f64();
            return Ok(PhaseEnd::Paused(Paused::Separation(Sweeps { pairs, moved, rebuild, sweeps }), seconds, true));
        }
    }
}

/// Pairs `(i, j)`, `i < j`, with centres closer than `reach`, in ascending order.
fn close_pairs(positions: &[[f64; 3]], reach: f64) -> Vec<(u32, u32)> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in positions {
        for d in 0..3 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let mut grid = Grid::new(lo, hi, reach);
    for (k, &p) in positions.iter().enumerate() {
        grid.insert(p, k as u32);
    }
    let reach2 = reach * reach;
    let mut out = Vec::new();
    for (i, &p) in positions.iter().enumerate() {
        grid.for_each_near(p, |j| {
            if (j as usize) > i {
                let q = positions[j as usize];
                let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2);
                if d2 < reach2 {
                    out.push((i as u32, j));
                }
            }
        });
    }
    out.sort_unstable();
    out
}

/// Largest ball–ball overlap, largest ball–wall overlap (floor z = 0 and the cylinder of
/// radius `rc` about the z axis), both m, and the number of touching pairs.
fn overlaps(positions: &[[f64; 3]], radii: &[f64], rc: f64) -> (f64, f64, usize) {
    let r_max = radii.iter().fold(0.0f64, |a, &b| a.max(b));
    let mut pair = 0.0f64;
    let mut contacts = 0;
    for (i, j) in close_pairs(positions, 2.0 * r_max) {
        let (a, b) = (positions[i as usize], positions[j as usize]);
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        let overlap = radii[i as usize] + radii[j as usize] - d;
        if overlap > 0.0 {
            contacts += 1;
            pair = pair.max(overlap);
        }
    }
    let mut wall = 0.0f64;
    for (p, &r) in positions.iter().zip(radii) {
        wall = wall.max(r - p[2]).max((p[0] * p[0] + p[1] * p[1]).sqrt() + r - rc);
    }
    (pair, wall, contacts)
}

/// A uniform grid of cells for neighbour queries among up to 2³² points.
struct Grid {
    lo: [f64; 3],
    inv_h: [f64; 3],
    dims: [usize; 3],
    head: Vec<u32>,
    next: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl Grid {
    /// Cells at least `h` wide along each axis covering the box `[lo, hi]`. Points outside
    /// the box go to the edge cells, which keeps the 27-cell queries complete.
    fn new(lo: [f64; 3], hi: [f64; 3], h: f64) -> Grid {
        // At most MAX_CELLS cells: wider cells keep the queries correct, only slower.
        const MAX_CELLS: f64 = (1u64 << 24) as f64;
        let count = |h: f64| [0, 1, 2].map(|d| ((hi[d] - lo[d]) / h).floor().clamp(1.0, 1e9));
        let mut h = h;
        while count(h).iter().product::<f64>() > MAX_CELLS {
            h *= 1.25;
        }
        let dims = count(h).map(|c| c as usize);
        // dims[d] cells of width (hi − lo)/dims[d] ≥ h span the box.
        let inv_h = [0, 1, 2].map(|d| dims[d] as f64 / (hi[d] - lo[d]).max(h));
        Grid { lo, inv_h, dims, head: vec![NONE; dims[0] * dims[1] * dims[2]], next: Vec::new() }
    }

    fn coord(&self, p: [f64; 3]) -> [usize; 3] {
        [0, 1, 2].map(|d| {
            let c = ((p[d] - self.lo[d]) * self.inv_h[d]).floor();
            if c < 0.0 {
                0
            } else {
                (c as usize).min(self.dims[d] - 1)
            }
        })
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Adds point `k` (points must be added with k = 0, 1, 2, …).
    fn insert(&mut self, p: [f64; 3], k: u32) {
        let cell = self.index(self.coord(p));
        debug_assert_eq!(self.next.len(), k as usize);
        self.next.push(self.head[cell]);
        self.head[cell] = k;
    }

    /// Calls `f` with every point in the 27 cells around `p`.
    fn for_each_near(&self, p: [f64; 3], mut f: impl FnMut(u32)) {
        let c = self.coord(p);
        let range = |d: usize| c[d].saturating_sub(1)..=(c[d] + 1).min(self.dims[d] - 1);
        for z in range(2) {
            for y in range(1) {
                for x in range(0) {
                    let mut k = self.head[self.index([x, y, z])];
                    while k != NONE {
                        f(k);
                        k = self.next[k as usize];
                    }
                }
            }
        }
    }

    /// Whether any stored point is closer than `sqrt(d2)` to `p` (`d2` ≤ cell width²).
    fn any_within(&self, p: [f64; 3], d2: f64, points: &[[f64; 3]]) -> bool {
        let mut hit = false;
        self.for_each_near(p, |k| {
            let q = points[k as usize];
            if (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2) < d2 {
                hit = true;
            }
        });
        hit
    }
}

/// Geometric measurements of a packing in the container (floor z = 0, axis along z).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Measures {
    /// Total mass, kg.
    pub mass: f64,
    /// Largest ball–ball overlap, m.
    pub max_pair_overlap: f64,
    /// Largest ball–wall overlap (floor, cylinder), m.
    pub max_wall_overlap: f64,
    /// Touching pairs.
    pub contacts: usize,
    /// Fill height (module docs), m.
    pub fill_height: f64,
    /// Highest ball top, m.
    pub top_height: f64,
    /// `M / (ρ π r² h)`.
    pub volume_fraction: f64,
    /// Mean of the smoothed profile over `z ∈ [¼, ¾] z_top`.
    pub bulk_fraction: f64,
    /// Solid fraction in `ρ < r − 5R`, `5R < z < h − 5R`.
    pub core_fraction: f64,
}

/// Measures a packing of balls (`positions`, `radii`, m; density kg/m³) in the cylinder of
/// radius `container_radius` (m) about the z axis with its floor at z = 0 (module docs,
/// "Fill height and volume fraction").
pub fn measure(positions: &[[f64; 3]], radii: &[f64], container_radius: f64, density: f64) -> Measures {
    use std::f64::consts::PI;
    let (pair, wall, contacts) = overlaps(positions, radii, container_radius);
    let volume: f64 = radii.iter().map(|&r| 4.0 / 3.0 * PI * r * r * r).sum();
    let mass = volume * density;
    let r_mean = radii.iter().sum::<f64>() / radii.len().max(1) as f64;
    let top = positions.iter().zip(radii).map(|(p, &r)| p[2] + r).fold(0.0f64, f64::max);
    let area = PI * container_radius * container_radius;

    // Slab profile: the volume of a ball between heights a < b is π ∫ (R² − (z − c)²) dz
    // over the part of [a, b] inside [c − R, c + R].
    let slab = PROFILE_SLAB * r_mean;
    let slabs = (top / slab).ceil() as usize + 1;
    let mut volume_in = vec![0.0f64; slabs];
    let primitive = |r: f64, u: f64| r * r * u - u * u * u / 3.0; // ∫ (R² − u²) du
    for (p, &r) in positions.iter().zip(radii) {
        let (lo, hi) = (p[2] - r, p[2] + r);
        let first = ((lo / slab).floor().max(0.0)) as usize;
        let last = ((hi / slab).floor() as usize).min(slabs - 1);
        for (s, v) in volume_in.iter_mut().enumerate().take(last + 1).skip(first) {
            let a = (s as f64 * slab).max(lo) - p[2];
            let b = ((s + 1) as f64 * slab).min(hi) - p[2];
            if b > a {
                *v += PI * (primitive(r, b) - primitive(r, a));
            }
        }
    }
    let phi: Vec<f64> = volume_in.iter().map(|v| v / (area * slab)).collect();
    // Moving average over one diameter (2R / slab slabs, odd, centred).
    let half = (1.0 / PROFILE_SLAB).round() as usize;
    let smooth: Vec<f64> = (0..slabs)
        .map(|s| {
            let (a, b) = (s.saturating_sub(half), (s + half).min(slabs - 1));
            phi[a..=b].iter().sum::<f64>() / (2 * half + 1) as f64
        })
        .collect();
    let centre = |s: usize| (s as f64 + 0.5) * slab;
    let middle: Vec<f64> = (0..slabs).filter(|&s| centre(s) >= 0.25 * top && centre(s) <= 0.75 * top).map(|s| smooth[s]).collect();
    let bulk = if middle.is_empty() { 0.0 } else { middle.iter().sum::<f64>() / middle.len() as f64 };
    // Highest crossing of bulk/2, from above, interpolated between slab centres.
    let level = 0.5 * bulk;
    let mut fill = top;
    for s in (0..slabs.saturating_sub(1)).rev() {
        if smooth[s] >= level {
            let (z0, z1, f0, f1) = (centre(s), centre(s + 1), smooth[s], smooth[s + 1]);
            fill = if f0 > f1 { z0 + (f0 - level) / (f0 - f1) * (z1 - z0) } else { z0 };
            break;
        }
    }
    // A layer too thin for a bulk can put the crossing above the highest top.
    let fill = fill.min(top);
    // Core: volume of the balls inside ρ < r − 5R, 5R < z < h − 5R, counted by centre
    // (the core is large against a ball, so the surface error is of order R/size).
    let (core_r, core_lo, core_hi) = (container_radius - 5.0 * r_mean, 5.0 * r_mean, fill - 5.0 * r_mean);
    let mut core_volume = 0.0;
    for (p, &r) in positions.iter().zip(radii) {
        if p[0] * p[0] + p[1] * p[1] < core_r * core_r && p[2] > core_lo && p[2] < core_hi {
            core_volume += 4.0 / 3.0 * PI * r * r * r;
        }
    }
    let core_fraction =
        if core_r > 0.0 && core_hi > core_lo { core_volume / (PI * core_r * core_r * (core_hi - core_lo)) } else { 0.0 };
    Measures {
        mass,
        max_pair_overlap: pair,
        max_wall_overlap: wall,
        contacts,
        fill_height: fill,
        top_height: top,
        volume_fraction: mass / (density * area * fill),
        bulk_fraction: bulk,
        core_fraction,
    }
}

/// Writes `packing` to `path` as a packing CSV (`x,y,z,radius`, floats in shortest
/// round-trip form, after `#` comment lines saying how it was made and what was measured),
/// and its report as JSON to `path` with the extension `json`. Each file is written to
/// `NAME.tmp`, synced and renamed, so a reader never sees a partial file. The CSV holds no
/// wall-clock times, so a re-run with the same options gives the same bytes.
pub fn write_packing(path: &Path, packing: &Packing) -> Result<(), PackError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PackError::Io { path: path.clone(), source }
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    let o = &packing.options;
    let r = &packing.report;
    let mut text = String::with_capacity(64 * packing.positions.len() + 4096);
    text.push_str(&csv_header(o, r));
    text.push_str("x,y,z,radius\n");
    for (p, radius) in packing.positions.iter().zip(&packing.radii) {
        text.push_str(&format!("{},{},{},{}\n", p[0], p[1], p[2], radius));
    }
    write_atomic(path, text.as_bytes())?;

    let json_path = path.with_extension("json");
    let value = serde_json::json!({
        "granula_version": env!("CARGO_PKG_VERSION"),
        "packing": path.file_name().map(|f| f.to_string_lossy().into_owned()),
        "options": o,
        "report": r,
        "fill_height_definition": FILL_HEIGHT_DEFINITION,
        "kinetic_threshold_definition": KINETIC_THRESHOLD_DEFINITION,
    });
    let mut json = serde_json::to_string_pretty(&value).map_err(|e| PackError::Io { path: json_path.clone(), source: e.into() })?;
    json.push('\n');
    write_atomic(&json_path, json.as_bytes())
}

/// How the fill height is measured (also written into the CSV and JSON).
pub const FILL_HEIGHT_DEFINITION: &str = "fill height h: highest z (floor at z = 0) where the horizontal-slab solid-fraction \
profile (slabs of 0.05 R over the container cross-section, smoothed by a moving average over one diameter) falls to half \
the bulk fraction (its mean over z in [1/4, 3/4] of the highest ball top); volume fraction = M / (rho pi r^2 h)";

/// How the kinetic-energy threshold is defined (also written into the CSV and JSON).
pub const KINETIC_THRESHOLD_DEFINITION: &str =
    "at rest: kinetic energy (translational + rotational) below kinetic_ratio * E_ref, E_ref = N m g (2R), the energy that \
lifts every ball by one diameter, and no unbalanced force (contacts + weight) above force_tolerance weights";

fn csv_header(o: &PackOptions, r: &PackReport) -> String {
    let mut h = String::new();
    let mut line = |s: String| {
        h.push_str("# ");
        h.push_str(&s);
        h.push('\n');
    };
    line(format!(
        "granula pack {}: {} balls of radius {:?} m poured under gravity {:?} m/s^2 into a cylinder of inner radius {:?} m and settled until at rest",
        env!("CARGO_PKG_VERSION"),
        o.count,
        o.radius,
        o.gravity,
        o.container_radius
    ));
    line(format!("frame: container axis along z through the origin, floor at z = 0; seed {}", o.seed));
    line(format!(
        "written at rest at E = {:?} Pa, nu = {:?}, rho = {:?} kg/m^3, friction {:?}, restitution {:?}",
        o.youngs_modulus, o.poisson_ratio, o.density, o.friction, o.restitution
    ));
    line(format!(
        "method (granula::pack): random sequential addition at fraction {:?} below z = {:?} m; frictionless pour at E = {:?} Pa, \
         restitution {:?}, until KE <= {:?} E_ref; freeze with friction to KE <= {:?} E_ref; then for E = {:?} Pa: overlaps \
         removed by Gauss-Seidel projection to <= {:?} R, settling with friction and balls kept from rotating to KE <= {:?} E_ref \
         ({:?} E_ref at the last) and unbalanced forces <= {:?} weights",
        o.initial_fraction,
        o.initial_height(),
        o.soft_youngs_modulus,
        o.pour_restitution,
        o.pour_kinetic_ratio,
        o.freeze_kinetic_ratio,
        o.settle_moduli(),
        o.separation_tolerance,
        o.stage_kinetic_ratio,
        o.kinetic_ratio,
        o.force_tolerance,
    ));
    for p in &r.phases[1..] {
        line(match p.phase {
            PackPhase::Separation(_) => format!(
                "phase {}: {} sweeps, largest overlap {:?} m (target {:?} m)",
                p.phase, p.steps, p.residual, p.target
            ),
            _ => format!(
                "phase {}: E = {:?} Pa, friction {:?}, restitution {:?}, dt = {:?} s, {} steps, {:?} s simulated, kinetic energy \
                 {:?} J (target {:?} J), largest unbalanced force {:?} weights",
                p.phase, p.youngs_modulus, p.friction, p.restitution, p.dt, p.steps, p.simulated_time, p.residual, p.target,
                p.max_unbalanced_force
            ),
        });
    }
    line(format!(
        "mass = {:?} kg; largest overlap = {:?} R (ball-ball {:?} R, ball-wall {:?} R); {} ball-ball contacts",
        r.mass, r.max_overlap_over_radius, r.max_pair_overlap_over_radius, r.max_wall_overlap_over_radius, r.contacts
    ));
    line(format!(
        "kinetic energy = {:?} J <= threshold {:?} J = {:?} E_ref, E_ref = N m g (2R) = {:?} J; largest speed {:?} m/s; largest unbalanced force {:?} weights",
        r.kinetic_energy, r.kinetic_threshold, o.kinetic_ratio, r.reference_energy, r.max_speed, r.max_unbalanced_force
    ));
    line(format!(
        "fill height h = {:?} m; highest ball top {:?} m; volume fraction M/(rho pi r^2 h) = {:?}; bulk fraction {:?}; core fraction {:?}",
        r.fill_height, r.top_height, r.volume_fraction, r.bulk_fraction, r.core_fraction
    ));
    line(FILL_HEIGHT_DEFINITION.to_string());
    h
}

/// Writes `bytes` to `path` atomically ([`crate::atomic`]); an error names `path`.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PackError> {
    crate::atomic::write_atomic(path, |w| w.write_all(bytes)).map_err(|e| PackError::Io { path: path.to_path_buf(), source: e.source })
}
