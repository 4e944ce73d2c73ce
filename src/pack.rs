//! `granula pack`: forms the benchmark's packing the way the paper did (MODEL.md, "The
//! benchmark scene"; seed paper, section 2) — balls poured into a cylinder under gravity and
//! settled until at rest — and writes it as a packing CSV that `granula impact` reads.
//!
//! # Method
//!
//! 1. **Pre-placement** ([`PackPhase::Placement`]): the balls are put one by one at uniformly
//!    random positions in a column of the container's radius (random sequential addition,
//!    each ball at least `PLACEMENT_GAP·R` from every other ball and from the walls) to the
//!    height at which they fill [`PackOptions::initial_fraction`] of it: a loose cloud that
//!    then falls as a pour.
//! 2. **Soft frictionless settling** ([`PackPhase::Soft`]): the cloud falls under gravity onto
//!    the floor with a reduced Young's modulus ([`PackOptions::soft_youngs_modulus`], 5e7 Pa
//!    by default), no friction and a low restitution. Without friction the balls slide into
//!    the dense random packing (about 0.64 in the bulk); the soft contacts allow a time step
//!    ~30× longer than steel's. It ends once every ball has had time to land and the
//!    kinetic energy is below [`PackOptions::soft_kinetic_ratio`]` · E_ref` (see below).
//! 3. **Separation** ([`PackPhase::Separation`]): the soft contacts overlap by up to ~1e-3 R
//!    under the weight of the column, which at 200 GPa would store ~10⁴× more elastic energy
//!    and blow the packing apart. They are removed geometrically: Jacobi projection sweeps
//!    move each pair apart along its normal by its overlap (shared half and half, each ball's
//!    corrections averaged over its contacts) and push balls out of the floor and the
//!    cylinder, until the largest overlap is at most [`PackOptions::separation_tolerance`]` · R`.
//!    The balls move by a few µm (the column lengthens by the sum of its soft overlaps).
//! 4. **Relaxation at the real stiffness** ([`PackPhase::Hard`]): the separated packing is
//!    settled under gravity with steel's E = 200 GPa, ν = 0.3, ρ = 7800 kg/m³, no friction
//!    and a low restitution, until the kinetic energy is below
//!    [`PackOptions::kinetic_ratio`]` · E_ref`. The balls sink into their contacts by the
//!    Hertz overlap of their weight (~1e-8 m ≈ 1e-5 R). A frictionless static packing is an
//!    equilibrium of normal forces only, so it is also at rest with friction and the
//!    tangential springs at zero, as an impact run starts.
//!
//! `E_ref = N m g (2R)` is the energy that lifts every ball by one diameter (7.85e-3 J for
//! the benchmark); the default threshold `1e-9 E_ref` (7.9e-12 J, an rms speed of about
//! 6e-6 m/s) is 1e-15 of the impact's kinetic energy at 160 m/s.
//!
//! # Fill height and volume fraction
//!
//! The free surface of a random packing is rough, so the height is defined from the
//! horizontal-slab profile of the solid fraction `φ(z)` (each ball's exact volume in slabs
//! of [`PROFILE_SLAB`]` · R` over the container's cross-section `π r²`), smoothed by a moving
//! average over one ball diameter (which removes the layering): the **fill height** `h` is
//! the highest `z` (floor at `z = 0`) where the smoothed profile is half the bulk fraction
//! `φ_b`, the mean of the profile over the middle half of the column,
//! `z ∈ [¼, ¾] · z_top` (`z_top`: the highest ball top). The **volume fraction** is
//! `M / (ρ π r² h)` with `M` the total mass. The report also gives `z_top` and the core
//! fraction (balls' volume in `ρ < r − 5R`, `5R < z < h − 5R`).
//!
//! # Determinism
//!
//! Every phase is a fixed sequence of floating-point operations on the state: the random
//! numbers come from [`crate::packing::rng`] with the seed, the world's step is bitwise
//! deterministic (and independent of its thread count), the stopping tests are evaluated
//! on the state every [`CHECK_EVERY`] steps, and the separation sweeps run in a fixed order.
//! So a seed gives the same packing bit for bit on every run on the same build; the CSV
//! holds no wall-clock times (they go to the JSON report only).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use crate::kernels::material::{effective_youngs_modulus, sphere_mass};
use crate::packing::{rng, uniform};
use crate::scales::{rayleigh_time, HertzCollision};
use crate::scene::{Material, Scene, SceneError, WallKind};
use crate::world::World;

