//! The bundled impact benchmark (MODEL.md, "The benchmark scene"; seed paper, section 2):
//! a packing of steel balls thrown at 160 m/s onto a fixed rod with a hemispherical head,
//! the axial force on the head recorded every step.
//!
//! The frame is the rod's: the rod is fixed with its tip at the packing's free surface and
//! its axis pointing from the tip into the rod; every ball starts with `velocity` along the
//! axis, toward the rod. Gravity is left out (MODEL.md: negligible over 200 µs; the packing
//! was formed under gravity).

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::kernels::damping::DampingMode;
use crate::scales::Scales;
use crate::scene::{Material, ParticleSpec, Scene, SceneError, WallKind};

/// Rod diameter and head diameter, m (MODEL.md).
pub const ROD_RADIUS: f64 = 0.01;
/// Rod length behind the tip, m: longer than the packing is deep, so no ball reaches its end.
pub const ROD_LENGTH: f64 = 0.1;

/// What the benchmark runs; every field has the paper's value by default.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpactOptions {
    /// Packing CSV (`x,y,z,radius`), m.
    pub packing: PathBuf,
    /// Time step, s; `None`: the recommended step of the scene's scales.
    pub dt: Option<f64>,
    /// Simulated time, s.
    pub t_end: f64,
    /// Speed of every ball toward the rod, m/s.
    pub velocity: f64,
    /// Coefficient of restitution of ball–ball and ball–rod contacts.
    pub restitution: f64,
    /// Friction coefficient of ball–ball and ball–rod contacts.
    pub friction: f64,
    /// Verlet skin, m; `None`: [`default_skin`].
    pub skin: Option<f64>,
    /// Damping model: the paper's (LIGGGHTS's β formula, as the paper's runs used) by default.
    pub damping: DampingMode,
}

impl Default for ImpactOptions {
    fn default() -> Self {
        ImpactOptions {
            packing: PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/packing_400g.csv")),
            dt: None,
            t_end: 200e-6,
            velocity: 160.0,
            restitution: 0.9,
            friction: 0.3,
            skin: None,
            damping: DampingMode::Paper,
        }
    }
}

/// The rod of an impact scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rod {
    /// Tip of the hemispherical head, m.
    pub tip: [f64; 3],
    /// Unit axis from the tip into the rod (the balls move along it).
    pub axis: [f64; 3],
    /// Radius of shaft and head, m.
    pub radius: f64,
    /// Length from the tip to the far end, m.
    pub length: f64,
}

/// Why an impact scene could not be built.
#[derive(Debug, Error)]
pub enum ImpactError {
    /// The packing or a derived parameter is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// An option is out of range.
    #[error("impact option `{field}`: {message}")]
    Option {
        /// The option, as its CLI flag name.
        field: &'static str,
        /// What is wrong and the accepted range.
        message: String,
    },
}

/// Default skin for the impact: 5 % of the ball diameter, as for any scene (README,
/// "Neighbour list"); the convergence study measures other choices.
pub fn default_skin(max_radius: f64) -> f64 {
    0.1 * max_radius
}

/// Builds the impact scene from the packing: the rod's tip at the highest ball top on the
/// container axis (`x = y = 0`, axis `+z`), every ball moving at `velocity` along `+z`.
pub fn scene(options: &ImpactOptions) -> Result<(Scene, Rod), ImpactError> {
    let check = |field: &'static str, ok: bool, message: &str| {
        if ok {
            Ok(())
        } else {
            Err(ImpactError::Option { field, message: message.to_string() })
        }
    };
    check("velocity", options.velocity.is_finite() && options.velocity > 0.0, "must be a finite speed > 0 m/s")?;
    check("t-end", options.t_end.is_finite() && options.t_end > 0.0, "must be a finite time > 0 s")?;
    if let Some(dt) = options.dt {
        check("dt", dt.is_finite() && dt > 0.0, "must be a finite time step > 0 s")?;
    }
    if let Some(s) = options.skin {
        check("skin", s.is_finite() && s >= 0.0, "must be a finite length ≥ 0 m")?;
    }
    let steel = Material { restitution: options.restitution, friction: options.friction, ..Material::steel() };
    let mut particles: Vec<ParticleSpec> = Vec::new();
    crate::packing::read_csv(&options.packing, 0, 0, [0.0, 0.0, options.velocity], &mut particles)?;
    let top = particles.iter().map(|p| p.position[2] + p.radius).fold(f64::NEG_INFINITY, f64::max);
    let r_max = particles.iter().map(|p| p.radius).fold(0.0, f64::max);
    let rod = Rod { tip: [0.0, 0.0, top], axis: [0.0, 0.0, 1.0], radius: ROD_RADIUS, length: ROD_LENGTH };
    let mut s = Scene::new(1.0, options.t_end, vec![steel]);
    s.damping = options.damping;
    s.skin = options.skin.unwrap_or(default_skin(r_max));
    s.particles = particles;
    s.add_wall("rod", WallKind::Rod { tip: rod.tip, axis: rod.axis, radius: rod.radius, length: rod.length }, 0);
    s.dt = match options.dt {
        Some(dt) => dt,
        None => Scales::of(&s).recommended_dt,
    };
    s.output.dir = PathBuf::from("out/impact");
    s.validate()?;
    Ok((s, rod))
}

