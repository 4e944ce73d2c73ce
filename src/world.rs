//! The simulated world: particle columns, walls, pair constants, contact state, and the
//! velocity-Verlet time step (DESIGN.md, "Data flow of one run").

use granula_kernels::damping::damping_coefficients;
use granula_kernels::hertz_mindlin::PairLaw;
use granula_kernels::integrate::{kick_drift_travel, kicks};
use granula_kernels::material::{effective_shear_modulus, effective_youngs_modulus, sphere_mass};
use granula_kernels::particles::{ParticleInit, Particles};
use granula_kernels::reference::{self, ForceSums, LawTable, PairForces, StageTally, WallBody};
use granula_kernels::simd::{self, LaneScratch, PairForcesMut, Variant, Width};
use granula_kernels::vec3::Vec3;
use granula_kernels::walls::WallShape;

use granula_kernels::horizon;
use granula_kernels::morton;
use granula_kernels::particles::PermuteScratch;

use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::Instant;

use crate::neighbour::{contact_key, CellSearch, ContactList, Spheres};
use crate::scene::Scene;
use crate::team::{share, Balance, Disjoint, Team};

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

/// Cumulative energy bookkeeping, J (MODEL.md conventions; `energy.csv` columns).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// `Σ ½ m v²`.
    pub kinetic_translational: f64,
    /// `Σ ½ I ω²`.
    pub kinetic_rotational: f64,
    /// Elastic energy stored in the contacts now.
    pub elastic: f64,
    /// Of `elastic`, the part the tangential springs hold, `Σ ½ k_t |ξ|²`
    /// ([`World::spring_energy`]); the rest is the Hertz potential `Σ 2/5 k_n δ²`.
    pub spring: f64,
    /// Work done on the particles by gravity since the start, `Σ m g·(x − x₀)`.
    pub gravity_work: f64,
    /// Energy dissipated by the dashpots since the start.
    pub dissipated_damping: f64,
    /// Tangential energy dissipated since the start other than by the sticking dashpot:
    /// Coulomb slip, the energy of springs dropped when their contact ends, and the change of
    /// spring energy as `k_t` follows `δ` at fixed `ξ` (which may be of either sign).
    pub dissipated_friction: f64,
}

impl Energy {
    /// `kinetic + elastic + dissipated − gravity work`: constant for a closed system.
    pub fn total(&self) -> f64 {
        self.kinetic_translational + self.kinetic_rotational + self.elastic + self.dissipated_damping
            + self.dissipated_friction
            - self.gravity_work
    }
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

/// How contacts are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NeighbourMode {
    /// Verlet skin list, rebuilt when the accumulated `Σ v_max Δt` would pass `s/2`, with
    /// Morton re-sorting of the particles (the default).
    Verlet,
    /// A cell search of the contacts redone every step (the reference the list is tested
    /// against); no re-sorting.
    Reference,
}

/// When particles are sorted into Morton order: at set-up and then by the rule, except with
/// `Never`. The rule depends on the motion only, not on the list, so the skin list and the
/// every-step reference search sort at the same steps and keep the same storage order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Resort {
    /// Never: the particles keep the scene's order (for measuring what sorting buys).
    Never,
    /// Once `Σ v_max Δt` since the last sort exceeds this many cell widths `2 R_max + s`:
    /// particles may then have changed cells, and the order decays.
    AfterCells(f64),
}

/// The list is rebuilt once the accumulated `Σ max_k |v_k − V| Δt` in the list's frame `V`
/// (a velocity fixed at each build, [`ListStats::frame`]) exceeds this fraction of the skin:
/// each particle has then moved at most `½ s` relative to `V t`, so two particles have
/// approached by at most `2 · ½ s = s` (their common `V t` cancels), and a pair that was not
/// listed (`d ≥ R_i + R_j + s`) cannot touch (the skin-safety lemma of `proofs/`). With
/// `V = 0` this is the usual `N_verlet = s / (2 v_max Δt)` rule; a packing thrown as a whole
/// moves at `V` without using up its skin.
pub const REBUILD_FRACTION: f64 = 0.5;

/// The walls are fixed, so a sphere's distance to a wall changes by at most the sphere's own
/// displacement (the distance to a set is 1-Lipschitz): a sphere not listed against a wall
/// (distance `≥ R + s` at the build) cannot touch it before its accumulated `Σ v_max Δt`
/// exceeds this fraction of the skin (`proofs/skin_wall.smt2`). Checked only in scenes with
/// walls.
pub const WALL_REBUILD_FRACTION: f64 = 1.0;

/// Default re-sort rule: once particles may have moved one cell width since the last sort.
pub const RESORT_CELLS: f64 = 1.0;

/// Which implementation computes the pair forces (they give the same forces; see
/// `tests/simd.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    /// `granula_kernels::simd`: lanes of `wide` vectors (the default).
    Simd,
    /// `granula_kernels::reference`: the scalar oracle.
    Reference,
}

/// Options of a world beyond its scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldOptions {
    /// Contact detection.
    pub neighbours: NeighbourMode,
    /// Morton re-sorting rule.
    pub resort: Resort,
    /// Pair-force implementation.
    pub kernel: Kernel,
    /// Test switch: never rebuild the list after the first build (violates the skin
    /// criterion on purpose, to show that the criterion is what keeps contacts found).
    pub skip_skin_check: bool,
    /// Skip the candidates whose contact horizon has not been reached
    /// (`granula_kernels::horizon`; changes no bit, only the work done). Off: every
    /// candidate is evaluated at every step.
    pub horizons: bool,
    /// Keep the energy ledger (the dissipation columns of [`Energy`]): a pass over the
    /// contacts after every step. Off: [`World::energy`] reports the dissipation as NaN.
    pub energy_ledger: bool,
    /// Worker threads; 0: as many as the machine has cores. Results do not depend on it
    /// (every parallel sum has a fixed order: see [`World::step`]).
    pub threads: usize,
    /// Lanes of the SIMD kernel (results do not depend on it).
    pub lanes: Width,
    /// Kernel variant; `None`: the narrowest that is exact for the scene
    /// ([`Variant::for_laws`]). A variant that leaves out a term the scene needs is replaced
    /// by the narrowest exact one (see [`World::variant`]).
    pub variant: Option<Variant>,
}

impl Default for WorldOptions {
    fn default() -> Self {
        WorldOptions {
            neighbours: NeighbourMode::Verlet,
            resort: Resort::AfterCells(RESORT_CELLS),
            kernel: Kernel::Simd,
            skip_skin_check: false,
            horizons: true,
            energy_ledger: true,
            threads: 1,
            lanes: Width::X4,
            variant: None,
        }
    }
}

/// Counters of the neighbour list.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ListStats {
    /// List builds (the first one included).
    pub builds: u64,
    /// Morton re-sorts (the first one included).
    pub resorts: u64,
    /// Accumulated `Σ v_max Δt` since the last build, m (the walls' criterion,
    /// [`WALL_REBUILD_FRACTION`]).
    pub displacement: f64,
    /// The list's frame velocity `V`: the centre of the box that holds the particles'
    /// velocities at the last build, m/s.
    pub frame: Vec3,
    /// Accumulated `Σ max_k |v_k − V| Δt` since the last build, m (the pairs' criterion,
    /// [`REBUILD_FRACTION`]).
    pub frame_displacement: f64,
    /// Accumulated `Σ v_max Δt` since the last Morton sort, m.
    pub displacement_since_sort: f64,
    /// Candidate pairs listed, summed over the force evaluations.
    pub listed: u64,
    /// Candidate pairs whose horizon was reached (evaluated by the contact law), summed over
    /// the force evaluations.
    pub evaluated: u64,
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
    /// Wall part, an index into [`World::wall_forces`] (see [`crate::walls::part_names`]).
    pub part: usize,
    /// Overlap `δ = R − (distance from the centre to the surface)`, m.
    pub overlap: f64,
    /// Unit normal `n` from the wall's closest point towards the particle's centre.
    pub normal: Vec3,
    /// Force of the wall on the particle, N (the particle pushes the wall with its opposite).
    pub force: Vec3,
}

