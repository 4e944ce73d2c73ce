//! Derived scales of a scene: the Rayleigh time, the Hertz collision at the largest relative
//! speed, the recommended time step and the Verlet-list lifetime (docs/model.md, "Time-step
//! scales" and "Analytic checks").

use granula_kernels::material::{effective_youngs_modulus, shear_modulus, sphere_mass};
use serde::Serialize;

use crate::scene::Scene;

/// Steps per Hertz collision that the recommended time step gives.
pub const STEPS_PER_COLLISION: f64 = 100.0;
/// Recommended time step as a fraction of the Rayleigh time.
pub const RAYLEIGH_FRACTION: f64 = 0.1;

/// A head-on, undamped Hertz collision at relative speed `v` (docs/model.md, "Time-step scales").
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HertzCollision {
    /// Relative speed, m/s.
    pub speed: f64,
    /// `t_c ≈ 2.868 (m*² / (R* Y*² v))^(1/5)`, s.
    pub duration: f64,
    /// `δ_max = (15 m* v² / (16 Y* sqrt(R*)))^(2/5)`, m.
    pub peak_overlap: f64,
    /// `F_max = 4/3 Y* sqrt(R*) δ_max^(3/2)`, N.
    pub peak_force: f64,
}

/// `2 ∫₀¹ dx / sqrt(1 − x^(5/2))`: the Hertz contact duration in units of `δ_max / v`
/// (`= 2 sqrt(π) Γ(7/5) / Γ(9/10)`); times `(15/16)^(2/5)` it is the coefficient 2.868 of
/// docs/model.md ("Time-step scales") to all digits, 2.8682657 (`tests/hertz.rs` checks both).
pub const HERTZ_DURATION_INTEGRAL: f64 = 2.943_275_184_324_706;

impl HertzCollision {
    /// The contact duration to all digits, `HERTZ_DURATION_INTEGRAL · δ_max / v`, s
    /// ([`HertzCollision::duration`] uses the rounded 2.868, 8e-5 short of it).
    pub fn exact_duration(&self) -> f64 {
        HERTZ_DURATION_INTEGRAL * self.peak_overlap / self.speed
    }

    /// The collision of effective radius `r`, mass `m` and modulus `y` at speed `v`.
    pub fn new(r: f64, m: f64, y: f64, v: f64) -> Self {
        let peak_overlap = (15.0 * m * v * v / (16.0 * y * r.sqrt())).powf(0.4);
        HertzCollision {
            speed: v,
            duration: 2.868 * (m * m / (r * y * y * v)).powf(0.2),
            peak_overlap,
            peak_force: 4.0 / 3.0 * y * r.sqrt() * peak_overlap.powf(1.5),
        }
    }
}

/// Rayleigh time `π R sqrt(ρ/G) / (0.1631 ν + 0.8766)` of a sphere, s.
pub fn rayleigh_time(radius: f64, density: f64, youngs_modulus: f64, poisson_ratio: f64) -> f64 {
    core::f64::consts::PI * radius * (density / shear_modulus(youngs_modulus, poisson_ratio)).sqrt()
        / (0.1631 * poisson_ratio + 0.8766)
}

/// The scales of a scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Scales {
    /// Smallest Rayleigh time of any particle, s.
    pub rayleigh_time: f64,
    /// Largest relative speed bound used for the collision estimates, m/s.
    pub relative_speed: f64,
    /// The shortest (stiffest) collision at that speed over all material pairs, walls included.
    pub collision: Option<HertzCollision>,
    /// Largest peak overlap at that speed as a fraction of the smaller radius.
    pub peak_overlap_fraction: f64,
    /// `min(RAYLEIGH_FRACTION · t_R, t_c / STEPS_PER_COLLISION)`, s.
    pub recommended_dt: f64,
    /// Largest particle speed, m/s.
    pub max_speed: f64,
    /// Steps of the first list for the initial velocities: `N_verlet = s / (2 u Δt)` with
    /// `u = max_k |v_k − V|` in the list's frame (`V` the centre of the velocities' box, so
    /// `2u` is the box's diagonal), and with walls at most `s / (v_max Δt)` (a sphere's own
    /// displacement against a fixed wall); ∞ at rest.
    pub verlet_steps: f64,
}

