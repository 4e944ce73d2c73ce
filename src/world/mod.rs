//! The simulated world: particle columns, walls, pair laws, contact state, and the
//! velocity-Verlet time step, run as stages that each own their scratch:
//!
//! 1. `integrate`: half kick and drift of the owned particles;
//! 2. `upkeep`: list upkeep — re-sort, pair and wall candidates, horizons — when the skin
//!    is used up;
//! 3. `forces`: the horizon test, the pair stage (the scalar reference or the SIMD kernel,
//!    chosen once when the world is built: `pair_stage`), the accumulation, the walls;
//! 4. the second half kick, then the energy ledger (`ledger`) books the step's work.
//!
//! Every parallel pass splits its work over the team by fixed chunks or blocks and adds the
//! partial sums in a fixed order, so no bit depends on the thread count.
//!
//! ```
//! use granula::{Material, Scene, World};
//!
//! // Two 1 mm steel balls approaching at 2 m/s.
//! let mut scene = Scene::new(1e-8, 1e-5, vec![Material::steel()]);
//! scene.add_particle(0, 1e-3, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]);
//! scene.add_particle(0, 1e-3, [2.001e-3, 0.0, 0.0], [-1.0, 0.0, 0.0]);
//! scene.validate()?;
//! let mut world = World::new(&scene);
//! let before = world.energy().kinetic_translational;
//! world.run_for(scene.t_end, |_| {});
//! // They have collided and separated: momentum is conserved, energy is not gained.
//! let v = [world.particles.vx[0], world.particles.vx[1]];
//! assert!(v[0] < 0.0 && v[1] > 0.0 && (v[0] + v[1]).abs() < 1e-12);
//! assert!(world.energy().kinetic_translational <= before);
//! # Ok::<(), granula::SceneError>(())
//! ```

mod forces;
mod horizons;
mod integrate;
mod lanes;
mod laws;
mod ledger;
mod options;
mod pair_stage;
mod upkeep;

use std::ops::{ControlFlow, Range};
use std::sync::Arc;
use std::time::Instant;

use granula_kernels::material::sphere_mass;
use granula_kernels::particles::{ParticleInit, Particles};
use granula_kernels::reference::{self, WallBody};
use granula_kernels::simd::{self, Candidates, Tally, Variant};
use granula_kernels::stage::{LawTable, PairForces};
use granula_kernels::vec3::Vec3;
use granula_kernels::walls::WallShape;

use crate::neighbour::ContactList;
use crate::scene::Scene;
use crate::team::Team;

use forces::Forces;
use horizons::Horizons;
use integrate::{Integration, TravelColumns};
use ledger::EnergyLedger;
use pair_stage::{PairStage, ScalarStage, SimdStage};
use upkeep::ListUpkeep;

pub use lanes::{fastest_lanes, LaneChoice, LANE_TRIAL_STEPS};
pub use laws::{law_table, material_pair_law, pair_law};
pub use ledger::Energy;
pub(crate) use ledger::Trapezoid;
pub use options::{resolved_threads, Kernel, NeighbourMode, Resort, WorldOptions, REBUILD_FRACTION, RESORT_CELLS, WALL_REBUILD_FRACTION};
pub use upkeep::ListStats;


/// What [`World::steps_while`] hands its callback after each step: the step's number and
/// time and the force on every wall part ([`World::wall_forces`]), read while the step's
/// second half kick is still pending.
#[derive(Clone, Copy, Debug)]
pub struct StepForces<'a> {
    /// Steps taken since the start, this one included ([`World::steps`]).
    pub step: u64,
    /// Time at the end of this step, s ([`World::time`]).
    pub time: f64,
    /// Force on each wall part, N, indexed as [`World::wall_forces`].
    pub wall_forces: &'a [Vec3],
}

/// Wall-clock seconds spent in each phase of the step since the world was built (read-only
/// timers: they never change the trajectory).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseSeconds {
    /// Half kicks, drift and the skin bookkeeping.
    pub integrate: f64,
    /// List rebuilds and Morton re-sorts.
    pub neighbour: f64,
    /// The pair contact law over the candidate list.
    pub pair_forces: f64,
    /// Summing pair forces and torques into the particles.
    pub accumulate: f64,
    /// Particle–wall contacts.
    pub wall_forces: f64,
    /// The energy ledger's work sums.
    pub energy: f64,
}

