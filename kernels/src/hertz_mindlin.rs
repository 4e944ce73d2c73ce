//! The Hertz–Mindlin contact law with tangential history and Coulomb limit
//! (docs/model.md, "Contact law"), for one contact.
//!
//! This is the scalar *reference*: the slow, obvious statement of the law that every fast
//! path is tested against. Sphere–sphere and sphere–wall contacts both go through
//! [`hertz_mindlin`]; a wall differs only in its effective radius and mass (`R_j, m_j → ∞`),
//! so a wall contact is exactly the limit of a sphere–sphere contact.

use crate::contact::{ContactForce, ContactKinematics, ContactModel};
use crate::vec3::{add, dot, norm2, scale, sub, Vec3};

/// Constants of the law for one pair of materials (or a material and a wall), found once at
/// start-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairLaw {
    /// Effective Young's modulus `Y*`, Pa.
    pub youngs_modulus: f64,
    /// Effective shear modulus `G*`, Pa.
    pub shear_modulus: f64,
    /// Normal damping `γ_n`: `c_n = γ_n sqrt(k_n m*)` (see [`crate::damping`]).
    pub gamma_n: f64,
    /// Tangential damping `γ_t`: `c_t = γ_t sqrt(k_t m*)`.
    pub gamma_t: f64,
    /// Coulomb friction coefficient `μ`.
    pub friction: f64,
}

/// The Hertz stiffnesses `(k_n, k_t)` of a contact of effective radius `R*` (`radius`) and
/// overlap `δ`, with `s = sqrt(R* δ)`: `k_n = 4/3 Y* s`, `k_t = 8 G* s` (docs/model.md, "Contact
/// law"), in the operation order of [`hertz_mindlin`].
#[inline]
pub fn stiffness(law: &PairLaw, radius: f64, overlap: f64) -> (f64, f64) {
    let s = (radius * overlap).sqrt();
    (4.0 / 3.0 * law.youngs_modulus * s, 8.0 * law.shear_modulus * s)
}

/// The elastic energies `(2/5 k_n δ², ½ k_t |ξ|²)` of a contact of effective radius `R*`
/// (`radius`) and overlap `δ` whose tangential spring is `spring`: [`hertz_mindlin`]'s
/// `normal_energy` and `spring_energy`, the same bits, when `spring` is the spring it left;
/// both 0 where `k_t = 0` (`R* δ` underflowed), as there.
#[inline]
pub fn elastic_energy(law: &PairLaw, radius: f64, overlap: f64, spring: Vec3) -> (f64, f64) {
    let (k_n, k_t) = stiffness(law, radius, overlap);
    if !(k_t > 0.0) {
        return (0.0, 0.0);
    }
    spring_energies(k_n, k_t, overlap, spring)
}

/// `(2/5 k_n δ², ½ k_t |ξ|²)`, the energies of the normal and the tangential spring: the one
/// definition that [`hertz_mindlin`] and [`elastic_energy`] both use.
#[inline]
fn spring_energies(k_n: f64, k_t: f64, overlap: f64, spring: Vec3) -> (f64, f64) {
    (0.4 * k_n * overlap * overlap, 0.5 * k_t * norm2(spring))
}

/// Hertz–Mindlin force on `i` for one step of length `dt`; updates the tangential spring `ξ`.
///
/// With `s = sqrt(R* δ)`: `k_n = 4/3 Y* s`, `k_t = 8 G* s`, `c_n = γ_n sqrt(k_n m*)`,
/// `c_t = γ_t sqrt(k_t m*)`.
/// 1. `F_n = max(k_n δ − c_n v_rel·n, 0)`: the normal force is never attractive.
/// 2. `ξ ← ξ − (ξ·n) n`, rescaled to its old length (rotation into the tangent plane),
///    then `ξ ← ξ + v_t Δt` with `v_t = v_rel − (v_rel·n) n`.
/// 3. `F_t = −k_t ξ − c_t v_t`; if `|F_t| > μ F_n` it is scaled to `μ F_n` and the spring is
///    reset to `ξ = −(F_t + c_t v_t)/k_t` (docs/model.md, "Contact law"; the paper's eq. 4).
///
/// The caller guarantees `overlap > 0`; if `R* δ` underflows so that `k_t = 0`, the contact
/// carries no force and its spring is zeroed (no division by zero).
#[inline]
pub fn hertz_mindlin(law: &PairLaw, c: &ContactKinematics, spring: &mut Vec3, dt: f64) -> ContactForce {
    let n = c.normal;
    let (k_n, k_t) = stiffness(law, c.radius, c.overlap);
    if !(k_t > 0.0) {
        *spring = [0.0; 3];
        return ContactForce::NONE;
    }
    let c_n = law.gamma_n * (k_n * c.mass).sqrt();
    let c_t = law.gamma_t * (k_t * c.mass).sqrt();

    // Normal part.
    let v_n = dot(c.relative_velocity, n);
    let elastic_normal = k_n * c.overlap;
    let f_n = (elastic_normal - c_n * v_n).max(0.0);

    // Tangential spring: rotate into the tangent plane, keep its length.
    let v_t = sub(c.relative_velocity, scale(n, v_n));
    let old = *spring;
    let old_len2 = norm2(old);
    let projected = sub(old, scale(n, dot(old, n)));
    let projected_len2 = norm2(projected);
    let rotated = if projected_len2 > 0.0 {
        scale(projected, (old_len2 / projected_len2).sqrt())
    } else {
        [0.0; 3]
    };
    let trial = add(rotated, scale(v_t, dt));
    let mut f_t = sub(scale(trial, -k_t), scale(v_t, c_t));
    let mut xi = trial;
    let limit = law.friction * f_n;
    let f_t_len2 = norm2(f_t);
    let sliding = f_t_len2 > limit * limit;
    if sliding {
        f_t = scale(f_t, limit / f_t_len2.sqrt());
        xi = scale(add(f_t, scale(v_t, c_t)), -1.0 / k_t);
    }
    *spring = xi;

    let (normal_energy, spring_energy) = spring_energies(k_n, k_t, c.overlap, xi);
    ContactForce {
        force: add(scale(n, f_n), f_t),
        tangential: f_t,
        normal: f_n,
        normal_energy,
        spring_energy,
        tangential_damping_loss: if sliding { 0.0 } else { c_t * norm2(v_t) * dt },
        sliding,
    }
}

/// Hertz–Mindlin as a [`ContactModel`]: the history is the tangential spring `ξ`, the force
/// [`hertz_mindlin`], the energies [`elastic_energy`] and the elastic normal force `k_n δ`.
impl ContactModel for PairLaw {
    type History = Vec3;

    #[inline]
    fn force(&self, c: &ContactKinematics, spring: &mut Vec3, dt: f64) -> ContactForce {
        hertz_mindlin(self, c, spring, dt)
    }

    #[inline]
    fn elastic_energy(&self, radius: f64, overlap: f64, spring: &Vec3) -> (f64, f64) {
        elastic_energy(self, radius, overlap, *spring)
    }

    #[inline]
    fn elastic_normal_force(&self, radius: f64, overlap: f64) -> f64 {
        let (k_n, _) = stiffness(self, radius, overlap);
        k_n * overlap
    }

    fn friction(&self) -> Option<f64> {
        Some(self.friction)
    }
}