/// A world ready to step.
#[derive(Clone, Debug)]
pub struct World {
    /// Particle columns in storage order (`particles.id` gives each slot's stable id).
    pub particles: Particles,
    laws: LawTable,
    walls: Vec<WallBody>,
    part_offset: Vec<usize>,
    dt: f64,
    gravity: Vec3,
    time: f64,
    step: u64,
    options: WorldOptions,
    skin: f64,
    /// Width of the Morton cells, `2 R_max + s` (the list's cell width), m.
    cell_width: f64,
    stats: ListStats,
    search: CellSearch,
    pairs: ContactList,
    /// One scratch per member of the team in the SIMD contact stage.
    lane_scratch: Vec<LaneScratch>,
    /// The narrowest exact kernel variant for the law table.
    variant: Variant,
    /// Whether every particle has one radius and one mass (they never change): the SIMD
    /// contact stage then reads them as [`simd::Spheres::Uniform`].
    uniform_spheres: bool,
    /// A user force on every particle, added to the contact forces ([`World::set_body_force`]).
    body_force: Option<BodyForce>,
    /// The threads of the parallel phases (`None`: one thread).
    team: Option<Arc<Team>>,
    /// Slot where each accumulation range starts (one range per thread).
    range_starts: Vec<usize>,
    /// The members' shares of the contact stage's blocks and of the accumulation's pairs,
    /// following their times (neither result depends on the cuts), and those times.
    kernel_balance: Balance,
    accumulate_balance: Balance,
    member_seconds: Vec<f64>,
    /// Per chunk of [`CHUNK`]: the gravity work of its particles, or its woken candidates.
    chunk_sums: Vec<f64>,
    /// Working memory of the SIMD path's accumulation ([`simd::scatter_pairs_range`]), one
    /// per member of the team.
    sum_scratch: Vec<simd::SumScratch>,
    /// Where each member's chunks wrote the candidates they woke (a run from the start of
    /// the member's share of the list).
    member_woken: Vec<std::ops::Range<usize>>,
    /// Largest squared speed in each member's share of the particles, absolute and in the
    /// list's frame.
    member_max: Vec<[f64; 2]>,
    /// Tally of each block of [`KERNEL_BLOCK`] awake candidates.
    block_tallies: Vec<StageTally>,
    wall_contacts: ContactList,
    wall_candidates: Vec<(u64, u32, u32)>,
    morton_codes: Vec<u64>,
    morton_order: Vec<u32>,
    morton_keys: Vec<(u64, u32)>,
    new_slot: Vec<u32>,
    permute_scratch: PermuteScratch,
    wall_force: Vec<Vec3>,
    pair_tally: StageTally,
    wall_tally: StageTally,
    wall_contact_forces: PairForces,
    ledger: EnergyLedger,
    gravity_work: f64,
    seconds: PhaseSeconds,
    /// Frame velocity of each slot, the one its travel is measured in: its velocity at the
    /// last build (`granula_kernels::horizon`), m/s, in three columns.
    frames: [Vec<f64>; 3],
    /// Travel `u_k` of each slot since the last build (`granula_kernels::horizon`), m.
    travel: Vec<f64>,
    /// Steps since the last build: the frames' time is `horizon::frame_time` of it.
    steps_since_build: u64,
    /// Frame speed `|f_i − f_j|` (rounded up, and up again to f32: `horizon::stored_speed`)
    /// of each listed candidate, m/s.
    frame_speeds: Vec<f32>,
    /// Horizon of each listed candidate, m, rounded down to f32 (`horizon::stored_horizon`).
    horizons: Vec<f32>,
    /// Candidates the horizons woke at the last force evaluation: indices into the list,
    /// their slots (as many leading entries of each as `awake_forces` holds: the buffers
    /// keep the list's length, since the horizon test writes into them chunk by chunk before
    /// they are compacted) and their forces. Their springs stay in the list, which the SIMD
    /// kernel updates in place ([`simd::ListedSprings`]), so the list holds every current
    /// spring at all times.
    awake: Vec<u32>,
    awake_first: Vec<u32>,
    awake_second: Vec<u32>,
    awake_forces: PairForces,
    /// The awake candidates' springs in their order, for the reference kernel (gathered
    /// from the list and written back within the force evaluation).
    awake_springs: Vec<Vec3>,
}

/// `Σ w_n d_n` with trapezoid weights: 1 inside, ½ for the first and the latest term.
#[derive(Clone, Copy, Debug, Default)]
struct Trapezoid {
    sum: f64,
    first: Option<f64>,
    last: f64,
}

impl Trapezoid {
    fn push(&mut self, d: f64) {
        self.sum += d;
        self.first.get_or_insert(d);
        self.last = d;
    }

    fn value(&self) -> f64 {
        self.sum - 0.5 * (self.first.unwrap_or(0.0) + self.last)
    }
}

/// Dissipation measured as work. In velocity Verlet the kinetic energy changes by exactly
/// `Σ_n w_n F_n·v_n Δt` (forces of evaluation n on the full-step velocities after it,
/// trapezoid weights `w_n`), so the dashpot and tangential work are measured that way,
/// after each second half kick, from the stored contact forces.
#[derive(Clone, Copy, Debug, Default)]
struct EnergyLedger {
    /// Energy taken by the normal dashpots.
    normal_damping: Trapezoid,
    /// Energy taken by the tangential forces.
    tangential: Trapezoid,
    /// Estimated share of the tangential dashpots in `tangential` (sticking contacts).
    tangential_damping: f64,
    /// Spring energy at set-up.
    initial_spring_energy: f64,
}

/// The pair law of two materials (or a material and a wall's material) in a scene.
pub fn pair_law(scene: &Scene, a: usize, b: usize) -> PairLaw {
    let (e, mu) = scene.pair_values(a, b);
    material_pair_law(&scene.materials[a], &scene.materials[b], e, mu, scene.damping)
}

/// The pair law of materials `ma`, `mb` with restitution `e` and friction `mu`: effective
/// moduli (MODEL.md) and the damping of `damping` for `e`.
pub fn material_pair_law(ma: &crate::scene::Material, mb: &crate::scene::Material, e: f64, mu: f64, damping: granula_kernels::damping::DampingMode) -> PairLaw {
    let (gamma_n, gamma_t) = damping_coefficients(damping, e);
    PairLaw {
        youngs_modulus: effective_youngs_modulus(ma.youngs_modulus, ma.poisson_ratio, mb.youngs_modulus, mb.poisson_ratio),
        shear_modulus: effective_shear_modulus(ma.youngs_modulus, ma.poisson_ratio, mb.youngs_modulus, mb.poisson_ratio),
        gamma_n,
        gamma_t,
        friction: mu,
    }
}

