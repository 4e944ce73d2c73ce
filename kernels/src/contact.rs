//! What every contact model has in common: the geometry and relative motion of one contact
//! ([`ContactKinematics`]), what the model returns for it ([`ContactForce`]) and the
//! [`ContactModel`] trait that a model implements.
//!
//! A model is a value holding its constants for one pair of materials (a material and a
//! wall's material included); the world keeps one per pair in a [`crate::stage::LawTable`]
//! and gives each contact a [`ContactModel::History`] that lives as long as the contact
//! does: zero (`Default`) when it starts, dropped when it ends. The scalar stages
//! ([`crate::reference`]) run any model; Hertz–Mindlin ([`crate::hertz_mindlin::PairLaw`]) also
//! has the SIMD stage ([`crate::simd`]), tested against the scalar one.
//!
//! A model of its own (a linear spring with friction, say) is a `Copy` struct of its
//! constants with an implementation:
//!
//! ```
//! use granula_kernels::contact::{ContactForce, ContactKinematics, ContactModel};
//! use granula_kernels::vec3::{dot, norm2, scale};
//!
//! /// `F_n = max(k δ − c v_n, 0)`, no tangential force.
//! #[derive(Clone, Copy, Debug)]
//! struct Linear { stiffness: f64, damping: f64 }
//!
//! impl ContactModel for Linear {
//!     type History = ();
//!     fn force(&self, c: &ContactKinematics, _: &mut (), _dt: f64) -> ContactForce {
//!         let v_n = dot(c.relative_velocity, c.normal);
//!         let f_n = (self.stiffness * c.overlap - self.damping * v_n).max(0.0);
//!         let (normal_energy, spring_energy) = self.elastic_energy(c.radius, c.overlap, &());
//!         ContactForce { force: scale(c.normal, f_n), tangential: [0.0; 3], normal: f_n, normal_energy, spring_energy, tangential_damping_loss: 0.0, sliding: false }
//!     }
//!     fn elastic_energy(&self, _radius: f64, overlap: f64, _: &()) -> (f64, f64) {
//!         (0.5 * self.stiffness * overlap * overlap, 0.0)
//!     }
//!     fn elastic_normal_force(&self, _radius: f64, overlap: f64) -> f64 {
//!         self.stiffness * overlap
//!     }
//!     fn friction(&self) -> Option<f64> {
//!         None
//!     }
//! }
//!
//! let law = Linear { stiffness: 1e6, damping: 0.0 };
//! let c = ContactKinematics { normal: [0.0, 0.0, 1.0], overlap: 1e-6, radius: 1e-3, mass: 1e-5, relative_velocity: [0.0, 0.0, -1.0] };
//! let f = law.force(&c, &mut (), 1e-8);
//! assert!((f.force[2] - 1.0).abs() < 1e-12 && f.force[0] == 0.0);
//! assert!(norm2(f.tangential) == 0.0);
//! ```

use crate::vec3::Vec3;

/// Geometry and kinematics of one contact, seen from particle `i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactKinematics {
    /// Unit normal `n`, from `j` (or the wall) towards `i`.
    pub normal: Vec3,
    /// Overlap `δ = R_i + R_j − d > 0`, m.
    pub overlap: f64,
    /// Effective radius `R*`, m (`R_i` for a wall).
    pub radius: f64,
    /// Effective mass `m*`, kg (`m_i` for a wall).
    pub mass: f64,
    /// Velocity of `i`'s contact point relative to `j`'s,
    /// `v_rel = (v_i − v_j) − (R_i ω_i + R_j ω_j) × n`, m/s.
    pub relative_velocity: Vec3,
}

/// What one contact does during one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    /// Total contact force on `i`, `F_n n + F_t`, N (on `j` it is the opposite).
    pub force: Vec3,
    /// Tangential force `F_t` on `i`, N; the torques are `T_i = −R_i n × F_t`, `T_j = −R_j n × F_t`.
    pub tangential: Vec3,
    /// Normal force magnitude `F_n ≥ 0`, N.
    pub normal: f64,
    /// Elastic energy of the normal spring, J (for Hertz `2/5 k_n δ²`, an exact potential).
    pub normal_energy: f64,
    /// Energy of the tangential spring after the step, J (`½ k_t |ξ|²`).
    pub spring_energy: f64,
    /// Estimated loss of the tangential dashpot during the step, J, while the contact sticks
    /// (0 while it slides: all tangential loss is then friction). Only used to split the
    /// tangential dissipation between damping and friction.
    pub tangential_damping_loss: f64,
    /// Whether the Coulomb limit was active (the contact slid).
    pub sliding: bool,
}

impl ContactForce {
    /// No force, no energy: a contact whose stiffness vanished.
    pub const NONE: ContactForce =
        ContactForce { force: [0.0; 3], tangential: [0.0; 3], normal: 0.0, normal_energy: 0.0, spring_energy: 0.0, tangential_damping_loss: 0.0, sliding: false };
}

/// A contact model: its constants for one pair of materials (`self`), the history each
/// contact carries, and the scalar force, torque lever and energy terms of one contact.
///
/// The world calls [`ContactModel::force`] once per contact and step, with the history the
/// contact's previous step left (or `Default` at first touch); the torques follow from the
/// returned tangential force, `T_i = −R_i n × F_t`, `T_j = −R_j n × F_t` (docs/model.md,
/// "Contact law"). Implementations must be deterministic functions of their arguments:
/// then every stage that runs them gives the same bits for any thread count.
pub trait ContactModel: Copy + Send + Sync {
    /// What a contact carries from one step to the next (Hertz–Mindlin: the tangential
    /// spring `ξ`); `Default` is the state of a new contact.
    type History: Copy + Default + PartialEq + Send + Sync + std::fmt::Debug;

    /// Force on `i` for the contact `c` during one step of length `dt`, updating `history`.
    /// The caller guarantees `c.overlap > 0`.
    fn force(&self, c: &ContactKinematics, history: &mut Self::History, dt: f64) -> ContactForce;

    /// The elastic energies `(normal, tangential)` of a contact of effective radius `radius`
    /// and overlap `overlap` whose history is `history`, J: the `normal_energy` and
    /// `spring_energy` that [`ContactModel::force`] returned when it left that history.
    fn elastic_energy(&self, radius: f64, overlap: f64, history: &Self::History) -> (f64, f64);

    /// The elastic (conservative) part of the normal force at this overlap, N: what the
    /// energy ledger subtracts from a stored normal force to find the dashpot's.
    fn elastic_normal_force(&self, radius: f64, overlap: f64) -> f64;

    /// The Coulomb coefficient the model promises to respect (`|F_t| ≤ μ F_n`), if any.
    fn friction(&self) -> Option<f64>;
}