impl Scales {
    /// The scales of `scene`.
    ///
    /// The relative speed bound is the diagonal of the bounding box of all particle
    /// velocities (≥ the largest pairwise relative speed), and, when there are walls, at
    /// least the largest particle speed plus `|g| t_end`: a particle stopped by a wall is then
    /// hit by the others at up to that speed.
    pub fn of(scene: &Scene) -> Scales {
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        let mut max_speed = 0.0f64;
        for p in &scene.particles {
            for d in 0..3 {
                lo[d] = lo[d].min(p.velocity[d]);
                hi[d] = hi[d].max(p.velocity[d]);
            }
            let v = p.velocity;
            max_speed = max_speed.max((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
        }
        let spread = ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2) + (hi[2] - lo[2]).powi(2)).sqrt();
        // Gravity cannot change relative speeds between particles, but a particle falling
        // onto a wall arrives up to |g| t_end faster.
        let g = scene.gravity;
        let wall_speed = max_speed + (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt() * scene.t_end;
        let relative_speed = if scene.walls.is_empty() { spread } else { spread.max(wall_speed) };

        // Smallest radius per material: the stiffest, shortest collisions.
        let nm = scene.materials.len();
        let mut r_min = vec![f64::INFINITY; nm];
        for p in &scene.particles {
            r_min[p.material] = r_min[p.material].min(p.radius);
        }
        let mut rayleigh = f64::INFINITY;
        for (k, m) in scene.materials.iter().enumerate() {
            if r_min[k].is_finite() {
                rayleigh = rayleigh.min(rayleigh_time(r_min[k], m.density, m.youngs_modulus, m.poisson_ratio));
            }
        }
        let mut collision: Option<HertzCollision> = None;
        let mut peak_overlap_fraction = 0.0f64;
        if relative_speed > 0.0 {
            let mut consider = |c: HertzCollision, r: f64| {
                peak_overlap_fraction = peak_overlap_fraction.max(c.peak_overlap / r);
                if collision.is_none_or(|best| c.duration < best.duration) {
                    collision = Some(c);
                }
            };
            for a in 0..nm {
                if !r_min[a].is_finite() {
                    continue;
                }
                let (ma, ra) = (&scene.materials[a], r_min[a]);
                let mass_a = sphere_mass(ra, ma.density);
                for (mb, &rb) in scene.materials.iter().zip(&r_min).skip(a) {
                    if !rb.is_finite() {
                        continue;
                    }
                    let mass_b = sphere_mass(rb, mb.density);
                    let y = effective_youngs_modulus(ma.youngs_modulus, ma.poisson_ratio, mb.youngs_modulus, mb.poisson_ratio);
                    let c = HertzCollision::new(ra * rb / (ra + rb), mass_a * mass_b / (mass_a + mass_b), y, relative_speed);
                    consider(c, ra.min(rb));
                }
                for w in &scene.walls {
                    let mw = &scene.materials[w.material];
                    let y = effective_youngs_modulus(ma.youngs_modulus, ma.poisson_ratio, mw.youngs_modulus, mw.poisson_ratio);
                    consider(HertzCollision::new(ra, mass_a, y, wall_speed.max(f64::MIN_POSITIVE)), ra);
                }
            }
        }
        let mut recommended_dt = RAYLEIGH_FRACTION * rayleigh;
        if let Some(c) = collision {
            recommended_dt = recommended_dt.min(c.duration / STEPS_PER_COLLISION);
        }
        Scales {
            rayleigh_time: rayleigh,
            relative_speed,
            collision,
            peak_overlap_fraction,
            recommended_dt,
            max_speed,
            verlet_steps: {
                let pairs = scene.skin / (spread * scene.dt);
                if scene.walls.is_empty() { pairs } else { pairs.min(scene.skin / (max_speed * scene.dt)) }
            },
        }
    }

    /// A verdict on the scene's time step: `Ok` with a note, or `Err` with the reason.
    pub fn verdict(&self, dt: f64) -> Result<String, String> {
        let per_collision = self.collision.map(|c| c.duration / dt);
        let describe = match per_collision {
            Some(n) => format!("{n:.0} steps per collision, Δt = {:.3} t_Rayleigh", dt / self.rayleigh_time),
            None => format!("no collisions at the initial speeds, Δt = {:.3} t_Rayleigh", dt / self.rayleigh_time),
        };
        if dt <= self.recommended_dt * (1.0 + 1e-9) {
            Ok(format!("ok: {describe}"))
        } else if dt <= 4.0 * self.recommended_dt {
            Ok(format!("coarse: {describe}; expect percent-level errors in peak forces, recommended Δt = {:.3e} s", self.recommended_dt))
        } else {
            Err(format!("too large: {describe}; the contacts are not resolved, use Δt ≤ {:.3e} s", self.recommended_dt))
        }
    }
}