impl PhaseSeconds {
    /// The sum of all phases, s.
    pub fn total(&self) -> f64 {
        self.integrate + self.neighbour + self.pair_forces + self.accumulate + self.wall_forces + self.energy
    }
}

/// Seconds since `t`, and resets `t` to now.
fn lap(t: &mut Instant) -> f64 {
    let now = Instant::now();
    let s = now.duration_since(*t).as_secs_f64();
    *t = now;
    s
}

/// What a body force sees of a particle: its stable id and state when the forces are
/// evaluated (positions at the new step, velocities at the half step, as the contacts see
/// them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyState {
    /// Stable id.
    pub id: u32,
    /// Centre, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Mass, kg.
    pub mass: f64,
    /// Radius, m.
    pub radius: f64,
    /// Time at the start of the step being computed, s.
    pub time: f64,
}

/// A user force on each particle, N, from its [`BodyState`].
#[derive(Clone)]
pub struct BodyForce(pub Arc<dyn Fn(BodyState) -> Vec3 + Send + Sync>);

impl std::fmt::Debug for BodyForce {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("BodyForce(..)")
    }
}

/// An overlap found by [`World::max_overlap`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlap {
    /// Overlap `δ` over the smaller radius of the contact.
    pub fraction: f64,
    /// Stable id of the (first) particle.
    pub first: u32,
    /// Stable id of the second particle of a pair contact.
    pub second: Option<u32>,
    /// Index of the wall of a wall contact (in the scene's order).
    pub wall: Option<usize>,
}

/// A particle–wall contact of the last force evaluation ([`World::wall_contacts`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallContact {
    /// Storage slot of the particle (see [`World::slot_of`]).
    pub slot: usize,
    /// Wall part, an index into [`World::wall_forces`] (see [`crate::scene::walls::part_names`]).
    pub part: usize,
    /// Overlap `δ = R − (distance from the centre to the surface)`, m.
    pub overlap: f64,
    /// Unit normal `n` from the wall's closest point towards the particle's centre.
    pub normal: Vec3,
    /// Force of the wall on the particle, N (the particle pushes the wall with its opposite).
    pub force: Vec3,
}


/// The walls of a world: their shapes, materials and velocities, and where each wall's parts
/// start in [`World::wall_forces`].
#[derive(Clone, Debug, Default)]
pub(crate) struct WallSet {
    pub(crate) bodies: Vec<WallBody>,
    pub(crate) part_offset: Vec<usize>,
}

/// The contact state a step carries to the next: the pair candidates and the wall
/// candidates with their springs, and the horizons of the pair candidates.
#[derive(Clone, Debug, Default)]
pub(crate) struct Contacts {
    pub(crate) pairs: ContactList,
    pub(crate) walls: ContactList,
    pub(crate) horizons: Horizons,
}

/// A world ready to step.
#[derive(Clone, Debug)]
pub struct World {
    /// Particle columns in storage order (`particles.id` gives each slot's stable id).
    pub particles: Particles,
    pub(crate) laws: LawTable,
    pub(crate) walls: WallSet,
    dt: f64,
    gravity: Vec3,
    pub(crate) time: f64,
    pub(crate) step: u64,
    options: WorldOptions,
    /// A user force on every particle, added to the contact forces ([`World::set_body_force`]).
    body_force: Option<BodyForce>,
    /// The threads of the parallel phases (`None`: one thread).
    team: Option<Arc<Team>>,
    pub(crate) contacts: Contacts,
    pub(crate) upkeep: ListUpkeep,
    integration: Integration,
    pub(crate) forces: Forces,
    pub(crate) ledger: EnergyLedger,
    seconds: PhaseSeconds,
}

impl World {
    /// Builds the world of a validated scene with the default options and computes the
    /// forces of its initial state.
    pub fn new(scene: &Scene) -> World {
        World::with_options(scene, WorldOptions::default())
    }

