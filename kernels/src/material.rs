//! Effective (pair) elastic constants of Hertz–Mindlin contact theory (docs/model.md,
//! "Effective constants").

/// `1/Y* = (1 − ν_i²)/Y_i + (1 − ν_j²)/Y_j` — effective Young's modulus of a contact, Pa.
///
/// A wall enters with its own `Y` and `ν`: it is rigid in the sense of infinite mass and
/// radius, not of infinite stiffness (docs/model.md, "Walls").
#[inline]
pub fn effective_youngs_modulus(y_i: f64, nu_i: f64, y_j: f64, nu_j: f64) -> f64 {
    1.0 / ((1.0 - nu_i * nu_i) / y_i + (1.0 - nu_j * nu_j) / y_j)
}

/// `1/G* = 2(2 − ν_i)(1 + ν_i)/Y_i + 2(2 − ν_j)(1 + ν_j)/Y_j` — effective shear modulus, Pa.
#[inline]
pub fn effective_shear_modulus(y_i: f64, nu_i: f64, y_j: f64, nu_j: f64) -> f64 {
    1.0 / (2.0 * (2.0 - nu_i) * (1.0 + nu_i) / y_i + 2.0 * (2.0 - nu_j) * (1.0 + nu_j) / y_j)
}

/// Shear modulus of one isotropic material, `G = Y / (2(1 + ν))`, Pa.
#[inline]
pub fn shear_modulus(y: f64, nu: f64) -> f64 {
    y / (2.0 * (1.0 + nu))
}

/// Mass of a solid sphere, `m = 4/3 π R³ ρ`, kg.
#[inline]
pub fn sphere_mass(radius: f64, density: f64) -> f64 {
    4.0 / 3.0 * core::f64::consts::PI * radius * radius * radius * density
}

/// Moment of inertia of a solid sphere, `I = 2/5 m R²`, kg m².
#[inline]
pub fn sphere_inertia(mass: f64, radius: f64) -> f64 {
    0.4 * mass * radius * radius
}
