//! [`PackOptions`]: what a pack is asked for, its checks, the quantities derived from it,
//! and its encoding in a checkpoint.

use serde::Serialize;

use super::{PackError, PLACEMENT_GAP};
use crate::checkpoint::{Decoder, Encoder};
use crate::kernels::material::{effective_youngs_modulus, sphere_mass};
use crate::scales::{rayleigh_time, HertzCollision};

/// How the packing is formed. Every field has the benchmark's value by default (SI units).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PackOptions {
    /// Number of balls (12 243: 400 g of 2 mm steel balls, docs/model.md).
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
    /// by a separation ([`crate::pack`] docs, steps 4 and 5).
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
    /// shortest Hertz collision (ball–ball or ball–wall, docs/model.md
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

/// Writes the options that shape the packing (every field but the thread count).
pub(super) fn encode_options(e: &mut Encoder, o: &PackOptions) {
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
pub(super) fn decode_options(d: &mut Decoder<'_>) -> Result<PackOptions, String> {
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