    /// Builds the world of a validated scene and computes the forces of its initial state.
    pub fn with_options(scene: &Scene, options: WorldOptions) -> World {
        let laws = law_table(scene);
        let mut particles = Particles::default();
        for p in &scene.particles {
            particles.push(ParticleInit {
                position: p.position,
                velocity: p.velocity,
                angular_velocity: p.angular_velocity,
                radius: p.radius,
                mass: sphere_mass(p.radius, scene.materials[p.material].density),
                material: p.material as u16,
            });
        }
        let mut walls = WallSet::default();
        let mut parts = 0;
        for w in &scene.walls {
            let body = WallBody { shape: crate::scene::walls::shape(&w.kind), material: w.material as u16, velocity: [0.0; 3] };
            walls.part_offset.push(parts);
            parts += body.shape.parts();
            walls.bodies.push(body);
        }
        // The platform of the pair stage, chosen once.
        let stage: Box<dyn PairStage> = match options.kernel {
            Kernel::Simd => {
                // With horizons the awake candidates are nearly all contacts (the horizons
                // leave out those apart): no rejection pass before the law. Without, about
                // half of a dense packing's listed candidates are apart.
                let candidates = if options.horizons { Candidates::Touching } else { Candidates::Listed };
                // The energies are found when asked (`pair_elastic_energy`); only the ledger
                // needs the tangential dashpot's loss of every evaluation.
                let tally = if options.energy_ledger { Tally::Energies } else { Tally::Contacts };
                let uniform = simd::UniformSpheres::of(&particles).is_some();
                Box::new(SimdStage::new(options::kernel_variant(&options, &laws), options.lanes, candidates, tally, uniform))
            }
            Kernel::Reference => Box::new(ScalarStage::<granula_kernels::hertz_mindlin::PairLaw>::default()),
        };
        let max_radius = scene.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        let mut world = World {
            particles,
            laws,
            walls,
            dt: scene.dt,
            gravity: scene.gravity,
            time: 0.0,
            step: 0,
            options,
            body_force: None,
            team: Some(resolved_threads(options.threads)).filter(|&t| t > 1).map(|t| Arc::new(Team::new(t))),
            contacts: Contacts::default(),
            upkeep: ListUpkeep::new(&options, scene.skin, max_radius),
            integration: Integration::default(),
            forces: Forces::new(stage, options.horizons, parts),
            ledger: EnergyLedger::default(),
            seconds: PhaseSeconds::default(),
        };
        world.update_contacts(true);
        // Initial forces without advancing the springs (as LAMMPS's setup with
        // shearupdate = 0): the first half kick needs F(0).
        world.compute_forces(0.0, &mut Instant::now());
        world.ledger.initial_spring_energy = world.spring_energy();
        if options.energy_ledger {
            world.record_work();
        }
        world
    }

    /// The slots of the particles this world integrates: all of them (a world that also
    /// holds copies of other domains' particles would integrate only its own).
    fn owned(&self) -> Range<usize> {
        0..self.particles.len()
    }

    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Force exerted by the particles on each wall part in the last force evaluation, N,
    /// in part order (see [`crate::scene::walls::part_names`]).
    pub fn wall_forces(&self) -> &[Vec3] {
        &self.forces.wall_force
    }

    /// Number of listed particle–particle pairs and particle–wall candidates (in reference
    /// mode these are exactly the contacts).
    pub fn candidates(&self) -> (usize, usize) {
        (self.contacts.pairs.len(), self.contacts.walls.len())
    }

    /// The largest friction coefficient of the pair laws (the Coulomb bound a contact of
    /// this world respects).
    pub fn law_friction(&self) -> f64 {
        self.laws.laws.iter().map(|l| l.friction).fold(0.0, f64::max)
    }

    /// Energy held by the tangential springs, `Σ ½ k_t |ξ|²`, J (part of [`Energy::elastic`]):
    /// over the pair contacts at the current positions with the springs the last force
    /// evaluation left, and over its wall contacts.
    pub fn spring_energy(&self) -> f64 {
        self.pair_elastic_energy().spring + self.forces.wall_tally.spring_energy
    }