/// Smallest distance between surfaces at pre-placement, as a fraction of the radius: no two
/// balls (and no ball and a wall) touch at the start.
pub const PLACEMENT_GAP: f64 = 0.01;
/// Steps between the stopping tests (and progress reports) of the dynamic phases.
pub const CHECK_EVERY: u64 = 100;
/// Thickness of the slabs of the solid-fraction profile, as a fraction of the radius.
pub const PROFILE_SLAB: f64 = 0.05;
/// Largest number of separation sweeps before [`PackError::Separation`].
pub const MAX_SEPARATION_SWEEPS: u64 = 200_000;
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
    /// Solid fraction of the loose pre-placed column, of the container volume below its top
    /// (0.3; random sequential addition cannot go much above 0.35).
    pub initial_fraction: f64,
    /// Young's modulus of the soft settling, Pa (5e7).
    pub soft_youngs_modulus: f64,
    /// Coefficient of restitution in both settling phases (0.2), ball–ball and ball–wall.
    pub restitution: f64,
    /// Soft-phase time step as a fraction of the shortest soft Hertz collision at the largest
    /// fall speed `sqrt(2 g H₀)`: steps per collision (40).
    pub soft_steps_per_collision: f64,
    /// Hard-phase time step as a fraction of steel's Rayleigh time (0.25, see [`pack`]).
    pub hard_dt_rayleigh: f64,
    /// The soft phase ends when the kinetic energy is below this times `E_ref` (1e-6).
    pub soft_kinetic_ratio: f64,
    /// The written packing has a kinetic energy below this times `E_ref` (1e-9).
    pub kinetic_ratio: f64,
    /// Largest overlap left by the separation, as a fraction of the radius (1e-6).
    pub separation_tolerance: f64,
    /// Longest simulated soft settling, s (2); beyond it [`PackError::NotSettled`].
    pub max_soft_time: f64,
    /// Longest simulated relaxation at the real stiffness, s (0.1).
    pub max_hard_time: f64,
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
            initial_fraction: 0.3,
            soft_youngs_modulus: 5e7,
            restitution: 0.2,
            soft_steps_per_collision: 40.0,
            hard_dt_rayleigh: 0.25,
            soft_kinetic_ratio: 1e-6,
            kinetic_ratio: 1e-9,
            separation_tolerance: 1e-6,
            max_soft_time: 2.0,
            max_hard_time: 0.1,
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
        "{phase} phase: kinetic energy {kinetic_energy:e} J still above {threshold:e} J after {time} s \
         (raise `{field}` or lower the restitution)"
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
    },
    /// The separation sweeps did not remove the overlaps.
    #[error("separation: largest overlap {overlap:e} m still above {tolerance:e} m after {sweeps} sweeps")]
    Separation {
        /// Largest overlap left, m.
        overlap: f64,
        /// The tolerance, m.
        tolerance: f64,
        /// Sweeps done.
        sweeps: u64,
    },
    /// A phase's scene was refused (should not happen for valid options).
    #[error("{phase} phase scene: {source}")]
    Scene {
        /// The phase.
        phase: PackPhase,
        /// The scene error.
        #[source]
        source: SceneError,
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
    /// Random sequential addition of the loose column.
    Placement,
    /// Soft frictionless settling under gravity.
    Soft,
    /// Geometric removal of the soft overlaps.
    Separation,
    /// Damped relaxation at the real stiffness under gravity.
    Hard,
}

impl std::fmt::Display for PackPhase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            PackPhase::Placement => "placement",
            PackPhase::Soft => "soft settling",
            PackPhase::Separation => "separation",
            PackPhase::Hard => "relaxation at 200 GPa",
        })
    }
}

/// A progress report of [`pack`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PackProgress {
    /// The current phase.
    pub phase: PackPhase,
    /// Work done in the phase: balls placed, steps taken, or sweeps done.
    pub done: u64,
    /// Upper bound of `done` for the phase (the phase usually ends earlier, when `residual`
    /// falls below `target`).
    pub total: u64,
    /// Simulated time of the phase, s (0 for placement and separation).
    pub time: f64,
    /// What the phase drives down: kinetic energy (J) in the dynamic phases, largest
    /// overlap (m) in the separation, 0 in the placement.
    pub residual: f64,
    /// The value of `residual` that ends the phase (same unit).
    pub target: f64,
    /// Whether the phase has just ended.
    pub finished: bool,
}