/// The pair laws of every two materials of a scene (each unordered pair computed once, so
/// that the table is exactly symmetric).
pub fn law_table(scene: &Scene) -> LawTable {
    let m = scene.materials.len();
    let mut laws = Vec::with_capacity(m * m);
    for a in 0..m {
        for b in 0..m {
            laws.push(if b < a { laws[b * m + a] } else { pair_law(scene, a, b) });
        }
    }
    LawTable { materials: m, laws }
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
        let walls: Vec<WallBody> = scene
            .walls
            .iter()
            .map(|w| WallBody { shape: crate::walls::shape(&w.kind), material: w.material as u16, velocity: [0.0; 3] })
            .collect();
        let mut part_offset = Vec::with_capacity(walls.len());
        let mut parts = 0;
        for w in &walls {
            part_offset.push(parts);
            parts += w.shape.parts();
        }
        let mut world = World {
            particles,
            laws,
            walls,
            part_offset,
            dt: scene.dt,
            gravity: scene.gravity,
            time: 0.0,
            step: 0,
            options,
            skin: scene.skin,
            cell_width: 2.0 * scene.particles.iter().map(|p| p.radius).fold(0.0, f64::max) + scene.skin,
            stats: ListStats::default(),
            search: CellSearch::default(),
            pairs: ContactList::default(),
            lane_scratch: Vec::new(),
            variant: Variant::GENERAL,
            uniform_spheres: false,
            body_force: None,
            team: Some(resolved_threads(options.threads)).filter(|&t| t > 1).map(|t| Arc::new(Team::new(t))),
            range_starts: Vec::new(),
            kernel_balance: Balance::default(),
            accumulate_balance: Balance::default(),
            member_seconds: Vec::new(),
            chunk_sums: Vec::new(),
            sum_scratch: Vec::new(),
            member_woken: Vec::new(),
            member_max: Vec::new(),
            block_tallies: Vec::new(),
            wall_contacts: ContactList::default(),
            wall_candidates: Vec::new(),
            morton_codes: Vec::new(),
            morton_order: Vec::new(),
            morton_keys: Vec::new(),
            new_slot: Vec::new(),
            permute_scratch: PermuteScratch::default(),
            wall_force: vec![[0.0; 3]; parts],
            pair_tally: StageTally::default(),
            wall_tally: StageTally::default(),
            wall_contact_forces: PairForces::default(),
            ledger: EnergyLedger::default(),
            gravity_work: 0.0,
            seconds: PhaseSeconds::default(),
            frames: Default::default(),
            steps_since_build: 0,
            frame_speeds: Vec::new(),
            travel: Vec::new(),
            horizons: Vec::new(),
            awake: Vec::new(),
            awake_first: Vec::new(),
            awake_second: Vec::new(),
            awake_forces: PairForces::default(),
            awake_springs: Vec::new(),
        };
        world.variant = match options.variant {
            Some(v) if v.is_exact_for(&world.laws) => v,
            _ => Variant::for_laws(&world.laws),
        };
        world.uniform_spheres = simd::UniformSpheres::of(&world.particles).is_some();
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
    /// in part order (see [`crate::walls::part_names`]).
    pub fn wall_forces(&self) -> &[Vec3] {
        &self.wall_force
    }

    /// Number of listed particle–particle pairs and particle–wall candidates (in reference
    /// mode these are exactly the contacts).
    pub fn candidates(&self) -> (usize, usize) {
        (self.pairs.len(), self.wall_contacts.len())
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
        self.pair_elastic_energy().spring + self.wall_tally.spring_energy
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
        let (p, laws, springs) = (&self.particles, &self.laws, &self.pairs.springs);
        let (first, second) = self.awake_slots();
        if first.is_empty() {
            let list = self.pairs.first.iter().zip(&self.pairs.second).zip(springs);
            return reference::pair_elastic_energy(p, laws, list.map(|((&i, &j), &s)| (i, j, s)));
        }
        let awake = self.awake[..first.len()].iter().zip(first).zip(second).zip(&self.awake_forces.in_contact);
        let contacts = awake.filter(|&(_, &touching)| touching).map(|(((&k, &i), &j), _)| (i, j, springs[k as usize]));
        reference::pair_elastic_energy(p, laws, contacts)
    }

    /// Number of particle–particle and particle–wall contacts (overlap > 0) in the last
    /// force evaluation.
    pub fn contacts(&self) -> (usize, usize) {
        (self.pair_tally.contacts, self.wall_tally.contacts)
    }

    /// The SIMD kernel variant in use.
    pub fn variant(&self) -> Variant {
        self.variant
    }

    /// Whether every particle has one radius and one mass, so that the SIMD contact stage
    /// reads them as [`simd::Spheres::Uniform`] (splatted, not gathered: the same results).
    pub fn uniform_spheres(&self) -> bool {
        self.uniform_spheres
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
        self.stats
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
        let (first, second) = self.awake_slots();
        (first, second, &self.awake_forces)
    }

    /// The slots of the awake candidates: the leading entries of `awake_first` and
    /// `awake_second`, as many as `awake_forces` holds.
    fn awake_slots(&self) -> (&[u32], &[u32]) {
        let n = self.awake_forces.in_contact.len();
        (&self.awake_first[..n], &self.awake_second[..n])
    }

    /// The particle–wall contacts of the last force evaluation, in the order of the wall
    /// candidate list, with their geometry at the current positions (those the forces were
    /// computed at: the second half kick changes only velocities). Empty after
    /// [`World::rebuild_contacts`] until the next step, as [`World::pair_contacts`].
    pub fn wall_contacts(&self) -> impl Iterator<Item = WallContact> + '_ {
        let (list, forces) = (&self.wall_contacts, &self.wall_contact_forces);
        list.first.iter().zip(&list.second).enumerate().filter(|&(k, _)| forces.in_contact.get(k) == Some(&true)).filter_map(move |(k, (&slot, &w))| {
            let (slot, w) = (slot as usize, w as usize);
            let (kin, part) = reference::wall_kinematics(&self.particles, slot, &self.walls[w])?;
            Some(WallContact {
                slot,
                part: self.part_offset[w] + usize::from(part),
                overlap: kin.overlap,
                normal: kin.normal,
                force: [forces.fx[k], forces.fy[k], forces.fz[k]],
            })
        })
    }

    /// The whole candidate list (storage slots, `first < second`, sorted): every pair
    /// closer than `R_i + R_j + s` at the last build.
    pub fn candidate_pairs(&self) -> (&[u32], &[u32]) {
        (&self.pairs.first, &self.pairs.second)
    }

    /// Current energies. The kinetic energies take a pass over the particles and the elastic
    /// energy one over the awake contacts of the last evaluation (over the whole list right
    /// after a rebuild or a restored checkpoint): the contact stage does not sum it.
    pub fn energy(&self) -> Energy {
        let p = &self.particles;
        let mut kt = 0.0;
        let mut kr = 0.0;
        for k in 0..p.len() {
            kt += 0.5 * p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k] + p.vz[k] * p.vz[k]);
            kr += 0.5 / p.inv_inertia[k] * (p.wx[k] * p.wx[k] + p.wy[k] * p.wy[k] + p.wz[k] * p.wz[k]);
        }
        let (pairs, walls) = (self.pair_elastic_energy(), &self.wall_tally);
        let spring_energy = pairs.spring + walls.spring_energy;
        let elastic = (pairs.normal + walls.normal_energy) + spring_energy;
        let l = &self.ledger;
        // What the tangential forces took and the springs do not hold any more is lost:
        // slip, springs dropped when their contact ended, and the work-free change of k_t
        // with δ at fixed ξ (Mindlin's law with a varying normal load).
        let tangential_loss = l.tangential.value() - (spring_energy - l.initial_spring_energy);
        if !self.options.energy_ledger {
            return Energy {
                kinetic_translational: kt,
                kinetic_rotational: kr,
                elastic,
                spring: spring_energy,
                gravity_work: self.gravity_work,
                dissipated_damping: f64::NAN,
                dissipated_friction: f64::NAN,
            };
        }
        Energy {
            kinetic_translational: kt,
            kinetic_rotational: kr,
            elastic,
            spring: spring_energy,
            gravity_work: self.gravity_work,
            dissipated_damping: l.normal_damping.value() + l.tangential_damping,
            dissipated_friction: tangential_loss - l.tangential_damping,
        }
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
        let (springs, wall_springs, ledger) = (self.pairs.springs.clone(), self.wall_contacts.springs.clone(), self.ledger);
        self.compute_forces(0.0, &mut clock);
        (self.pairs.springs, self.wall_contacts.springs, self.ledger) = (springs, wall_springs, ledger);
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
        let (first, second) = self.awake_slots();
        for (a, (&i, &j)) in first.iter().zip(second).enumerate() {
            if !self.awake_forces.in_contact[a] {
                continue;
            }
            let (i, j) = (i as usize, j as usize);
            let d = ((p.x[i] - p.x[j]).powi(2) + (p.y[i] - p.y[j]).powi(2) + (p.z[i] - p.z[j]).powi(2)).sqrt();
            let fraction = (p.radius[i] + p.radius[j] - d) / p.radius[i].min(p.radius[j]);
            consider(Overlap { fraction, first: p.id[i], second: Some(p.id[j]), wall: None });
        }
        for (&k, &w) in self.wall_contacts.first.iter().zip(&self.wall_contacts.second) {
            let k = k as usize;
            if let Some(sp) = self.walls[w as usize].shape.surface(p.position(k)) {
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
    /// ([`granula_kernels::integrate::kick_drift_travel`] with its pending kick), which spares a pass over
    /// the particles' velocities, forces and masses per step (about 6 % of the impact
    /// benchmark's run, README "Steps in a row"). With the energy ledger on
    /// ([`WorldOptions::energy_ledger`]), which books each complete step's work, the steps
    /// are [`World::step`]'s one by one.
    pub fn steps_while(&mut self, n: u64, mut each: impl FnMut(StepForces<'_>) -> ControlFlow<()>) -> u64 {
        let mut taken = 0;
        if self.options.energy_ledger {
            while taken < n {
                self.step();
                taken += 1;
                if each(StepForces { step: self.step, time: self.time, wall_forces: &self.wall_force }).is_break() {
                    break;
                }
            }
            return taken;
        }
        while taken < n {
            self.advance_to_forces(taken > 0, &mut Instant::now());
            self.count_step();
            taken += 1;
            if each(StepForces { step: self.step, time: self.time, wall_forces: &self.wall_force }).is_break() {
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
        let (g, dt) = (self.gravity, self.dt);
        let team = self.team.clone();
        let team = team.as_deref();
        let members = team.map_or(1, Team::threads);
        let n = self.particles.len();
        let chunks = n.div_ceil(CHUNK);
        self.chunk_sums.clear();
        self.chunk_sums.resize(chunks, 0.0);
        self.member_max.clear();
        self.member_max.resize(members, [0.0; 2]);
        {
            let Particles { x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz, mass, inv_mass, inv_inertia, .. } = &mut self.particles;
            let columns = [x, y, z, vx, vy, vz, wx, wy, wz].map(|c| Disjoint::new(&mut c[..n]));
            let travel = Disjoint::new(&mut self.travel[..n]);
            let frames = self.frames.each_ref().map(|c| &c[..n]);
            let gravity_work = Disjoint::new(&mut self.chunk_sums);
            let max_v2 = Disjoint::new(&mut self.member_max);
            let frame_v = self.stats.frame;
            let (f, torque, mass, inv_mass, inv_inertia) = ([&*fx, &*fy, &*fz], [&*tx, &*ty, &*tz], &*mass, &*inv_mass, &*inv_inertia);
            run(team, &|t| {
                let r = share(n, members, t, CHUNK);
                // SAFETY (every `range` below): the members' shares are disjoint.
                let [x, y, z, vx, vy, vz, wx, wy, wz] = columns.each_ref().map(|c| unsafe { c.range(r.clone()) });
                let (force, torque) = (f.map(|c| &c[r.clone()]), torque.map(|c| &c[r.clone()]));
                let travel = unsafe { travel.range(r.clone()) };
                let (inv_mass, inv_inertia) = (&inv_mass[r.clone()], &inv_inertia[r.clone()]);
                let frame = frames.map(|c| &c[r.clone()]);
                // With the largest |v|² and |v − V|² (V the list's frame) of the drift.
                let v2 = kick_drift_travel([x, y, z], [&mut *vx, &mut *vy, &mut *vz], [wx, wy, wz], force, torque, inv_mass, inv_inertia, travel, g, frame, frame_v, dt, pending_kick);
                if g != [0.0; 3] {
                    // Σ m g·Δx with Δx = v Δt, the drift above, per chunk.
                    let sums = unsafe { gravity_work.range(r.start / CHUNK..r.end.div_ceil(CHUNK)) };
                    for (c, sum) in sums.iter_mut().enumerate() {
                        let lo = c * CHUNK;
                        let hi = (lo + CHUNK).min(r.len());
                        *sum = (lo..hi).map(|k| mass[r.start + k] * (g[0] * vx[k] + g[1] * vy[k] + g[2] * vz[k])).fold(0.0, |a, b| a + b);
                    }
                }
                let slot = unsafe { max_v2.range(t..t + 1) };
                slot[0] = v2;
            });
        }
        if g != [0.0; 3] {
            self.gravity_work += self.chunk_sums.iter().fold(0.0, |a, b| a + b) * self.dt;
        }
        let [v2, u2] = self.member_max.iter().fold([0.0f64; 2], |[a, b], &[c, d]| [a.max(c), b.max(d)]);
        let moved = v2.sqrt() * self.dt;
        self.stats.displacement += moved;
        self.stats.frame_displacement += u2.sqrt() * self.dt;
        self.stats.displacement_since_sort += moved;
        self.steps_since_build += 1;
        self.seconds.integrate += lap(clock);
    }

    /// The second half kick of a step, with the forces just computed.
    fn second_half_kick(&mut self) {
        let (h, g) = (0.5 * self.dt, self.gravity);
        let team = self.team.clone();
        let team = team.as_deref();
        let members = team.map_or(1, Team::threads);
        let n = self.particles.len();
        {
            let Particles { vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz, inv_mass, inv_inertia, .. } = &mut self.particles;
            let columns = [vx, vy, vz, wx, wy, wz].map(|c| Disjoint::new(&mut c[..n]));
            let (f, torque, inv_mass, inv_inertia) = ([&*fx, &*fy, &*fz], [&*tx, &*ty, &*tz], &*inv_mass, &*inv_inertia);
            run(team, &|t| {
                let r = share(n, members, t, CHUNK);
                // SAFETY: the members' shares are disjoint.
                let [vx, vy, vz, wx, wy, wz] = columns.each_ref().map(|c| unsafe { c.range(r.clone()) });
                let (force, torque) = (f.map(|c| &c[r.clone()]), torque.map(|c| &c[r.clone()]));
                kicks([vx, vy, vz], [wx, wy, wz], force, torque, &inv_mass[r.clone()], &inv_inertia[r.clone()], g, h);
            });
        }
    }

    /// Rebuilds the contact candidates where needed: every step in reference mode; in
    /// Verlet mode when `Σ v_max Δt` since the last build exceeds `s/2` (each particle has
    /// then possibly moved half the skin, so an unlisted pair could touch), or when a Morton
    /// re-sort is due.
    fn update_contacts(&mut self, initial: bool) {
        let due = match self.options.neighbours {
            NeighbourMode::Reference => true,
            NeighbourMode::Verlet => {
                let s = &self.stats;
                let walls = !self.walls.is_empty() && s.displacement > WALL_REBUILD_FRACTION * self.skin;
                (s.frame_displacement > REBUILD_FRACTION * self.skin || walls) && !self.options.skip_skin_check
            }
        };
        if initial || due || self.resort_due(false) {
            self.rebuild(initial);
        }
    }

    /// Rebuilds the neighbour list now (Morton re-sorting first if the rule says so). The
    /// trajectory does not depend on when the list is rebuilt, so this is always safe, e.g.
    /// after particles were moved by hand.
    pub fn rebuild_contacts(&mut self) {
        self.rebuild(false);
    }

    /// Empties the awake set and its forces ([`World::pair_contacts`]; its springs are the
    /// list's) and the wall contacts' forces ([`World::wall_contacts`]): their entries are
    /// stale once the lists are rebuilt or replaced.
    fn forget_awake(&mut self) {
        self.awake_forces.resize(0);
        self.wall_contact_forces.resize(0);
    }

    fn rebuild(&mut self, initial: bool) {
        self.forget_awake();
        if self.resort_due(initial) {
            self.resort();
        }
        let margin = match self.options.neighbours {
            NeighbourMode::Reference => 0.0,
            NeighbourMode::Verlet => self.skin,
        };
        let pairs = &mut self.pairs;
        self.search.find_with(self.team.as_deref(), Spheres::of(&self.particles), margin, &mut pairs.next_first, &mut pairs.next_second, &mut pairs.next_keys);
        pairs.commit();
        let p = &self.particles;
        // Travels restart from the build, in frames moving at each particle's velocity now;
        // every candidate's horizon from its gap now. A pair apart now (a finite horizon) is
        // skipped until it can touch, so its spring is set now to what the law gives a pair
        // apart: zero. It may still hold the spring of the last evaluation if it parted in the
        // drift just before this build.
        self.travel.clear();
        self.travel.resize(p.len(), 0.0);
        for (frame, v) in self.frames.iter_mut().zip([&p.vx, &p.vy, &p.vz]) {
            frame.clear();
            frame.extend_from_slice(v);
        }
        self.steps_since_build = 0;
        set_frame_speeds(&self.frames, &pairs.first, &pairs.second, &mut self.frame_speeds);
        self.horizons.clear();
        self.horizons.extend(pairs.first.iter().zip(&pairs.second).map(|(&i, &j)| horizon::stored_horizon(pair_horizon(p, i, j, 0.0))));
        // A stored horizon is −∞ exactly where the horizon is `ALWAYS`.
        for (spring, &h) in pairs.springs.iter_mut().zip(&self.horizons) {
            if h != f32::NEG_INFINITY {
                *spring = [0.0; 3];
            }
        }

        // Wall candidates, ordered by (particle id, wall).
        let wc = &mut self.wall_contacts;
        let order = &mut self.wall_candidates;
        order.clear();
        for (w, wall) in self.walls.iter().enumerate() {
            for k in 0..p.len() {
                if let Some(sp) = wall.shape.surface(p.position(k)) {
                    if sp.overlap(p.radius[k] + margin) > 0.0 {
                        order.push((contact_key(p.id[k], w as u32), k as u32, w as u32));
                    }
                }
            }
        }
        order.sort_unstable_by_key(|&(key, _, _)| key);
        wc.next_first.clear();
        wc.next_second.clear();
        wc.next_keys.clear();
        for &(key, k, w) in order.iter() {
            wc.next_keys.push(key);
            wc.next_first.push(k);
            wc.next_second.push(w);
        }
        wc.commit();
        self.stats.builds += 1;
        self.stats.displacement = 0.0;
        self.stats.frame_displacement = 0.0;
        self.stats.frame = list_frame(p);
    }

    fn resort_due(&self, initial: bool) -> bool {
        match self.options.resort {
            Resort::Never => false,
            Resort::AfterCells(cells) => initial || self.stats.displacement_since_sort > cells * self.cell_width,
        }
    }


    /// Permutes the particles into Morton order of their cells (cells of the list's width,
    /// `2 R_max + s`) and rewrites the pair list and its springs in the new slots.
    fn resort(&mut self) {
        let h = self.cell_width;
        let p = &self.particles;
        let n = p.len();
        let lo = [p.x.iter(), p.y.iter(), p.z.iter()].map(|c| c.fold(f64::INFINITY, |a, &b| a.min(b)));
        self.morton_codes.clear();
        for k in 0..n {
            self.morton_codes.push(morton::encode(
                morton::cell_coordinate(p.x[k], lo[0], h),
                morton::cell_coordinate(p.y[k], lo[1], h),
                morton::cell_coordinate(p.z[k], lo[2], h),
            ));
        }
        self.morton_order.resize(n, 0);
        self.morton_keys.resize(n, (0, 0));
        morton::sort_order(&self.morton_codes, &mut self.morton_order, &mut self.morton_keys);
        self.new_slot.resize(n, 0);
        for (new, &old) in self.morton_order.iter().enumerate() {
            self.new_slot[old as usize] = new as u32;
        }
        self.particles.permute(&self.morton_order, &mut self.permute_scratch);
        self.pairs.remap_pairs(&self.new_slot);
        self.stats.resorts += 1;
        self.stats.displacement_since_sort = 0.0;
    }

    /// Contact forces and torques at the current positions; `spring_dt` is the time over
    /// which the tangential springs advance (0 at set-up).
    /// `clock` times the phases (see [`PhaseSeconds`]).
    fn compute_forces(&mut self, spring_dt: f64, clock: &mut Instant) {
        let team = self.team.clone();
        let team = team.as_deref();
        let members = team.map_or(1, Team::threads);
        let len = self.pairs.len();
        let simd_kernel = self.options.kernel == Kernel::Simd;
        let frames = Frames { speeds: &self.frame_speeds, time: horizon::frame_time(self.steps_since_build, self.dt) };
        // Which candidates wake (only those whose horizon has been reached can touch:
        // `granula_kernels::horizon`; the others keep zero force and a zero spring), per
        // chunk of the list. The test writes each woken candidate's slots beside its list
        // index, while the list's slots are in registers: the contact stage does not read the
        // list again for them. Each member writes its chunks' woken candidates one after the
        // other from the start of its share of the list (a chunk's output starts at or before
        // the chunk itself, so within the share), and the members' runs are then moved
        // together: with one thread nothing is moved.
        let chunks = len.div_ceil(CHUNK);
        for column in [&mut self.awake, &mut self.awake_first, &mut self.awake_second] {
            if column.len() < len {
                column.resize(len, 0);
            }
        }
        self.member_woken.clear();
        self.member_woken.resize(members, 0..0);
        {
            let (awake, awake_first, awake_second) = (Disjoint::new(&mut self.awake[..len]), Disjoint::new(&mut self.awake_first[..len]), Disjoint::new(&mut self.awake_second[..len]));
            let runs = Disjoint::new(&mut self.member_woken);
            let (pairs, travel, horizons) = (&self.pairs, &self.travel, &self.horizons);
            let use_horizons = self.options.horizons;
            run(team, &|t| {
                let mine = share(chunks, members, t, 1);
                let start = (mine.start * CHUNK).min(len);
                let mut end = start;
                for c in mine {
                    let r = c * CHUNK..((c + 1) * CHUNK).min(len);
                    let at = end..end + r.len();
                    // SAFETY: `at` lies in this member's share of the list (`end ≤ r.start`),
                    // disjoint from the other members' shares; the slices of one chunk are
                    // dropped before the next chunk's are taken.
                    let mut out = unsafe { horizon::Woken { index: awake.range(at.clone()), first: awake_first.range(at.clone()), second: awake_second.range(at) } };
                    let (list_first, list_second) = (&pairs.first[r.clone()], &pairs.second[r.clone()]);
                    let count = if use_horizons {
                        horizon::wake_into(travel, list_first, list_second, &horizons[r.clone()], &frames.speeds[r.clone()], frames.time, &mut out)
                    } else {
                        out.first.copy_from_slice(list_first);
                        out.second.copy_from_slice(list_second);
                        r.len()
                    };
                    for (a, k) in out.index[..count].iter_mut().zip(0u32..) {
                        *a = if use_horizons { *a + r.start as u32 } else { r.start as u32 + k };
                    }
                    end += count;
                }
                // SAFETY: each member writes its own entry.
                let slot = unsafe { runs.range(t..t + 1) };
                slot[0] = start..end;
            });
        }
        let mut n_awake = 0;
        for run in &self.member_woken {
            if run.start != n_awake {
                for column in [&mut self.awake, &mut self.awake_first, &mut self.awake_second] {
                    column.copy_within(run.clone(), n_awake);
                }
            }
            n_awake += run.len();
        }
        self.stats.listed += len as u64;
        self.stats.evaluated += n_awake as u64;
        self.awake_forces.resize(n_awake);
        let blocks = n_awake.div_ceil(KERNEL_BLOCK);
        self.block_tallies.clear();
        self.block_tallies.resize(blocks, StageTally::default());
        if self.lane_scratch.len() < members {
            self.lane_scratch.resize(members, LaneScratch::default());
        }
        self.member_seconds.clear();
        self.member_seconds.resize(members, 0.0);
        // Each member: the forces of the awake candidates of its blocks, with their springs
        // updated in the list (their entries lie in a range of the list of its own: the awake
        // indices ascend).
        {
            let awake = &self.awake[..n_awake];
            let list_cut = |a: usize| list_cut(awake, len, a);
            let list_springs = Disjoint::new(&mut self.pairs.springs[..len]);
            let (awake_first, awake_second) = (&self.awake_first[..n_awake], &self.awake_second[..n_awake]);
            let PairForces { in_contact, fx, fy, fz, cx, cy, cz } = &mut self.awake_forces;
            let out = (Disjoint::new(&mut in_contact[..]), [fx, fy, fz, cx, cy, cz].map(|c| Disjoint::new(&mut c[..])));
            let tallies = Disjoint::new(&mut self.block_tallies[..]);
            let scratch = Disjoint::new(&mut self.lane_scratch[..]);
            let laws = &self.laws;
            let (variant, width) = (self.variant, self.options.lanes);
            // With horizons the awake candidates are nearly all contacts (the horizons leave
            // out those apart): no rejection pass before the law. Without, about half of a
            // dense packing's listed candidates are apart.
            let candidates = if self.options.horizons { simd::Candidates::Touching } else { simd::Candidates::Listed };
            // The energies are found when asked (`pair_elastic_energy`); only the ledger needs
            // the tangential dashpot's loss of every evaluation.
            let sums = if self.options.energy_ledger { simd::Tally::Energies } else { simd::Tally::Contacts };
            let (balance, seconds) = (&self.kernel_balance, Disjoint::new(&mut self.member_seconds[..]));
            let (horizons, p, travel) = (Disjoint::new(&mut self.horizons[..len]), &self.particles, &self.travel);
            // Spheres of one size are read with their radius and mass splatted (the same
            // values, two columns fewer to gather: README, "Uniform spheres"); the check is one
            // pass over two columns per step, where the kernel runs once per block.
            let uniform = if self.uniform_spheres && simd_kernel { simd::UniformSpheres::of(p) } else { None };
            let spheres = uniform.map_or(simd::Spheres::Columns(p), simd::Spheres::Uniform);
            let stage = |t: usize| {
                let clock = Instant::now();
                let (mine, a) = if simd_kernel {
                    let mine = balance.cut(blocks, members, t, 1);
                    let a = (mine.start * KERNEL_BLOCK).min(n_awake)..(mine.end * KERNEL_BLOCK).min(n_awake);
                    (mine, a)
                } else {
                    (0..blocks, 0..n_awake)
                };
                let list = list_cut(a.start)..list_cut(a.end);
                // SAFETY (every `range` below): the members' block ranges are disjoint, so
                // are their awake ranges `a`, their list ranges `list`, and `t`.
                let (first, second) = (&awake_first[a.clone()], &awake_second[a.clone()]);
                let in_contact = unsafe { out.0.range(a.clone()) };
                let [fx, fy, fz, cx, cy, cz] = out.1.each_ref().map(|c| unsafe { c.range(a.clone()) });
                if simd_kernel {
                    let springs_l = unsafe { list_springs.range(list.clone()) };
                    let tallies = unsafe { tallies.range(mine.clone()) };
                    let scratch = &mut unsafe { scratch.range(t..t + 1) }[0];
                    let mut forces = PairForcesMut::from_columns(&mut *in_contact, fx, fy, fz, cx, cy, cz);
                    for (b, tally) in mine.zip(tallies) {
                        let block = b * KERNEL_BLOCK - a.start..((b + 1) * KERNEL_BLOCK).min(n_awake) - a.start;
                        let (these, rest) = forces.split_at(block.len());
                        forces = rest;
                        let springs = simd::ListedSprings::new(springs_l, &awake[a.start + block.start..a.start + block.end], list.start);
                        *tally = simd::pair_forces_variant(variant, width, candidates, sums, spheres, &first[block.clone()], &second[block], laws, springs, spring_dt, scratch, these);
                    }
                    // Back into the list while this member's results are in cache.
                    let horizons_l = unsafe { horizons.range(list.clone()) };
                    write_back(&awake[a], list.start, first, second, in_contact, horizons_l, p, travel, &frames);
                }
                // SAFETY: each member writes its own entry.
                let slot = unsafe { seconds.range(t..t + 1) };
                slot[0] = clock.elapsed().as_secs_f64();
            };
            match (simd_kernel, team) {
                (true, Some(team)) => team.broadcast(&stage),
                _ => stage(0),
            }
        }
        if simd_kernel {
            self.kernel_balance.update(&self.member_seconds);
        }
        self.pair_tally = if simd_kernel {
            tree_sum(&self.block_tallies)
        } else {
            let (awake, springs) = (&self.awake[..n_awake], &mut self.pairs.springs);
            self.awake_springs.clear();
            self.awake_springs.extend(awake.iter().map(|&k| springs[k as usize]));
            let tally = reference::pair_forces(&self.particles, &self.awake_first[..n_awake], &self.awake_second[..n_awake], &self.laws, &mut self.awake_springs, spring_dt, &mut self.awake_forces);
            for (&k, &spring) in awake.iter().zip(&self.awake_springs) {
                springs[k as usize] = spring;
            }
            tally
        };
        if !simd_kernel {
            // The reference kernel ran on all awake candidates at once: back into the list.
            let awake = &self.awake[..n_awake];
            let (p, travel, f) = (&self.particles, &self.travel, &self.awake_forces);
            write_back(awake, 0, &self.awake_first[..n_awake], &self.awake_second[..n_awake], &f.in_contact, &mut self.horizons[..len], p, travel, &frames);
        }
        self.seconds.pair_forces += lap(clock);
        self.accumulate(team);
        self.seconds.accumulate += lap(clock);
        let wc = &mut self.wall_contacts;
        self.wall_force.iter_mut().for_each(|f| *f = [0.0; 3]);
        let out = &mut self.wall_contact_forces;
        self.wall_tally = reference::wall_forces(
            &mut self.particles,
            &wc.first,
            &wc.second,
            &self.walls,
            &self.part_offset,
            &self.laws,
            &mut wc.springs,
            spring_dt,
            &mut self.wall_force,
            out,
        );
        self.ledger.tangential_damping += self.pair_tally.tangential_damping_loss + self.wall_tally.tangential_damping_loss;
        if let Some(BodyForce(body)) = &self.body_force {
            let p = &mut self.particles;
            for k in 0..p.len() {
                let f = body(BodyState { id: p.id[k], position: p.position(k), velocity: p.velocity(k), mass: p.mass[k], radius: p.radius[k], time: self.time });
                p.fx[k] += f[0];
                p.fy[k] += f[1];
                p.fz[k] += f[2];
            }
        }
        self.seconds.wall_forces += lap(clock);
    }

    /// [`reference::scatter_pairs`] of the awake pairs, with the particle slots split into
    /// one range per member, each summed by [`reference::scatter_pairs_range`] (or, with
    /// the SIMD kernel, its one-line-per-slot form [`simd::scatter_pairs_range`]): the same
    /// bits as the serial pass for any split. A range starts where its member's share of
    /// the awake pairs starts.
    fn accumulate(&mut self, team: Option<&Team>) {
        let n_awake = self.awake_forces.in_contact.len();
        let (first, second, f) = (&self.awake_first[..n_awake], &self.awake_second[..n_awake], &self.awake_forces);
        let n = self.particles.len();
        let packed = self.options.kernel == Kernel::Simd;
        let members = team.map_or(1, Team::threads);
        if self.sum_scratch.len() < members {
            self.sum_scratch.resize(members, simd::SumScratch::default());
        }
        let Some(team) = team else {
            if packed {
                simd::scatter_pairs(&mut self.particles, first, second, f, &mut self.sum_scratch[0]);
            } else {
                reference::scatter_pairs(&mut self.particles, first, second, f);
            }
            return;
        };
        let starts = &mut self.range_starts;
        starts.clear();
        starts.push(0);
        for t in 1..members {
            if let Some(&slot) = first.get(self.accumulate_balance.cut(first.len(), members, t, 1).start) {
                let slot = slot as usize;
                if slot > *starts.last().unwrap_or(&0) && slot < n {
                    starts.push(slot);
                }
            }
        }
        starts.push(n);
        let starts = &*starts;
        let Particles { fx, fy, fz, tx, ty, tz, radius, .. } = &mut self.particles;
        let sums = [fx, fy, fz, tx, ty, tz].map(|c| Disjoint::new(&mut c[..n]));
        let radius = &radius[..n];
        let scratch = Disjoint::new(&mut self.sum_scratch[..]);
        self.member_seconds.clear();
        self.member_seconds.resize(members, 0.0);
        let seconds = Disjoint::new(&mut self.member_seconds[..]);
        team.broadcast(&|t| {
            let clock = Instant::now();
            let Some(&lo) = starts.get(t).filter(|_| t + 1 < starts.len()) else {
                return;
            };
            let r = lo..starts[t + 1];
            // SAFETY: the ranges between consecutive starts are disjoint.
            let [fx, fy, fz, tx, ty, tz] = sums.each_ref().map(|c| unsafe { c.range(r.clone()) });
            let own = first.partition_point(|&i| (i as usize) < lo);
            let sums = ForceSums { fx, fy, fz, tx, ty, tz };
            if packed {
                // SAFETY: each member uses its own scratch.
                let scratch = &mut unsafe { scratch.range(t..t + 1) }[0];
                simd::scatter_pairs_range(lo, sums, &radius[r], first, second, f, own, scratch);
            } else {
                reference::scatter_pairs_range(lo, sums, &radius[r], first, second, f, own);
            }
            // SAFETY: each member writes its own entry.
            let slot = unsafe { seconds.range(t..t + 1) };
            slot[0] = clock.elapsed().as_secs_f64();
        });
        // A range left empty (equal starts) reports no time and keeps its share.
        if starts.len() == members + 1 {
            self.accumulate_balance.update(&self.member_seconds);
        }
    }
}

impl World {
    /// Writes everything the next step depends on that the scene and options do not give
    /// (see `crate::checkpoint`).
    pub(crate) fn encode_state(&self, e: &mut crate::checkpoint::Encoder) {
        let p = &self.particles;
        for c in [&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz, &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia] {
            e.f64s(c);
        }
        e.u16s(&p.material);
        e.u32s(&p.id);
        e.f64(self.time);
        e.u64(self.step);
        for (list, springs) in [(&self.pairs, &self.pairs.springs), (&self.wall_contacts, &self.wall_contacts.springs)] {
            e.u32s(&list.first);
            e.u32s(&list.second);
            e.u64s(&list.keys);
            e.vec3s(springs);
        }
        e.f64s(&self.horizons.iter().map(|&h| f64::from(h)).collect::<Vec<_>>());
        e.f64s(&self.travel);
        for frame in &self.frames {
            e.f64s(frame);
        }
        e.u64(self.steps_since_build);
        let s = &self.stats;
        for v in [s.builds, s.resorts, s.listed, s.evaluated] {
            e.u64(v);
        }
        e.f64(s.displacement);
        e.f64(s.displacement_since_sort);
        for c in s.frame {
            e.f64(c);
        }
        e.f64(s.frame_displacement);
        let l = &self.ledger;
        for tz in [&l.normal_damping, &l.tangential] {
            e.f64(tz.sum);
            e.u64(u64::from(tz.first.is_some()));
            e.f64(tz.first.unwrap_or(0.0));
            e.f64(tz.last);
        }
        e.f64(l.tangential_damping);
        e.f64(l.initial_spring_energy);
        e.f64(self.gravity_work);
        for tally in [&self.pair_tally, &self.wall_tally] {
            e.u64(tally.contacts as u64);
            e.f64(tally.normal_energy);
            e.f64(tally.spring_energy);
            e.f64(tally.tangential_damping_loss);
        }
        e.vec3s(&self.wall_force);
    }

    /// Reads what [`World::encode_state`] wrote into this world (built from the same scene
    /// and options); checks that every column has the particle count and every slot is in range.
    pub(crate) fn decode_state(&mut self, d: &mut crate::checkpoint::Decoder<'_>) -> Result<(), String> {
        let n = self.particles.len();
        // What the scene fixes for each particle, by stable id: the checkpoint must agree.
        let fresh = self.particles.clone();
        let mut slot_of_id = vec![0usize; n];
        for (k, &id) in fresh.id.iter().enumerate() {
            slot_of_id[id as usize] = k;
        }
        let column = |d: &mut crate::checkpoint::Decoder<'_>, name: &str| -> Result<Vec<f64>, String> {
            let c = d.f64s()?;
            if c.len() != n {
                return Err(format!("particle column {name} has {} entries, the scene {n} particles", c.len()));
            }
            Ok(c)
        };
        let p = &mut self.particles;
        for (name, c) in [
            ("x", &mut p.x), ("y", &mut p.y), ("z", &mut p.z), ("vx", &mut p.vx), ("vy", &mut p.vy), ("vz", &mut p.vz),
            ("wx", &mut p.wx), ("wy", &mut p.wy), ("wz", &mut p.wz), ("fx", &mut p.fx), ("fy", &mut p.fy), ("fz", &mut p.fz),
            ("tx", &mut p.tx), ("ty", &mut p.ty), ("tz", &mut p.tz), ("radius", &mut p.radius), ("mass", &mut p.mass),
            ("inv_mass", &mut p.inv_mass), ("inv_inertia", &mut p.inv_inertia),
        ] {
            *c = column(d, name)?;
        }
        p.material = d.u16s()?;
        p.id = d.u32s()?;
        if p.material.len() != n || p.id.len() != n {
            return Err("particle ids or materials do not match the particle count".into());
        }
        let mut seen = vec![false; n];
        for &id in &p.id {
            match seen.get_mut(id as usize) {
                Some(s) if !*s => *s = true,
                _ => return Err(format!("particle id {id} is out of range or repeated")),
            }
        }
        for k in 0..n {
            let f = slot_of_id[p.id[k] as usize];
            let same = p.material[k] == fresh.material[f]
                && [(p.radius[k], fresh.radius[f]), (p.mass[k], fresh.mass[f]), (p.inv_mass[k], fresh.inv_mass[f]), (p.inv_inertia[k], fresh.inv_inertia[f])]
                    .iter()
                    .all(|(a, b)| a.to_bits() == b.to_bits());
            if !same {
                return Err(format!("particle {}: material, radius or mass differ from the scene's", p.id[k]));
            }
        }
        self.time = d.f64()?;
        self.step = d.u64()?;
        let walls = self.walls.len() as u32;
        for (k, list) in [&mut self.pairs, &mut self.wall_contacts].into_iter().enumerate() {
            list.first = d.u32s()?;
            list.second = d.u32s()?;
            list.keys = d.u64s()?;
            list.springs = d.vec3s()?;
            let m = list.first.len();
            if list.second.len() != m || list.keys.len() != m || list.springs.len() != m {
                return Err("a contact list's columns differ in length".into());
            }
            let bad = list.first.iter().zip(&list.second).any(|(&a, &b)| {
                (a as usize) >= n || if k == 0 { (b as usize) >= n || a >= b } else { b >= walls }
            });
            if bad {
                return Err("a contact list refers to a particle or wall that does not exist".into());
            }
        }
        self.horizons = d.f64s()?.into_iter().map(horizon::stored_horizon).collect();
        self.travel = d.f64s()?;
        for frame in &mut self.frames {
            *frame = d.f64s()?;
        }
        self.steps_since_build = d.u64()?;
        if self.horizons.len() != self.pairs.first.len() || self.travel.len() != n || self.frames.iter().any(|f| f.len() != n) {
            return Err("horizons, travels or frames do not match the contact list or the particles".into());
        }
        set_frame_speeds(&self.frames, &self.pairs.first, &self.pairs.second, &mut self.frame_speeds);
        let s = &mut self.stats;
        s.builds = d.u64()?;
        s.resorts = d.u64()?;
        s.listed = d.u64()?;
        s.evaluated = d.u64()?;
        s.displacement = d.f64()?;
        s.displacement_since_sort = d.f64()?;
        s.frame = [d.f64()?, d.f64()?, d.f64()?];
        s.frame_displacement = d.f64()?;
        for k in 0..2 {
            let sum = d.f64()?;
            let has_first = d.u64()? != 0;
            let first = d.f64()?;
            let last = d.f64()?;
            let tz = Trapezoid { sum, first: has_first.then_some(first), last };
            if k == 0 {
                self.ledger.normal_damping = tz;
            } else {
                self.ledger.tangential = tz;
            }
        }
        self.ledger.tangential_damping = d.f64()?;
        self.ledger.initial_spring_energy = d.f64()?;
        self.gravity_work = d.f64()?;
        for k in 0..2 {
            let tally = StageTally { contacts: d.u64()? as usize, normal_energy: d.f64()?, spring_energy: d.f64()?, tangential_damping_loss: d.f64()? };
            if k == 0 {
                self.pair_tally = tally;
            } else {
                self.wall_tally = tally;
            }
        }
        let wall_force = d.vec3s()?;
        if wall_force.len() != self.wall_force.len() {
            return Err("wall force parts do not match the scene's walls".into());
        }
        self.wall_force = wall_force;
        // Buffers of the last evaluation (pair_contacts): empty until the next step.
        self.forget_awake();
        Ok(())
    }

    /// Adds the work of the latest contact forces on the current (full-step) velocities to
    /// the energy ledger. Reads the state only.
    fn record_work(&mut self) {
        let (first, second) = self.awake_slots();
        let pairs = reference::pair_power(&self.particles, first, second, &self.laws, &self.awake_forces);
        let walls = reference::wall_power(
            &self.particles,
            &self.wall_contacts.first,
            &self.wall_contacts.second,
            &self.walls,
            &self.laws,
            &self.wall_contact_forces,
        );
        let power = pairs.plus(&walls);
        self.ledger.normal_damping.push(-power.normal_damping * self.dt);
        self.ledger.tangential.push(-power.tangential * self.dt);
    }
}

/// The frame speeds of the list's candidates and the frames' time since the build
/// (`granula_kernels::horizon`).
struct Frames<'a> {
    /// Frame speed of every listed candidate (list indices).
    speeds: &'a [f32],
    time: f64,
}

/// The horizons of the awake candidates `awake` (list indices; their entries, from `first`,
/// `second`, `in_contact`) written back into the list's horizons from list index
/// `list_start` on: a pair found apart gets its new horizon. A contact keeps the horizon it
/// woke by (or [`horizon::ALWAYS`]): reaches only grow until the next build, so it stays
/// awake.
#[allow(clippy::too_many_arguments)]
fn write_back(awake: &[u32], list_start: usize, first: &[u32], second: &[u32], in_contact: &[bool], horizons: &mut [f32], p: &Particles, travel: &[f64], frames: &Frames) {
    for (q, &k) in awake.iter().enumerate() {
        if !in_contact[q] {
            let (i, j) = (first[q], second[q]);
            let reach = horizon::reach(travel[i as usize], travel[j as usize], f64::from(frames.speeds[k as usize]), frames.time);
            horizons[k as usize - list_start] = horizon::stored_horizon(pair_horizon(p, i, j, reach));
        }
    }
}

/// The list's frame velocity for the particles' velocities now: the centre of the box that
/// holds them, so the largest `|v_k − V|` is at most half the box's diagonal. Any `V` is
/// safe: it only sets how soon the skin is used up. NaN components are passed over (`min`,
/// `max`); a component is zero without particles or where a velocity is infinite (the
/// stability watch reports those).
fn list_frame(p: &Particles) -> Vec3 {
    let centre = |c: &[f64]| {
        let (lo, hi) = c.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        let mid = 0.5 * lo + 0.5 * hi;
        if mid.is_finite() { mid } else { 0.0 }
    };
    [centre(&p.vx), centre(&p.vy), centre(&p.vz)]
}

/// [`horizon::horizon`] of the pair of slots `(i, j)` at the current positions, with its
/// reach `reach`.
#[inline]
fn pair_horizon(p: &Particles, i: u32, j: u32, reach: f64) -> f64 {
    let (i, j) = (i as usize, j as usize);
    let (rx, ry, rz) = (p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]);
    horizon::horizon(rx * rx + ry * ry + rz * rz, p.radius[i] + p.radius[j], reach)
}

/// [`horizon::frame_speed`] of every candidate `(first[k], second[k])` with the frame
/// velocities `frames` (three columns), into `speeds`.
fn set_frame_speeds(frames: &[Vec<f64>; 3], first: &[u32], second: &[u32], speeds: &mut Vec<f32>) {
    let [fx, fy, fz] = frames;
    let frame = |k: u32| [fx[k as usize], fy[k as usize], fz[k as usize]];
    speeds.clear();
    speeds.extend(first.iter().zip(second).map(|(&i, &j)| horizon::stored_speed(horizon::frame_speed(frame(i), frame(j)))));
}

/// Particles (or candidates) per task of the parallel column passes. Sums over particles are
/// taken chunk by chunk of this fixed size and the chunk sums added in order, so their bits
/// do not depend on the thread count.
const CHUNK: usize = 2048;

/// Awake candidates per block of the SIMD contact stage: the blocks are the tasks of the
/// threads, and their tallies are added in a fixed tree over the blocks.
const KERNEL_BLOCK: usize = 256;

/// What [`fastest_lanes`] measured: the lane width it picked and the best time per step of
/// the contact stage (pair forces) it measured with 4 and with 8 lanes, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LaneChoice {
    /// The faster width.
    pub lanes: Width,
    /// Contact-stage seconds per step with 4 lanes and with 8.
    pub seconds_per_step: [f64; 2],
}