/// The packing the benchmark uses when none is given.
pub fn default_packing() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/packing_400g.csv"))
}

/// What [`run`] measured (also written to `summary.json`).
#[derive(Clone, Debug)]
pub struct ImpactSummary {
    /// Particles in the packing.
    pub particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// Time of the first step with a force on the head, s (from the start).
    pub first_contact_time: Option<f64>,
    /// Wall-clock seconds of the time loop.
    pub wall_seconds: f64,
    /// Wall-clock seconds of building the world (list, initial forces).
    pub setup_seconds: f64,
    /// Particle-steps per second of the time loop.
    pub particle_steps_per_second: f64,
    /// Phase timers of the world.
    pub phases: crate::world::PhaseSeconds,
    /// Neighbour-list counters.
    pub list: crate::world::ListStats,
    /// Axial force on the head every step, `(time from the start, s; force, N)`.
    pub head_force: Vec<(f64, f64)>,
    /// Axial force on the shaft every step, N.
    pub shaft_force: Vec<f64>,
}

/// Runs the impact scene to its end with `options`, calling `progress(step, steps)` after
/// every step and `observe(&world)` after every step (read-only). The axial force on a
/// part is the force the balls exert on it projected on the rod axis.
pub fn run(
    scene: &Scene,
    rod: &Rod,
    options: crate::world::WorldOptions,
    progress: &mut dyn FnMut(u64, u64),
    observe: &mut dyn FnMut(&crate::world::World),
) -> ImpactSummary {
    let setup = std::time::Instant::now();
    let mut world = crate::world::World::with_options(scene, options);
    let setup_seconds = setup.elapsed().as_secs_f64();
    let steps = scene.steps();
    let axial = |f: &[f64; 3]| f[0] * rod.axis[0] + f[1] * rod.axis[1] + f[2] * rod.axis[2];
    let mut head_force = Vec::with_capacity(steps as usize);
    let mut shaft_force = Vec::with_capacity(steps as usize);
    let mut first_contact_time = None;
    let start = std::time::Instant::now();
    for s in 0..steps {
        world.step();
        let f = world.wall_forces();
        let (head, shaft) = (axial(&f[granula_kernels::walls::ROD_HEAD as usize]), axial(&f[granula_kernels::walls::ROD_SHAFT as usize]));
        if first_contact_time.is_none() && head != 0.0 {
            first_contact_time = Some(world.time());
        }
        head_force.push((world.time(), head));
        shaft_force.push(shaft);
        observe(&world);
        progress(s + 1, steps);
    }
    let wall_seconds = start.elapsed().as_secs_f64();
    ImpactSummary {
        particles: world.particles.len(),
        steps,
        dt: scene.dt,
        first_contact_time,
        wall_seconds,
        setup_seconds,
        particle_steps_per_second: world.particles.len() as f64 * steps as f64 / wall_seconds.max(1e-12),
        phases: world.phase_seconds(),
        list: world.list_stats(),
        head_force,
        shaft_force,
    }
}

/// The per-step head force relative to the first contact: `(µs from first contact, N)`,
/// starting at the step before the first contact (force 0).
pub fn head_curve(summary: &ImpactSummary) -> Vec<(f64, f64)> {
    let t0 = summary.first_contact_time.unwrap_or(0.0) - summary.dt;
    summary.head_force.iter().filter(|(t, _)| *t >= t0 - 0.5 * summary.dt).map(|&(t, f)| ((t - t0) * 1e6, f)).collect()
}

/// Writes `head_force.csv` (`time_us,head_force_N,shaft_force_N` every step, time from
/// the step before the first contact) and `head_force_avg100.csv` (means of blocks of 100
/// steps, time at the block's middle) into `out`.
pub fn write_force_csvs(out: &Path, summary: &ImpactSummary) -> Result<(), crate::output::OutputError> {
    use crate::output::Csv;
    let t0 = summary.first_contact_time.unwrap_or(0.0) - summary.dt;
    let mut per_step = Csv::create(out.join("head_force.csv"), "time_us,head_force_N,shaft_force_N")?;
    let mut rows = Vec::new();
    for (k, &(t, f)) in summary.head_force.iter().enumerate() {
        if t >= t0 - 0.5 * summary.dt {
            let us = (t - t0) * 1e6;
            per_step.row(&[us, f, summary.shaft_force[k]])?;
            rows.push((us, f));
        }
    }
    per_step.finish()?;
    let mut averaged = Csv::create(out.join("head_force_avg100.csv"), "time_us,head_force_N")?;
    for block in rows.chunks(100) {
        let mean = block.iter().map(|r| r.1).sum::<f64>() / block.len() as f64;
        let mid = 0.5 * (block[0].0 + block[block.len() - 1].0);
        averaged.row(&[mid, mean])?;
    }
    averaged.finish()
}