/// What one phase did.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhaseReport {
    /// The phase.
    pub phase: PackPhase,
    /// Steps (dynamic phases), sweeps (separation) or random positions tried (placement).
    pub steps: u64,
    /// Time step, s (0 for placement and separation).
    pub dt: f64,
    /// Simulated time, s (0 for placement and separation).
    pub simulated_time: f64,
    /// Wall-clock time, s.
    pub seconds: f64,
    /// The phase's residual at its end (see [`PackProgress::residual`]).
    pub residual: f64,
    /// The phase's target (see [`PackProgress::target`]).
    pub target: f64,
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
    /// Fill height `h` (half-bulk-fraction point of the smoothed profile), m.
    pub fill_height: f64,
    /// Highest ball top `max(z + R)`, m.
    pub top_height: f64,
    /// `M / (ρ π r² h)`.
    pub volume_fraction: f64,
    /// Bulk fraction `φ_b` of the profile (mean over `z ∈ [¼, ¾] z_top`).
    pub bulk_fraction: f64,
    /// Fraction of the core `ρ < r − 5R`, `5R < z < h − 5R`.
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
        if self.container_radius < self.radius * (1.0 + PLACEMENT_GAP) * 2.0 {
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
            return bad("soft_youngs_modulus", format!("{} Pa is stiffer than youngs_modulus", self.soft_youngs_modulus));
        }
        if !(self.restitution > 0.0 && self.restitution <= 1.0) {
            return bad("restitution", format!("{} is outside (0, 1]", self.restitution));
        }
        if !(self.soft_steps_per_collision.is_finite() && self.soft_steps_per_collision >= 10.0) {
            return bad("soft_steps_per_collision", format!("{} must be ≥ 10", self.soft_steps_per_collision));
        }
        if !(self.hard_dt_rayleigh > 0.0 && self.hard_dt_rayleigh <= 1.0) {
            return bad("hard_dt_rayleigh", format!("{} is outside (0, 1]", self.hard_dt_rayleigh));
        }
        positive("soft_kinetic_ratio", self.soft_kinetic_ratio)?;
        positive("kinetic_ratio", self.kinetic_ratio)?;
        if !(self.separation_tolerance > 0.0 && self.separation_tolerance <= 1e-4) {
            return bad("separation_tolerance", format!("{} is outside (0, 1e-4]", self.separation_tolerance));
        }
        positive("max_soft_time", self.max_soft_time)?;
        positive("max_hard_time", self.max_hard_time)?;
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

    /// Height of the pre-placed column, m: `N V / (φ₀ π r²)`.
    pub fn initial_height(&self) -> f64 {
        let v = 4.0 / 3.0 * std::f64::consts::PI * self.radius.powi(3);
        self.count as f64 * v / (self.initial_fraction * std::f64::consts::PI * self.container_radius * self.container_radius)
    }

    /// Soft-phase time step, s: the shortest soft Hertz collision (ball–ball or ball–wall)
    /// at the largest fall speed `sqrt(2 g H₀)` over `soft_steps_per_collision`, and at most
    /// a tenth of the soft Rayleigh time.
    pub fn soft_dt(&self) -> f64 {
        let e = self.soft_youngs_modulus;
        let y = effective_youngs_modulus(e, self.poisson_ratio, e, self.poisson_ratio);
        let m = self.ball_mass();
        let v = (2.0 * self.gravity * self.initial_height()).sqrt();
        let pair = HertzCollision::new(0.5 * self.radius, 0.5 * m, y, v).duration;
        let wall = HertzCollision::new(self.radius, m, y, v).duration;
        let t_r = rayleigh_time(self.radius, self.density, e, self.poisson_ratio);
        (pair.min(wall) / self.soft_steps_per_collision).min(0.1 * t_r)
    }

    /// Hard-phase time step, s: `hard_dt_rayleigh` times steel's Rayleigh time.
    ///
    /// The Rayleigh criterion (0.1–0.2 t_R) is made for collisions; at rest the fastest
    /// motion is a contact vibration. At the largest allowed overlap, 1e-4 R, a 2 mm steel
    /// pair has `k_n = 4/3 Y* sqrt(R* δ) ≈ 1.0e6 N/m` and `ω = sqrt(k_n/m*) ≈ 2.5e5 rad/s`
    /// (period 25 µs); 0.25 t_R = 0.27 µs gives ~90 steps per period, and even twelve such
    /// contacts on one ball keep `ω Δt` far below Verlet's limit of 2.
    pub fn hard_dt(&self) -> f64 {
        self.hard_dt_rayleigh * rayleigh_time(self.radius, self.density, self.youngs_modulus, self.poisson_ratio)
    }
}