/// The lane width whose contact stage runs `scene` faster on this machine with `options`
/// (whose `lanes` is ignored): two worlds, one per width, each take three rounds of
/// [`LANE_TRIAL_STEPS`] steps from the scene's start in turn, and the width with the lower
/// best round wins. Both widths give the same bits (`tests/threads.rs`), so the choice changes
/// only the speed; which one is faster depends on the CPU (eight lanes are one AVX-512
/// register where the CPU has AVX-512, two AVX2 registers otherwise: README, "Instruction
/// set"). Costs two world set-ups and `6 × LANE_TRIAL_STEPS` steps.
pub fn fastest_lanes(scene: &Scene, options: WorldOptions) -> LaneChoice {
    let mut worlds = [Width::X4, Width::X8].map(|lanes| World::with_options(scene, WorldOptions { lanes, ..options }));
    let mut best = [f64::INFINITY; 2];
    for _ in 0..3 {
        for (world, best) in worlds.iter_mut().zip(&mut best) {
            let before = world.phase_seconds().pair_forces;
            world.steps_while(LANE_TRIAL_STEPS, |_| ControlFlow::Continue(()));
            *best = best.min((world.phase_seconds().pair_forces - before) / LANE_TRIAL_STEPS as f64);
        }
    }
    LaneChoice { lanes: if best[1] < best[0] { Width::X8 } else { Width::X4 }, seconds_per_step: best }
}

