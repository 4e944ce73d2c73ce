//! The time-step guard at start-up and the run-time stability watch (issue 6, items 2 and 3).
//!
//! * **Guard**: a scene whose Δt is above 4× the recommended step
//!   `min(0.1 t_Rayleigh, t_c/100)` ([`crate::scales::Scales::verdict`], "too large") is
//!   refused before anything is written, unless the user forces it (`--force-dt`).
//! * **Watch**: every [`WATCH_EVERY`] steps (and after the last step) a run checks that every
//!   position, velocity and angular velocity is finite, that every centre is within the
//!   scene's bounds if it sets them (`simulation.bounds`), that no contact overlaps more than
//!   [`MAX_OVERLAP_FRACTION`] of the smaller radius, and that the mechanical energy
//!   `E_kin + E_normal − W_gravity` has not risen more than [`ENERGY_GAIN_TOLERANCE`] of the
//!   larger of its initial value and the gravity work above it (the scenes have no energy
//!   input but gravity: fixed walls, passive contacts). A violation stops the run with a
//!   [`Instability`] naming the step, the time, the particles and the fix.
//!
//! `E_normal = Σ 2/5 k_n δ²` is the Hertz potential. The tangential springs' `½ k_t |ξ|²` is
//! left out: after the sliding reset `ξ = −(F_t + c_t v_t)/k_t` (docs/model.md, "Contact
//! law") a spring holds `½ (c_t v_t)²/k_t` even with μ = 0, where it never acts (the cap
//! keeps `F_t = 0`); with `c_t² ∝ γ_t² k_t m*` that is up to `γ_t²` times the tangential kinetic
//! energy, 40 times the impact energy for a ball hitting a wall at 45° with e = 0.01
//! (`tests/extremes.rs`). What a spring does give back shows up as kinetic energy. The tolerance is
//! wide on purpose: the reset can itself create a few percent of the collision energy in a sliding
//! contact at low restitution (docs/model.md, "Deviations"), and Verlet's energy oscillates by
//! O(Δt²) within a contact; an unstable run gains orders of magnitude more.

use crate::scales::Scales;
use crate::scene::Scene;
use crate::world::World;

/// Steps between two checks of the watch: once per collision time at the recommended step
/// (`t_c/100`). A check costs a copy of the particle columns (the last good state), a pass
/// over the particles and one over the contacts; every 10 steps that was a visible part of
/// the impact's time loop, every 100 steps it is within the noise (docs/performance.md,
/// "Other costs").
pub const WATCH_EVERY: u64 = 100;

/// Largest overlap the watch accepts, as a fraction of the smaller radius of the contact.
pub const MAX_OVERLAP_FRACTION: f64 = 0.3;

/// Largest rise of the mechanical energy `E_kin + E_normal − W_gravity` the watch accepts,
/// relative to the larger of its initial value and the gravity work.
pub const ENERGY_GAIN_TOLERANCE: f64 = 0.1;

