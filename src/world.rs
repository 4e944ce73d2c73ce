//! The simulated world: particle columns, walls, pair constants, contact state, and the
//! velocity-Verlet time step (DESIGN.md, "Data flow of one run").

use granula_kernels::damping::damping_coefficients;
use granula_kernels::hertz_mindlin::PairLaw;
use granula_kernels::integrate::{drift, kick, spin_kick};
use granula_kernels::material::{effective_shear_modulus, effective_youngs_modulus, sphere_mass};
use granula_kernels::particles::{ParticleInit, Particles};
use granula_kernels::reference::{self, EnergyTally, LawTable, PairForces, WallBody};
use granula_kernels::vec3::Vec3;
use granula_kernels::walls::WallShape;

use crate::neighbour::{contact_key, transfer_springs, CellSearch, Spheres};
use crate::scene::Scene;

/// Cumulative energy bookkeeping, J (MODEL.md conventions; `energy.csv` columns).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// `Σ ½ m v²`.
    pub kinetic_translational: f64,
    /// `Σ ½ I ω²`.
    pub kinetic_rotational: f64,
    /// Elastic energy stored in the contacts now.
    pub elastic: f64,
    /// Work done on the particles by gravity since the start, `Σ m g·(x − x₀)`.
    pub gravity_work: f64,
    /// Energy dissipated by the dashpots since the start.
    pub dissipated_damping: f64,
    /// Energy dissipated by Coulomb slip since the start.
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

/// Contact pairs (or wall contacts) with their keys and tangential springs, kept sorted.
#[derive(Clone, Debug, Default)]
struct ContactList {
    first: Vec<u32>,
    second: Vec<u32>,
    keys: Vec<u64>,
    springs: Vec<Vec3>,
    next_first: Vec<u32>,
    next_second: Vec<u32>,
    next_keys: Vec<u64>,
    next_springs: Vec<Vec3>,
}

impl ContactList {
    /// Installs the candidates in `next_*`, carrying springs over by key.
    fn commit(&mut self) {
        transfer_springs(&self.keys, &self.springs, &self.next_keys, &mut self.next_springs);
        std::mem::swap(&mut self.first, &mut self.next_first);
        std::mem::swap(&mut self.second, &mut self.next_second);
        std::mem::swap(&mut self.keys, &mut self.next_keys);
        std::mem::swap(&mut self.springs, &mut self.next_springs);
    }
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
    search: CellSearch,
    pairs: ContactList,
    pair_forces: PairForces,
    wall_contacts: ContactList,
    wall_candidates: Vec<(u64, u32, u32)>,
    wall_force: Vec<Vec3>,
    contact_energy: EnergyTally,
    dissipated_damping: f64,
    dissipated_friction: f64,
    gravity_work: f64,
}

/// The pair law of two materials (or a material and a wall's material) in a scene.
pub fn pair_law(scene: &Scene, a: usize, b: usize) -> PairLaw {
    let (ma, mb) = (&scene.materials[a], &scene.materials[b]);
    let (e, mu) = scene.pair_values(a, b);
    let (gamma_n, gamma_t) = damping_coefficients(scene.damping, e);
    PairLaw {
        youngs_modulus: effective_youngs_modulus(ma.youngs_modulus, ma.poisson_ratio, mb.youngs_modulus, mb.poisson_ratio),
        shear_modulus: effective_shear_modulus(ma.youngs_modulus, ma.poisson_ratio, mb.youngs_modulus, mb.poisson_ratio),
        gamma_n,
        gamma_t,
        friction: mu,
    }
}

impl World {
    /// Builds the world of a validated scene and computes the forces of its initial state.
    pub fn new(scene: &Scene) -> World {
        let m = scene.materials.len();
        let mut laws = Vec::with_capacity(m * m);
        for a in 0..m {
            for b in 0..m {
                // Computed once per unordered pair so that the table is exactly symmetric.
                laws.push(if b < a { laws[b * m + a] } else { pair_law(scene, a, b) });
            }
        }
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
            laws: LawTable { materials: m, laws },
            walls,
            part_offset,
            dt: scene.dt,
            gravity: scene.gravity,
            time: 0.0,
            step: 0,
            search: CellSearch::default(),
            pairs: ContactList::default(),
            pair_forces: PairForces::default(),
            wall_contacts: ContactList::default(),
            wall_candidates: Vec::new(),
            wall_force: vec![[0.0; 3]; parts],
            contact_energy: EnergyTally::default(),
            dissipated_damping: 0.0,
            dissipated_friction: 0.0,
            gravity_work: 0.0,
        };
        // Initial forces without advancing the springs (as LAMMPS's setup with
        // shearupdate = 0): the first half kick needs F(0).
        world.compute_forces(0.0);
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

    /// Number of particle–particle and particle–wall contacts in the last force evaluation.
    pub fn contacts(&self) -> (usize, usize) {
        (self.pairs.keys.len(), self.wall_contacts.keys.len())
    }

    /// The particle–particle contacts of the last force evaluation, read-only: storage slots
    /// `(first[k], second[k])` (lower stable id first, sorted by id pair) and their forces.
    pub fn pair_contacts(&self) -> (&[u32], &[u32], &PairForces) {
        (&self.pairs.first, &self.pairs.second, &self.pair_forces)
    }