/// Steps per round of [`fastest_lanes`].
pub const LANE_TRIAL_STEPS: u64 = 20;

/// The thread count that [`WorldOptions::threads`] asks for: 0 means one per core.
pub fn resolved_threads(threads: usize) -> usize {
    if threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        threads
    }
}

/// Where the list entries of the awake candidates from `awake[a]` on start, for splitting a
/// list of `len` candidates into disjoint ranges along a split of the (ascending) awake
/// indices: 0 at the first split, `len` past the last awake candidate.
fn list_cut(awake: &[u32], len: usize, a: usize) -> usize {
    if a == 0 {
        0
    } else if a >= awake.len() {
        len
    } else {
        awake[a] as usize
    }
}

/// `f(t)` for every member `t` of `team`, or `f(0)` without a team.
fn run(team: Option<&Team>, f: &(dyn Fn(usize) + Sync)) {
    match team {
        Some(team) => team.broadcast(f),
        None => f(0),
    }
}

/// The sum of block tallies in a fixed binary tree (halves of `⌊len/2⌋` and the rest), so
/// that the energy sums do not depend on which thread computed which block.
fn tree_sum(tallies: &[StageTally]) -> StageTally {
    match tallies.len() {
        0 => StageTally::default(),
        1 => tallies[0],
        len => tree_sum(&tallies[..len / 2]).plus(&tree_sum(&tallies[len / 2..])),
    }
}