/// Why a run was stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Instability {
    /// The time step is above the safe limit (start-up guard).
    #[error("time step {dt:.4e} s: {verdict} (Rayleigh time {rayleigh_time:.4e} s{collision}, recommended dt {recommended_dt:.4e} s); --force-dt runs it anyway")]
    TimeStep {
        /// The scene's time step, s.
        dt: f64,
        /// What `granula check` says of it.
        verdict: String,
        /// Rayleigh time of the smallest particle, s.
        rayleigh_time: f64,
        /// The Hertz collision at the largest relative speed, as text.
        collision: String,
        /// The recommended time step, s.
        recommended_dt: f64,
    },
    /// A state component stopped being a finite number.
    #[error("step {step} (t = {time:.4e} s): particle {id} has a non-finite {what}; the run is unstable: use a smaller dt (recommended {recommended_dt:.4e} s)")]
    NonFinite {
        /// Step of the check.
        step: u64,
        /// Time of the check, s.
        time: f64,
        /// Stable id of the particle.
        id: u32,
        /// Which quantity.
        what: &'static str,
        /// The recommended time step, s.
        recommended_dt: f64,
    },
    /// A particle's centre left the scene's bounds (`simulation.bounds`).
    #[error("step {step} (t = {time:.4e} s): particle {id} at {position:?} m left the bounds {lo:?} to {hi:?} m; if it was thrown out by an unresolved collision use a smaller dt (recommended {recommended_dt:.4e} s), otherwise widen simulation.bounds")]
    OutOfBounds {
        /// Step of the check.
        step: u64,
        /// Time of the check, s.
        time: f64,
        /// Stable id of the particle.
        id: u32,
        /// Its centre, m.
        position: [f64; 3],
        /// The bounds' min corner, m.
        lo: [f64; 3],
        /// The bounds' max corner, m.
        hi: [f64; 3],
        /// The recommended time step, s.
        recommended_dt: f64,
    },
    /// A contact overlaps beyond [`MAX_OVERLAP_FRACTION`].
    #[error("step {step} (t = {time:.4e} s): {contact} overlap by {percent:.1} % of the smaller radius (limit {limit:.0} %): the collision is not resolved; use a smaller dt (recommended {recommended_dt:.4e} s) or softer contacts")]
    Overlap {
        /// Step of the check.
        step: u64,
        /// Time of the check, s.
        time: f64,
        /// The contact, e.g. `particles 3 and 17` or `particle 3 and wall 0`.
        contact: String,
        /// Overlap, % of the smaller radius.
        percent: f64,
        /// The limit, %.
        limit: f64,
        /// The recommended time step, s.
        recommended_dt: f64,
    },
    /// The mechanical energy rose beyond the tolerance.
    #[error("step {step} (t = {time:.4e} s): the mechanical energy rose from {initial:.4e} J to {now:.4e} J (+{percent:.1} %, tolerance {tolerance:.0} %) without an energy input: the run is unstable; use a smaller dt (recommended {recommended_dt:.4e} s)")]
    EnergyGain {
        /// Step of the check.
        step: u64,
        /// Time of the check, s.
        time: f64,
        /// `E_kin + E_normal − W_gravity` at the start, J.
        initial: f64,
        /// The same now, J.
        now: f64,
        /// The rise, % of the reference energy.
        percent: f64,
        /// The tolerance, %.
        tolerance: f64,
        /// The recommended time step, s.
        recommended_dt: f64,
    },
}

/// The start-up guard: `Err` if the scene's Δt is "too large" for its scales and `force` is
/// not set.
pub fn guard_time_step(scene: &Scene, force: bool) -> Result<(), Instability> {
    if force {
        return Ok(());
    }
    let scales = Scales::of(scene);
    match scales.verdict(scene.dt) {
        Ok(_) => Ok(()),
        Err(verdict) => Err(Instability::TimeStep {
            dt: scene.dt,
            verdict,
            rayleigh_time: scales.rayleigh_time,
            collision: scales.collision.map_or(String::new(), |c| {
                format!(", Hertz collision at {:.1} m/s lasts {:.4e} s", scales.relative_speed, c.duration)
            }),
            recommended_dt: scales.recommended_dt,
        }),
    }
}

/// The run-time watch of one world.
#[derive(Clone, Debug)]
pub struct Watch {
    initial_energy: f64,
    recommended_dt: f64,
    bounds: Option<[[f64; 3]; 2]>,
}

/// `E_kin + E_normal − W_gravity`, J (see the module documentation).
fn mechanical_energy(world: &World) -> f64 {
    let e = world.energy();
    e.kinetic_translational + e.kinetic_rotational + (e.elastic - e.spring) - e.gravity_work
}

impl Watch {
    /// The watch of `world` from its current state.
    pub fn new(world: &World, scene: &Scene) -> Watch {
        Watch::with_initial_energy(scene, mechanical_energy(world))
    }

    /// The watch of a run of `scene` whose mechanical energy was `initial_energy` at its
    /// start (a resumed run: the reference is the start of the whole run, not the resumption).
    pub fn with_initial_energy(scene: &Scene, initial_energy: f64) -> Watch {
        Watch { initial_energy, recommended_dt: Scales::of(scene).recommended_dt, bounds: scene.bounds }
    }

    /// The mechanical energy the watch compares with, J.
    pub fn initial_energy(&self) -> f64 {
        self.initial_energy
    }