/// Forms the packing described by `options`, reporting progress to `progress`.
pub fn pack(options: &PackOptions, progress: &mut dyn FnMut(PackProgress)) -> Result<Packing, PackError> {
    options.validate()?;
    let start = Instant::now();
    let mut phases = Vec::new();

    // 1. Pre-placement.
    let t = Instant::now();
    let (mut positions, tries) = place(options, progress)?;
    phases.push(PhaseReport {
        phase: PackPhase::Placement,
        steps: tries,
        dt: 0.0,
        simulated_time: 0.0,
        seconds: t.elapsed().as_secs_f64(),
        residual: 0.0,
        target: 0.0,
    });

    // 2. Soft frictionless settling.
    let e_ref = options.reference_energy();
    let soft = Material::new("soft", options.soft_youngs_modulus, options.poisson_ratio, options.density, options.restitution, 0.0);
    let fall_time = (2.0 * options.initial_height() / options.gravity).sqrt();
    let (report, _, _) = settle(
        options,
        PackPhase::Soft,
        soft,
        options.soft_dt(),
        &mut positions,
        fall_time,
        options.max_soft_time,
        "max_soft_time",
        options.soft_kinetic_ratio * e_ref,
        progress,
    )?;
    phases.push(report);

    // 3. Separation.
    phases.push(separate(options, &mut positions, progress)?);

    // 4. Relaxation at the real stiffness.
    let steel = Material::new("steel", options.youngs_modulus, options.poisson_ratio, options.density, options.restitution, 0.0);
    let threshold = options.kinetic_ratio * e_ref;
    let (report, kinetic_energy, max_speed) = settle(
        options,
        PackPhase::Hard,
        steel,
        options.hard_dt(),
        &mut positions,
        0.0,
        options.max_hard_time,
        "max_hard_time",
        threshold,
        progress,
    )?;
    phases.push(report);

    let radii = vec![options.radius; options.count];
    let m = measure(&positions, &radii, options.container_radius, options.density);
    let report = PackReport {
        count: options.count,
        mass: m.mass,
        max_overlap_over_radius: m.max_pair_overlap.max(m.max_wall_overlap) / options.radius,
        max_pair_overlap_over_radius: m.max_pair_overlap / options.radius,
        max_wall_overlap_over_radius: m.max_wall_overlap / options.radius,
        contacts: m.contacts,
        kinetic_energy,
        kinetic_threshold: threshold,
        reference_energy: e_ref,
        max_speed,
        fill_height: m.fill_height,
        top_height: m.top_height,
        volume_fraction: m.volume_fraction,
        bulk_fraction: m.bulk_fraction,
        core_fraction: m.core_fraction,
        phases,
        seconds: start.elapsed().as_secs_f64(),
    };
    Ok(Packing { positions, radii, options: options.clone(), report })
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
        if out.len() % report_every == 0 || out.len() == o.count {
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

/// Runs a damped, frictionless settling under gravity from rest at `positions` until the
/// simulated time is at least `min_time` and the kinetic energy is at most `threshold`;
/// writes the final positions back. Returns the phase report, the final kinetic energy (J)
/// and the largest speed (m/s).
#[allow(clippy::too_many_arguments)]
fn settle(
    o: &PackOptions,
    phase: PackPhase,
    material: Material,
    dt: f64,
    positions: &mut [[f64; 3]],
    min_time: f64,
    max_time: f64,
    field: &'static str,
    threshold: f64,
    progress: &mut dyn FnMut(PackProgress),
) -> Result<(PhaseReport, f64, f64), PackError> {
    let t0 = Instant::now();
    let mut scene = Scene::new(dt, max_time, vec![material]);
    scene.gravity = [0.0, 0.0, -o.gravity];
    // 5 % of the diameter, as the scene default: the list lives ~s/(2 v Δt) steps.
    scene.skin = 0.1 * o.radius;
    for &p in positions.iter() {
        scene.add_particle(0, o.radius, p, [0.0; 3]);
    }
    scene.add_wall(
        "container",
        WallKind::Cylinder {
            point: [0.0; 3],
            axis: [0.0, 0.0, 1.0],
            radius: o.container_radius,
            inside: true,
            length: f64::INFINITY,
        },
        0,
    );
    scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 0);
    scene.validate().map_err(|source| PackError::Scene { phase, source })?;
    let mut world = World::new(&scene);
    let max_steps = (max_time / dt).ceil() as u64;
    let mut steps = 0u64;
    let (mut ke, mut vmax) = kinetic(&world);
    loop {
        let done = world.time() >= min_time && ke <= threshold;
        let timed_out = steps >= max_steps;
        progress(PackProgress {
            phase,
            done: steps,
            total: max_steps,
            time: world.time(),
            residual: ke,
            target: threshold,
            finished: done,
        });
        if done {
            break;
        }
        if timed_out {
            return Err(PackError::NotSettled { phase, field, time: world.time(), kinetic_energy: ke, threshold });
        }
        for _ in 0..CHECK_EVERY {
            world.step();
        }
        steps += CHECK_EVERY;
        (ke, vmax) = kinetic(&world);
    }
    let p = &world.particles;
    for k in 0..p.len() {
        positions[p.id[k] as usize] = [p.x[k], p.y[k], p.z[k]];
    }
    let report = PhaseReport {
        phase,
        steps,
        dt,
        simulated_time: world.time(),
        seconds: t0.elapsed().as_secs_f64(),
        residual: ke,
        target: threshold,
    };
    Ok((report, ke, vmax))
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

/// Removes the overlaps by Jacobi projection sweeps (module docs, step 3).
fn separate(o: &PackOptions, positions: &mut [[f64; 3]], progress: &mut dyn FnMut(PackProgress)) -> Result<PhaseReport, PackError> {
    let t0 = Instant::now();
    let r = o.radius;
    let rc = o.container_radius;
    let tolerance = o.separation_tolerance * r;
    let n = positions.len();
    // Pairs closer than 2R + margin; rebuilt when a ball may have moved margin/2.
    let margin = 0.05 * r;
    let mut pairs = Vec::new();
    let mut moved = vec![0.0f64; n];
    let mut corr = vec![[0.0f64; 3]; n];
    let mut count = vec![0u32; n];
    let mut rebuild = true;
    let mut sweeps = 0u64;
    let report_every = 100;
    loop {
        if rebuild {
            pairs = close_pairs(positions, 2.0 * r + margin);
            moved.iter_mut().for_each(|m| *m = 0.0);
            rebuild = false;
        }
        corr.iter_mut().for_each(|c| *c = [0.0; 3]);
        count.iter_mut().for_each(|c| *c = 0);
        let mut worst = 0.0f64;
        for &(i, j) in &pairs {
            let (a, b) = (positions[i as usize], positions[j as usize]);
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let overlap = 2.0 * r - dist;
            if overlap > 0.0 {
                worst = worst.max(overlap);
                // Each ball moves half the overlap along the line of centres.
                let s = 0.5 * overlap / dist;
                for c in 0..3 {
                    corr[i as usize][c] += s * d[c];
                    corr[j as usize][c] -= s * d[c];
                }
                count[i as usize] += 1;
                count[j as usize] += 1;
            }
        }
        for (k, p) in positions.iter().enumerate() {
            let floor = r - p[2];
            if floor > 0.0 {
                worst = worst.max(floor);
                corr[k][2] += floor;
                count[k] += 1;
            }
            let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
            let wall = rho + r - rc;
            if wall > 0.0 {
                worst = worst.max(wall);
                corr[k][0] -= wall * p[0] / rho;
                corr[k][1] -= wall * p[1] / rho;
                count[k] += 1;
            }
        }
        let finished = worst <= tolerance;
        if finished || sweeps % report_every == 0 {
            progress(PackProgress {
                phase: PackPhase::Separation,
                done: sweeps,
                total: MAX_SEPARATION_SWEEPS,
                time: 0.0,
                residual: worst,
                target: tolerance,
                finished,
            });
        }
        if finished {
            break;
        }
        if sweeps >= MAX_SEPARATION_SWEEPS {
            return Err(PackError::Separation { overlap: worst, tolerance, sweeps });
        }
        for k in 0..n {
            if count[k] > 0 {
                // Averaged over the ball's contacts (constraint averaging): corrections from
                // several contacts pushing the same way would otherwise overshoot.
                let inv = 1.0 / count[k] as f64;
                let c = [corr[k][0] * inv, corr[k][1] * inv, corr[k][2] * inv];
                for d in 0..3 {
                    positions[k][d] += c[d];
                }
                moved[k] += (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
                if moved[k] > 0.5 * margin {
                    rebuild = true;
                }
            }
        }
        sweeps += 1;
    }
    Ok(PhaseReport {
        phase: PackPhase::Separation,
        steps: sweeps,
        dt: 0.0,
        simulated_time: 0.0,
        seconds: t0.elapsed().as_secs_f64(),
        residual: positions_worst(positions, r, rc),
        target: tolerance,
    })
}

/// Largest ball–ball or ball–wall overlap of equal balls of radius `r`, m.
fn positions_worst(positions: &[[f64; 3]], r: f64, rc: f64) -> f64 {
    let radii = vec![r; positions.len()];
    let (pair, wall, _) = overlaps(positions, &radii, rc);
    pair.max(wall)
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
        let dims = [0, 1, 2].map(|d| (((hi[d] - lo[d]) / h).floor() as usize).clamp(1, 1 << 10));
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
    write_atomic(path, text.as_bytes()).map_err(io(path))?;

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
    write_atomic(&json_path, json.as_bytes()).map_err(io(&json_path))
}

/// How the fill height is measured (also written into the CSV and JSON).
pub const FILL_HEIGHT_DEFINITION: &str = "fill height h: highest z (floor at z = 0) where the horizontal-slab solid-fraction \
profile (slabs of 0.05 R over the container cross-section, smoothed by a moving average over one diameter) falls to half \
the bulk fraction (its mean over z in [1/4, 3/4] of the highest ball top); volume fraction = M / (rho pi r^2 h)";

/// How the kinetic-energy threshold is defined (also written into the CSV and JSON).
pub const KINETIC_THRESHOLD_DEFINITION: &str =
    "at rest: kinetic energy (translational + rotational) below kinetic_ratio * E_ref, E_ref = N m g (2R), the energy that \
lifts every ball by one diameter";

fn csv_header(o: &PackOptions, r: &PackReport) -> String {
    let mut h = String::new();
    let mut line = |s: String| {
        h.push_str("# ");
        h.push_str(&s);
        h.push('\n');
    };
    line(format!("granula pack {}: {} balls of radius {} m poured into a cylinder of inner radius {} m", env!("CARGO_PKG_VERSION"), o.count, o.radius, o.container_radius));
    line(format!(
        "(axis along z through the origin, floor at z = 0) under gravity {} m/s^2, settled until at rest; seed {}",
        o.gravity, o.seed
    ));
    line(format!(
        "material of the written packing: E = {} Pa, nu = {}, rho = {} kg/m^3 (friction and restitution are the impact's choice)",
        o.youngs_modulus, o.poisson_ratio, o.density
    ));
    line(format!(
        "method: random sequential addition at fraction {} up to z = {} m; soft frictionless settling (E = {} Pa, e = {}, dt = {} s) \
         until KE <= {} E_ref;",
        o.initial_fraction,
        o.initial_height(),
        o.soft_youngs_modulus,
        o.restitution,
        o.soft_dt(),
        o.soft_kinetic_ratio
    ));
    line(format!(
        "overlaps removed by Jacobi projection to <= {} R; frictionless relaxation at E = {} Pa (e = {}, dt = {} s) under gravity \
         until KE <= {} E_ref",
        o.separation_tolerance, o.youngs_modulus, o.restitution, o.hard_dt(), o.kinetic_ratio
    ));
    for p in &r.phases {
        line(format!("phase {}: {} steps, dt = {} s, simulated {} s, final residual {} (target {})", p.phase, p.steps, p.dt, p.simulated_time, p.residual, p.target));
    }
    line(format!("mass = {} kg, largest overlap = {} R (ball-ball {} R, ball-wall {} R), {} contacts", r.mass, r.max_overlap_over_radius, r.max_pair_overlap_over_radius, r.max_wall_overlap_over_radius, r.contacts));
    line(format!(
        "kinetic energy = {} J <= threshold {} J ({}), largest speed {} m/s",
        r.kinetic_energy, r.kinetic_threshold, KINETIC_THRESHOLD_DEFINITION, r.max_speed
    ));
    line(format!(
        "fill height h = {} m, highest ball top = {} m, volume fraction = {}, bulk fraction {}, core fraction {}",
        r.fill_height, r.top_height, r.volume_fraction, r.bulk_fraction, r.core_fraction
    ));
    line(FILL_HEIGHT_DEFINITION.to_string());
    h
}

/// Writes `bytes` to `path` through `path.tmp`, synced, then renamed over `path`.
fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    {
        let mut w = BufWriter::new(File::create(&tmp)?);
        w.write_all(bytes)?;
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}
