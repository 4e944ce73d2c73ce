//! The energy ledger: the work of the contact forces booked after every step, so that
//! `kinetic + elastic + dissipated − gravity work` is constant for a closed system
//! (docs/model.md, "Energy bookkeeping").

use granula_kernels::reference::{self, ElasticEnergy, StageTally, WallBody};
use granula_kernels::stage::{LawTable, PairForces};

use crate::neighbour::ContactList;
use granula_kernels::particles::Particles;

/// Cumulative energy bookkeeping, J (docs/model.md, "Energy bookkeeping"; `energy.csv` columns).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energy {
    /// `Σ ½ m v²`.
    pub kinetic_translational: f64,
    /// `Σ ½ I ω²`.
    pub kinetic_rotational: f64,
    /// Elastic energy stored in the contacts now.
    pub elastic: f64,
    /// Of `elastic`, the part the tangential springs hold, `Σ ½ k_t |ξ|²`
    /// ([`World::spring_energy`](super::World::spring_energy)); the rest is the Hertz potential `Σ 2/5 k_n δ²`.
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


/// `Σ w_n d_n` with trapezoid weights: 1 inside, ½ for the first and the latest term.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Trapezoid {
    pub(crate) sum: f64,
    pub(crate) first: Option<f64>,
    pub(crate) last: f64,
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
pub(crate) struct EnergyLedger {
    /// Energy taken by the normal dashpots.
    pub(crate) normal_damping: Trapezoid,
    /// Energy taken by the tangential forces.
    pub(crate) tangential: Trapezoid,
    /// Estimated share of the tangential dashpots in `tangential` (sticking contacts).
    pub(crate) tangential_damping: f64,
    /// Spring energy at set-up.
    pub(crate) initial_spring_energy: f64,
    /// Work done on the particles by gravity since the start, `Σ m g·(x − x₀)`.
    pub(crate) gravity_work: f64,
}


impl EnergyLedger {
    /// Adds the work of the latest contact forces on the current (full-step) velocities:
    /// the pair forces `pair_forces` of the candidates `(first[k], second[k])` and the wall
    /// forces `wall_forces` of the wall candidates `walls_list`. Reads the state only.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn record_work(&mut self, p: &Particles, laws: &LawTable, first: &[u32], second: &[u32], pair_forces: &PairForces, walls_list: &ContactList, walls: &[WallBody], wall_forces: &PairForces, dt: f64) {
        let pairs = reference::pair_power(p, first, second, laws, pair_forces);
        let walls = reference::wall_power(p, &walls_list.first, &walls_list.second, walls, laws, wall_forces);
        let power = pairs.plus(&walls);
        self.normal_damping.push(-power.normal_damping * dt);
        self.tangential.push(-power.tangential * dt);
    }

    /// The energies of a state with kinetic energies `kinetic` (translational, rotational),
    /// the pair contacts' elastic energies `pairs` and the wall contacts' tally `walls`;
    /// the dissipation columns NaN unless `booked` (the ledger was kept).
    pub(crate) fn energy(&self, kinetic: [f64; 2], pairs: ElasticEnergy, walls: &StageTally, booked: bool) -> Energy {
        let [kt, kr] = kinetic;
        let spring_energy = pairs.spring + walls.spring_energy;
        let elastic = (pairs.normal + walls.normal_energy) + spring_energy;
        // What the tangential forces took and the springs do not hold any more is lost:
        // slip, springs dropped when their contact ended, and the work-free change of k_t
        // with δ at fixed ξ (Mindlin's law with a varying normal load).
        let tangential_loss = self.tangential.value() - (spring_energy - self.initial_spring_energy);
        let (dissipated_damping, dissipated_friction) =
            if booked { (self.normal_damping.value() + self.tangential_damping, tangential_loss - self.tangential_damping) } else { (f64::NAN, f64::NAN) };
        Energy { kinetic_translational: kt, kinetic_rotational: kr, elastic, spring: spring_energy, gravity_work: self.gravity_work, dissipated_damping, dissipated_friction }
    }
}
