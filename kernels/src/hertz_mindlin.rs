//! The Hertz–Mindlin contact law with tangential history and Coulomb limit
//! (MODEL.md, "Hertz–Mindlin with tangential history"), for one contact.
//!
//! This is the scalar *reference*: the slow, obvious statement of the law that every fast
//! path is tested against. Sphere–sphere and sphere–wall contacts both go through
//! [`hertz_mindlin`]; a wall differs only in its effective radius and mass (`R_j, m_j → ∞`),
//! so a wall contact is exactly the limit of a sphere–sphere contact.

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
    /// Normal force magnitude `F_n = max(k_n δ − c_n v_rel·n, 0) ≥ 0`, N.
    pub normal: f64,
    /// Hertz elastic energy of the normal spring, `2/5 k_n δ²`, J (an exact potential).
    pub normal_energy: f64,
    /// Energy of the tangential spring after the step, `½ k_t |ξ|²`, J.
    pub spring_energy: f64,
    /// Estimated loss of the tangential dashpot during the step, `c_t |v_t|² Δt` while the
    /// contact sticks (0 while it slides: all tangential loss is then friction), J. Only
    /// used to split the tangential dissipation between damping and friction.
    pub tangential_damping_loss: f64,
    /// Whether the Coulomb limit was active (the contact slid).
    pub sliding: bool,
}

/// The Hertz stiffnesses `(k_n, k_t)` of a contact of effective radius `R*` (`radius`) and
/// overlap `δ`, with `s = sqrt(R* δ)`: `k_n = 4/3 Y* s`, `k_t = 8 G* s` (MODEL.md, "Contact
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
///    reset to `ξ = −(F_t + c_t v_t)/k_t` (MODEL.md, paper eq. 4).
///
/// The caller guarantees `overlap > 0`; if `R* δ` underflows so that `k_t = 0`, the contact
/// carries no force and its spring is zeroed (no division by zero).
#[inline]
pub fn hertz_mindlin(law: &PairLaw, c: &ContactKinematics, spring: &mut Vec3, dt: f64) -> ContactForce {
    let n = c.normal;
    let (k_n, k_t) = stiffness(law, c.radius, c.overlap);
    if !(k_t > 0.0) {
        *spring = [0.0; 3];
        return ContactForce {
            force: [0.0; 3],
            tangential: [0.0; 3],
            normal: 0.0,
            normal_energy: 0.0,
            spring_energy: 0.0,
            tangential_damping_loss: 0.0,
            sliding: false,
        };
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