    /// Current energies.
    pub fn energy(&self) -> Energy {
        let p = &self.particles;
        let mut kt = 0.0;
        let mut kr = 0.0;
        for k in 0..p.len() {
            kt += 0.5 * p.mass[k] * (p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k] + p.vz[k] * p.vz[k]);
            kr += 0.5 / p.inv_inertia[k] * (p.wx[k] * p.wx[k] + p.wy[k] * p.wy[k] + p.wz[k] * p.wz[k]);
        }
        Energy {
            kinetic_translational: kt,
            kinetic_rotational: kr,
            elastic: self.contact_energy.elastic,
            gravity_work: self.gravity_work,
            dissipated_damping: self.dissipated_damping,
            dissipated_friction: self.dissipated_friction,
        }
    }

    /// One velocity-Verlet step: half kick, drift, forces at the new positions (with the
    /// half-step velocities), half kick.
    pub fn step(&mut self) {
        let h = 0.5 * self.dt;
        let g = self.gravity;
        let p = &mut self.particles;
        kick(&mut p.vx, &p.fx, &p.inv_mass, g[0], h);
        kick(&mut p.vy, &p.fy, &p.inv_mass, g[1], h);
        kick(&mut p.vz, &p.fz, &p.inv_mass, g[2], h);
        spin_kick(&mut p.wx, &p.tx, &p.inv_inertia, h);
        spin_kick(&mut p.wy, &p.ty, &p.inv_inertia, h);
        spin_kick(&mut p.wz, &p.tz, &p.inv_inertia, h);
        if g != [0.0; 3] {
            // Σ m g·Δx with Δx = v Δt, the drift below.
            let mut w = 0.0;
            for k in 0..p.len() {
                w += p.mass[k] * (g[0] * p.vx[k] + g[1] * p.vy[k] + g[2] * p.vz[k]);
            }
            self.gravity_work += w * self.dt;
        }
        drift(&mut p.x, &p.vx, self.dt);
        drift(&mut p.y, &p.vy, self.dt);
        drift(&mut p.z, &p.vz, self.dt);
        self.compute_forces(self.dt);
        let p = &mut self.particles;
        kick(&mut p.vx, &p.fx, &p.inv_mass, g[0], h);
        kick(&mut p.vy, &p.fy, &p.inv_mass, g[1], h);
        kick(&mut p.vz, &p.fz, &p.inv_mass, g[2], h);
        spin_kick(&mut p.wx, &p.tx, &p.inv_inertia, h);
        spin_kick(&mut p.wy, &p.ty, &p.inv_inertia, h);
        spin_kick(&mut p.wz, &p.tz, &p.inv_inertia, h);
        self.step += 1;
        self.time = self.step as f64 * self.dt;
    }

    /// Contact forces and torques at the current positions; `spring_dt` is the time over
    /// which the tangential springs advance (0 at set-up).
    fn compute_forces(&mut self, spring_dt: f64) {
        self.particles.clear_forces();
        let pairs = &mut self.pairs;
        self.search.find(
            Spheres::of(&self.particles),
            0.0,
            &mut pairs.next_first,
            &mut pairs.next_second,
            &mut pairs.next_keys,
        );
        pairs.commit();
        let pair_energy = reference::pair_forces(
            &self.particles,
            &pairs.first,
            &pairs.second,
            &self.laws,
            &mut pairs.springs,
            spring_dt,
            &mut self.pair_forces,
        );
        reference::accumulate_pairs(&mut self.particles, &pairs.first, &pairs.second, &self.pair_forces);

        // Wall contacts, ordered by (particle id, wall): checked against every wall.
        let wc = &mut self.wall_contacts;
        wc.next_first.clear();
        wc.next_second.clear();
        wc.next_keys.clear();
        let p = &self.particles;
        let order = &mut self.wall_candidates;
        order.clear();
        for (w, wall) in self.walls.iter().enumerate() {
            for k in 0..p.len() {
                if let Some(sp) = wall.shape.surface(p.position(k)) {
                    if sp.overlap(p.radius[k]) > 0.0 {
                        order.push((contact_key(p.id[k], w as u32), k as u32, w as u32));
                    }
                }
            }
        }
        order.sort_unstable_by_key(|&(key, _, _)| key);
        for &(key, k, w) in order.iter() {
            wc.next_keys.push(key);
            wc.next_first.push(k);
            wc.next_second.push(w);
        }
        wc.commit();
        self.wall_force.iter_mut().for_each(|f| *f = [0.0; 3]);
        let wall_energy = reference::wall_forces(
            &mut self.particles,
            &wc.first,
            &wc.second,
            &self.walls,
            &self.part_offset,
            &self.laws,
            &mut wc.springs,
            spring_dt,
            &mut self.wall_force,
        );
        self.contact_energy = EnergyTally {
            elastic: pair_energy.elastic + wall_energy.elastic,
            damping: pair_energy.damping + wall_energy.damping,
            friction: pair_energy.friction + wall_energy.friction,
        };
        self.dissipated_damping += self.contact_energy.damping;
        self.dissipated_friction += self.contact_energy.friction;
    }
}