    /// The pair contacts' elastic energies at the current positions, from their springs in
    /// the list ([`reference::pair_elastic_energy`], in list order), found when asked: the
    /// contact stage does not sum them (`simd::Tally::Contacts`) unless the ledger books the
    /// tangential dashpot's loss. Every contact is an awake candidate of the last force
    /// evaluation (the others had not reached their horizon) and `in_contact` marks them, so
    /// only those are visited. After a rebuild or a restored checkpoint, before the next
    /// evaluation, no candidate is awake and every listed one is visited instead: that finds
    /// the same contacts in the same order, so the same sums.
    fn pair_elastic_energy(&self) -> reference::ElasticEnergy {
        let (p, laws, pairs) = (&self.particles, &self.laws, &self.contacts.pairs);
        let springs = &pairs.springs;
        let (first, second) = self.forces.awake_slots();
        if first.is_empty() {
            let list = pairs.first.iter().zip(&pairs.second).zip(springs);
            return reference::pair_elastic_energy(p, laws, list.map(|((&i, &j), &s)| (i, j, s)));
        }
        let f = &self.forces;
        let awake = f.awake[..first.len()].iter().zip(first).zip(second).zip(&f.awake_forces.in_contact);
        let contacts = awake.filter(|&(_, &touching)| touching).map(|(((&k, &i), &j), _)| (i, j, springs[k as usize]));
        reference::pair_elastic_energy(p, laws, contacts)
    }

    /// Number of particle–particle and particle–wall contacts (overlap > 0) in the last
    /// force evaluation.
    pub fn contacts(&self) -> (usize, usize) {
        (self.forces.pair_tally.contacts, self.forces.wall_tally.contacts)
    }

    /// The SIMD kernel variant for this world's laws and options (the terms the SIMD stage
    /// evaluates; the scalar stage evaluates all of them).
    pub fn variant(&self) -> Variant {
        options::kernel_variant(&self.options, &self.laws)
    }

    /// Whether every particle has one radius and one mass, so that the SIMD contact stage
    /// reads them as [`simd::Spheres::Uniform`] (splatted, not gathered: the same results).
    pub fn uniform_spheres(&self) -> bool {
        simd::UniformSpheres::of(&self.particles).is_some()
    }

    /// Worker threads in use.
    pub fn threads(&self) -> usize {
        self.team.as_ref().map_or(1, |t| t.threads())
    }

    /// Wall-clock seconds per phase of the step, accumulated since the world was built.
    pub fn phase_seconds(&self) -> PhaseSeconds {
        self.seconds
    }

    /// Neighbour-list counters.
    pub fn list_stats(&self) -> ListStats {
        self.upkeep.stats
    }

    /// The particle slot holding stable id `id` (slots change with Morton re-sorting).
    pub fn slot_of(&self, id: u32) -> Option<usize> {
        self.particles.id.iter().position(|&k| k == id)
    }

    /// The particle–particle candidates evaluated in the last force evaluation, read-only:
    /// storage slots `(first[k], second[k])` with `first < second`, in list order, and their
    /// forces (`in_contact[k]`; the force columns of a candidate not in contact are
    /// unspecified). Every contact is among them: the other listed candidates had not reached
    /// their contact horizon. Slots change at Morton re-sorts; see [`World::slot_of`]. Empty
    /// after [`World::rebuild_contacts`] until the next step.
    pub fn pair_contacts(&self) -> (&[u32], &[u32], &PairForces) {
        let (first, second) = self.forces.awake_slots();
        (first, second, &self.forces.awake_forces)
    }

