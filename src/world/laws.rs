//! The pair laws of a scene: effective moduli and damping for every two materials.

use granula_kernels::damping::{damping_coefficients, DampingMode};
use granula_kernels::hertz_mindlin::PairLaw;
use granula_kernels::material::{effective_shear_modulus, effective_youngs_modulus};
use granula_kernels::stage::LawTable;

use crate::scene::{Material, Scene};

/// The pair law of two materials (or a material and a wall's material) in a scene.
pub fn pair_law(scene: &Scene, a: usize, b: usize) -> PairLaw {
    let (e, mu) = scene.pair_values(a, b);
    material_pair_law(&scene.materials[a], &scene.materials[b], e, mu, scene.damping)
}

/// The pair law of materials `ma`, `mb` with restitution `e` and friction `mu`: effective
/// moduli (docs/model.md, "Effective constants") and the damping of `damping` for `e`.
pub fn material_pair_law(ma: &Material, mb: &Material, e: f64, mu: f64, damping: DampingMode) -> PairLaw {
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