    /// Checks the world now (call it every [`WATCH_EVERY`] steps and at the end).
    pub fn check(&self, world: &World) -> Result<(), Instability> {
        let (step, time, recommended_dt) = (world.steps(), world.time(), self.recommended_dt);
        if let Some((id, what)) = world.first_non_finite() {
            return Err(Instability::NonFinite { step, time, id, what, recommended_dt });
        }
        if let Some([lo, hi]) = self.bounds {
            let p = &world.particles;
            if let Some(k) = (0..p.len()).find(|&k| !(0..3).all(|d| lo[d] <= p.position(k)[d] && p.position(k)[d] <= hi[d])) {
                return Err(Instability::OutOfBounds { step, time, id: p.id[k], position: p.position(k), lo, hi, recommended_dt });
            }
        }
        if let Some(o) = world.max_overlap().filter(|o| !(o.fraction <= MAX_OVERLAP_FRACTION)) {
            let contact = match (o.second, o.wall) {
                (Some(b), _) => format!("particles {} and {b}", o.first),
                (None, Some(w)) => format!("particle {} and wall {w}", o.first),
                (None, None) => format!("particle {}", o.first),
            };
            return Err(Instability::Overlap { step, time, contact, percent: 100.0 * o.fraction, limit: 100.0 * MAX_OVERLAP_FRACTION, recommended_dt });
        }
        let now = mechanical_energy(world);
        let scale = self.initial_energy.abs().max(world.energy().gravity_work.abs());
        if !(now - self.initial_energy <= ENERGY_GAIN_TOLERANCE * scale) {
            let percent = if scale > 0.0 { 100.0 * (now - self.initial_energy) / scale } else { f64::INFINITY };
            return Err(Instability::EnergyGain {
                step,
                time,
                initial: self.initial_energy,
                now,
                percent,
                tolerance: 100.0 * ENERGY_GAIN_TOLERANCE,
                recommended_dt,
            });
        }
        Ok(())
    }
}

/// A run stopped by the watch: why, and the state at the last check it passed.
#[derive(Debug, Clone)]
pub struct Stopped {
    /// What was violated.
    pub instability: Instability,
    /// Step of the last passed check (0: the initial state).
    pub last_good_step: u64,
    /// Time of that state, s.
    pub last_good_time: f64,
    /// The particles at that step (storage order; `id` gives each slot's stable id).
    pub last_good: granula_kernels::particles::Particles,
}

/// The watch of a run with the last good state kept: call [`Guardian::after_step`] after
/// every step and [`Guardian::finish`] after the last one.
#[derive(Debug, Clone)]
pub struct Guardian {
    watch: Watch,
    last_good_step: u64,
    last_good_time: f64,
    last_good: granula_kernels::particles::Particles,
}

impl Guardian {
    /// Watches `world` (built from `scene`) from its current state.
    pub fn new(world: &World, scene: &Scene) -> Guardian {
        Guardian::with_watch(world, Watch::new(world, scene))
    }

    /// Watches `world` from its current state with `watch` (a resumed run's, see
    /// [`Watch::with_initial_energy`]); the current state counts as good.
    pub fn with_watch(world: &World, watch: Watch) -> Guardian {
        Guardian { watch, last_good_step: world.steps(), last_good_time: world.time(), last_good: world.particles.clone() }
    }

    /// The watch's reference energy (for a checkpoint).
    pub fn initial_energy(&self) -> f64 {
        self.watch.initial_energy()
    }

    /// Checks the world every [`WATCH_EVERY`] steps.
    pub fn after_step(&mut self, world: &World) -> Result<(), Box<Stopped>> {
        if world.steps().is_multiple_of(WATCH_EVERY) {
            self.check(world)
        } else {
            Ok(())
        }
    }

    /// Checks the world (the final state of a run).
    pub fn finish(&mut self, world: &World) -> Result<(), Box<Stopped>> {
        if self.last_good_step == world.steps() {
            return Ok(());
        }
        self.check(world)
    }

    fn check(&mut self, world: &World) -> Result<(), Box<Stopped>> {
        match self.watch.check(world) {
            Ok(()) => {
                self.last_good_step = world.steps();
                self.last_good_time = world.time();
                self.last_good.clone_from(&world.particles);
                Ok(())
            }
            Err(instability) => Err(Box::new(Stopped {
                instability,
                last_good_step: self.last_good_step,
                last_good_time: self.last_good_time,
                last_good: self.last_good.clone(),
            })),
        }
    }
}