    /// The particle–wall contacts of the last force evaluation, in the order of the wall
    /// candidate list, with their geometry at the current positions (those the forces were
    /// computed at: the second half kick changes only velocities). Empty after
    /// [`World::rebuild_contacts`] until the next step, as [`World::pair_contacts`].
    pub fn wall_contacts(&self) -> impl Iterator<Item = WallContact> + '_ {
        let (list, forces) = (&self.contacts.walls, &self.forces.wall_contact_forces);
        list.first.iter().zip(&list.second).enumerate().filter(|&(k, _)| forces.in_contact.get(k) == Some(&true)).filter_map(move |(k, (&slot, &w))| {
            let (slot, w) = (slot as usize, w as usize);
            let (kin, part) = reference::wall_kinematics(&self.particles, slot, &self.walls.bodies[w])?;
            Some(WallContact {
                slot,
                part: self.walls.part_offset[w] + usize::from(part),
                overlap: kin.overlap,
                normal: kin.normal,
                force: [forces.fx[k], forces.fy[k], forces.fz[k]],
            })
        })
    }

    /// The whole candidate list (storage slots, `first < second`, sorted): every pair
    /// closer than `R_i + R_j + s` at the last build.
    pub fn candidate_pairs(&self) -> (&[u32], &[u32]) {
        (&self.contacts.pairs.first, &self.contacts.pairs.second)
    }

    /// Current energies. The kinetic energies take a pass over the particles and the elastic
    /// energy one over the awake contacts of the last evaluation (over the whole list right
    /// after a rebuild or a restored checkpoint): the contact stage does not sum it.
    pub fn energy(&self) -> Energy {
        let p = &self.particles;
        let mut kt = 0.0;
        let mut kr = 0.0;
        for k in self.owned() {
            kt += 0.5 * p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k] + p.vz[k] * p.vz[k]);
            kr += 0.5 / p.inv_inertia[k] * (p.wx[k] * p.wx[k] + p.wy[k] * p.wy[k] + p.wz[k] * p.wz[k]);
        }
        self.ledger.energy([kt, kr], self.pair_elastic_energy(), &self.forces.wall_tally, self.options.energy_ledger)
    }

    /// Adds `force(state)` to every particle's force at every force evaluation from now on
    /// (an external field, a drag, a trap; `None` removes it), and recomputes the current
    /// forces so that the next half kick uses it. Its work is not booked in [`World::energy`]
    /// (unlike gravity's). Deterministic: evaluated particle by particle in slot order.
    pub fn set_body_force(&mut self, force: Option<BodyForce>) {
        self.body_force = force;
        let mut clock = Instant::now();
        // Re-evaluating the same state: the springs must not advance (Δt = 0) and the
        // ledger must not book this evaluation.
        // The list holds every spring: saved, then restored.
        let (springs, wall_springs, ledger) = (self.contacts.pairs.springs.clone(), self.contacts.walls.springs.clone(), self.ledger);
        self.compute_forces(0.0, &mut clock);
        (self.contacts.pairs.springs, self.contacts.walls.springs, self.ledger) = (springs, wall_springs, ledger);
    }

    /// Steps for `duration` seconds (`round(duration / Δt)` steps), calling `observe` after
    /// each step; `observe` reads the world and cannot change the trajectory.
    pub fn run_for(&mut self, duration: f64, mut observe: impl FnMut(&World)) {
        let steps = if duration > 0.0 { (duration / self.dt).round() as u64 } else { 0 };
        for _ in 0..steps {
            self.step();
            observe(self);
        }
    }

    /// The first particle (stable id, and which of position, velocity, angular velocity)
    /// with a non-finite component, if any.
    pub fn first_non_finite(&self) -> Option<(u32, &'static str)> {
        let p = &self.particles;
        let groups: [(&'static str, [&[f64]; 3]); 3] =
            [("position", [&p.x, &p.y, &p.z]), ("velocity", [&p.vx, &p.vy, &p.vz]), ("angular velocity", [&p.wx, &p.wy, &p.wz])];
        for (what, columns) in groups {
            for c in columns {
                // One pass without branches per column; the slot only for a failing column.
                if !c.iter().fold(true, |ok, x| ok & x.is_finite()) {
                    let k = c.iter().position(|x| !x.is_finite()).unwrap_or(0);
                    return Some((p.id[k], what));
                }
            }
        }
        None
    }

    /// The largest overlap of the last force evaluation relative to the smaller radius
    /// (a wall counts as infinitely large), with the stable ids of the two particles (the
    /// second `None` for a wall, with the wall's index); `None` without contacts.
    pub fn max_overlap(&self) -> Option<Overlap> {
        let p = &self.particles;
        let mut worst: Option<Overlap> = None;
        let mut consider = |o: Overlap| {
            if worst.is_none_or(|w| o.fraction > w.fraction) {
                worst = Some(o);
            }
        };
        let (first, second) = self.forces.awake_slots();
        for (a, (&i, &j)) in first.iter().zip(second).enumerate() {
            if !self.forces.awake_forces.in_contact[a] {
                continue;
            }
            let (i, j) = (i as usize, j as usize);
            let d = ((p.x[i] - p.x[j]).powi(2) + (p.y[i] - p.y[j]).powi(2) + (p.z[i] - p.z[j]).powi(2)).sqrt();
            let fraction = (p.radius[i] + p.radius[j] - d) / p.radius[i].min(p.radius[j]);
            consider(Overlap { fraction, first: p.id[i], second: Some(p.id[j]), wall: None });
        }
        let walls = &self.contacts.walls;
        for (&k, &w) in walls.first.iter().zip(&walls.second) {
            let k = k as usize;
            if let Some(sp) = self.walls.bodies[w as usize].shape.surface(p.position(k)) {
                let fraction = sp.overlap(p.radius[k]) / p.radius[k];
                if fraction > 0.0 {
                    consider(Overlap { fraction, first: p.id[k], second: None, wall: Some(w as usize) });
                }
            }
        }
        worst
    }

    /// One velocity-Verlet step: half kick, drift, forces at the new positions (with the
    /// half-step velocities), half kick.
    ///
    /// With several threads, each element-wise pass is split over the team by particle
    /// (or candidate) ranges, and every sum is taken in fixed chunks (2048 particles) or
    /// blocks (256 awake candidates) added in a fixed order, so no bit depends on the thread
    /// count.
    pub fn step(&mut self) {
        let mut clock = Instant::now();
        self.advance_to_forces(false, &mut clock);
        self.second_half_kick();
        self.seconds.integrate += lap(&mut clock);
        if self.options.energy_ledger {
            self.record_work();
        }
        self.seconds.energy += lap(&mut clock);
        self.count_step();
    }

    /// Takes up to `n` steps, each the trajectory of [`World::step`] to the bit, calling
    /// `each` after every step's forces with the step's number, time and wall forces; stops
    /// early after a step where `each` returns [`ControlFlow::Break`]. Returns the steps
    /// taken. The world is a state of [`World::step`]'s when this returns, but not while
    /// `each` runs (hence it gets the forces, not the world): the second half kick of each
    /// step but the last is done in the pass of the next step's first half kick
    /// ([`granula_kernels::integrate::kick_drift_travel`] with its pending kick), which spares
    /// a pass over the particles' velocities, forces and masses per step (docs/design.md,
    /// "Integration and steps in a row"). With the energy ledger on ([`WorldOptions::energy_ledger`]), which
    /// books each complete step's work, the steps are [`World::step`]'s one by one.
    pub fn steps_while(&mut self, n: u64, mut each: impl FnMut(StepForces<'_>) -> ControlFlow<()>) -> u64 {
        let mut taken = 0;
        if self.options.energy_ledger {
            while taken < n {
                self.step();
                taken += 1;
                if each(StepForces { step: self.step, time: self.time, wall_forces: &self.forces.wall_force }).is_break() {
                    break;
                }
            }
            return taken;
        }
        while taken < n {
            self.advance_to_forces(taken > 0, &mut Instant::now());
            self.count_step();
            taken += 1;
            if each(StepForces { step: self.step, time: self.time, wall_forces: &self.forces.wall_force }).is_break() {
                break;
            }
        }
        if taken > 0 {
            let mut clock = Instant::now();
            self.second_half_kick();
            self.seconds.integrate += lap(&mut clock);
        }
        taken
    }

    /// A step up to its new forces: [`World::first_half`], the list's update and the force
    /// evaluation, each phase timed on `clock`.
    fn advance_to_forces(&mut self, pending_kick: bool, clock: &mut Instant) {
        self.first_half(pending_kick, clock);
        self.update_contacts(false);
        self.seconds.neighbour += lap(clock);
        self.compute_forces(self.dt, clock);
    }

    /// Counts a step taken: the step number and the time after it.
    fn count_step(&mut self) {
        self.step += 1;
        self.time = self.step as f64 * self.dt;
    }

    /// The first half of a step: the half kick with the last forces (after the step
    /// before's second one, in the same pass, when `pending_kick`), the drift, the travels,
    /// gravity's work and the list's displacement bookkeeping.
    fn first_half(&mut self, pending_kick: bool, clock: &mut Instant) {
        let team = self.team.clone();
        let owned = self.owned();
        let horizons = &mut self.contacts.horizons;
        let columns = TravelColumns { travel: &mut horizons.travel, frames: horizons.frames.each_ref().map(|c| &c[..]), list_frame: self.upkeep.stats.frame };
        let drift = self.integration.first_half(&mut self.particles, owned, columns, self.gravity, self.dt, pending_kick, team.as_deref());
        if self.gravity != [0.0; 3] {
            self.ledger.gravity_work += drift.gravity_work;
        }
        self.upkeep.stats.record_drift(drift.moved, drift.moved_in_frame);
        horizons.steps_since_build += 1;
        self.seconds.integrate += lap(clock);
    }

    /// The second half kick of a step, with the forces just computed.
    fn second_half_kick(&mut self) {
        let (team, owned) = (self.team.clone(), self.owned());
        Integration::second_half_kick(&mut self.particles, owned, self.gravity, self.dt, team.as_deref());
    }

    /// Rebuilds the contact candidates where the list upkeep says they are due.
    fn update_contacts(&mut self, initial: bool) {
        if self.upkeep.due(initial, !self.walls.bodies.is_empty()) {
            self.rebuild(initial);
        }
    }

    /// Rebuilds the neighbour list now (Morton re-sorting first if the rule says so). The
    /// trajectory does not depend on when the list is rebuilt, so this is always safe, e.g.
    /// after particles were moved by hand.
    pub fn rebuild_contacts(&mut self) {
        self.rebuild(false);
    }

    fn rebuild(&mut self, initial: bool) {
        self.forces.forget_awake();
        let team = self.team.clone();
        self.upkeep.rebuild(initial, &mut self.particles, &mut self.contacts, &self.walls.bodies, team.as_deref());
    }

    /// Contact forces and torques at the current positions; `spring_dt` is the time over
    /// which the tangential springs advance (0 at set-up). `clock` times the phases (see
    /// [`PhaseSeconds`]).
    fn compute_forces(&mut self, spring_dt: f64, clock: &mut Instant) {
        let team = self.team.clone();
        let team = team.as_deref();
        let Contacts { pairs, walls, horizons } = &mut self.contacts;
        let n_awake = self.forces.wake(pairs, horizons, horizons.frames(self.dt), team);
        let stats = &mut self.upkeep.stats;
        stats.listed += pairs.len() as u64;
        stats.evaluated += n_awake as u64;
        self.forces.pair_forces(&self.particles, &self.laws, pairs, horizons, self.dt, spring_dt, team);
        self.seconds.pair_forces += lap(clock);
        self.forces.accumulate(&mut self.particles, team);
        self.seconds.accumulate += lap(clock);
        self.forces.wall_forces(&mut self.particles, walls, &self.walls.bodies, &self.walls.part_offset, &self.laws, spring_dt);
        self.ledger.tangential_damping += self.forces.pair_tally.tangential_damping_loss + self.forces.wall_tally.tangential_damping_loss;
        if let Some(body) = &self.body_force {
            forces::add_body_force(&mut self.particles, body, self.time);
        }
        self.seconds.wall_forces += lap(clock);
    }

    /// Adds the work of the latest contact forces on the current (full-step) velocities to
    /// the energy ledger. Reads the state only.
    fn record_work(&mut self) {
        let (first, second) = self.forces.awake_slots();
        let f = &self.forces;
        self.ledger.record_work(&self.particles, &self.laws, first, second, &f.awake_forces, &self.contacts.walls, &self.walls.bodies, &f.wall_contact_forces, self.dt);
    }
}

/// Particles (or candidates) per task of the parallel column passes. Sums over particles are
/// taken chunk by chunk of this fixed size and the chunk sums added in order, so their bits
/// do not depend on the thread count.
pub(crate) const CHUNK: usize = 2048;

/// `f(t)` for every member `t` of `team`, or `f(0)` without a team.
pub(crate) fn run(team: Option<&Team>, f: &(dyn Fn(usize) + Sync)) {
    match team {
        Some(team) => team.broadcast(f),
        None => f(0),
    }
}
