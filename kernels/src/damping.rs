//! Normal and tangential damping coefficients of the Hertz–Mindlin law from a coefficient of
//! restitution `e`.
//!
//! With Hertz stiffness `k_n = 4/3 Y* sqrt(R* δ)` the damping of MODEL.md,
//! `c_n = −2 sqrt(5/6) β sqrt(S_n m*)` with `S_n = 3/2 k_n`, is `c_n = γ_n sqrt(k_n m*)` with
//! `γ_n = −sqrt(5) β`, and `c_t = −2 sqrt(5/6) β sqrt(k_t m*) = γ_t sqrt(k_t m*)`,
//! `γ_t = sqrt(2/3) γ_n`. In the variables `x = δ/δ₀`, `τ = t v₀/δ₀` with
//! `δ₀ = (m* v₀² / K)^(2/5)`, `K = 4/3 Y* sqrt(R*)`, a head-on collision obeys
//!
//! ```text
//! x'' = −max(x^(3/2) + γ_n x^(1/4) x', 0),   x(0) = 0, x'(0) = 1,          (D)
//! ```
//!
//! (the `max` because the normal force is never attractive), so the measured restitution
//! `e(γ_n) = −x'(τ_end)` depends on `γ_n` alone, not on speed, size or material.
//!
//! * [`DampingMode::Paper`]: `β = ln e / sqrt(ln² e + π²)` exactly as LIGGGHTS computes it.
//!   With the force clipped at zero the rebound is faster than `e` (the formula comes from
//!   the linear spring-dashpot and is only approximate for Hertz: Schwager & Pöschel 2007).
//! * [`DampingMode::Exact`]: `γ_n` is the root of `e(γ_n) = e` for (D), found once per
//!   material pair by bisection on a fourth-order Runge–Kutta solution of (D). The
//!   measured restitution then equals the prescribed one up to the time discretisation.

/// How the damping coefficient follows from the coefficient of restitution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DampingMode {
    /// MODEL.md's β formula, as LIGGGHTS applies it (the benchmark uses it).
    Paper,
    /// The damping for which a Hertz collision with a non-attractive force rebounds with
    /// exactly the prescribed `e`.
    Exact,
}

/// `β = ln e / sqrt(ln² e + π²)` for `0 < e ≤ 1`; `β ∈ (−1, 0]`.
#[inline]
pub fn beta(restitution: f64) -> f64 {
    let l = restitution.ln();
    l / (l * l + core::f64::consts::PI * core::f64::consts::PI).sqrt()
}

/// Dimensionless damping pair `(γ_n, γ_t)`: `c_n = γ_n sqrt(k_n m*)`, `c_t = γ_t sqrt(k_t m*)`.
pub fn damping_coefficients(mode: DampingMode, restitution: f64) -> (f64, f64) {
    let gamma_n = match mode {
        DampingMode::Paper => -(5.0f64).sqrt() * beta(restitution),
        DampingMode::Exact => exact_gamma(restitution),
    };
    (gamma_n, gamma_t_from_gamma_n(gamma_n))
}

/// `γ_t = sqrt(2/3) γ_n`, i.e. the same β for both directions (MODEL.md).
#[inline]
fn gamma_t_from_gamma_n(gamma_n: f64) -> f64 {
    gamma_n * (2.0f64 / 3.0).sqrt()
}

/// Restitution of the dimensionless collision (D) for damping `γ_n`, integrated with RK4.
///
/// The step is `h = min(1e-4, 0.1/γ_n)` so that the damping term stays well inside RK4's
/// stability region for large `γ_n`. The collision ends at the first step where the
/// (clipped) force has vanished during the rebound or the overlap has returned to zero; the
/// force is continuous and tends to zero there, so the exit speed is exact to O(h²).
pub fn restitution_of_gamma(gamma_n: f64) -> f64 {
    let h = if gamma_n > 1e3 { 0.1 / gamma_n } else { 1e-4 };
    restitution_of_gamma_with_step(gamma_n, h)
}

/// [`restitution_of_gamma`] with an explicit largest RK4 step `h_max` (dimensionless time).
pub fn restitution_of_gamma_with_step(gamma_n: f64, h_max: f64) -> f64 {
    let force = |x: f64, v: f64| -> f64 {
        if x <= 0.0 {
            0.0
        } else {
            let f = x * x.sqrt() + gamma_n * x.sqrt().sqrt() * v;
            if f > 0.0 {
                f
            } else {
                0.0
            }
        }
    };
    let (mut x, mut v, mut tau) = (0.0f64, 1.0f64, 0.0f64);
    // Far longer than any collision of (D) with γ_n ≤ 1e6; a safety bound only.
    let max_steps = 2_000_000_000u64;
    let mut steps = 0u64;
    loop {
        // x^(1/4) is not smooth at τ = 0: grade the step geometrically there (h ∝ τ) so that
        // RK4 keeps its fourth order instead of the O(h^(5/4)) of a uniform start.
        let h = h_max.min((0.05 * tau).max(1e-3 * h_max));
        let k1x = v;
        let k1v = -force(x, v);
        let k2x = v + 0.5 * h * k1v;
        let k2v = -force(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
        let k3x = v + 0.5 * h * k2v;
        let k3v = -force(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
        let k4x = v + h * k3v;
        let k4v = -force(x + h * k3x, v + h * k3v);
        x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        tau += h;
        steps += 1;
        if v < 0.0 && (x <= 0.0 || force(x, v) == 0.0) {
            return -v;
        }
        if steps >= max_steps {
            return -v.min(0.0);
        }
    }
}

/// The `γ_n` for which (D) rebounds with restitution `e` (0 < e ≤ 1), by bisection.
///
/// `e(γ)` decreases monotonically from `e(0) = 1`; the bracket is grown by doubling.
/// 60 halvings of the bracket leave a relative uncertainty far below the RK4 error.
pub fn exact_gamma(restitution: f64) -> f64 {
    if restitution >= 1.0 {
        return 0.0;
    }
    let mut lo = 0.0f64;
    let mut hi = 1.0f64;
    while restitution_of_gamma(hi) > restitution {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if restitution_of_gamma(mid) > restitution {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undamped_collision_is_elastic() {
        let e = restitution_of_gamma(0.0);
        assert!((e - 1.0).abs() < 1e-9, "e(0) = {e}");
    }

    #[test]
    fn exact_gamma_reproduces_restitution() {
        for &e in &[0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99] {
            let g = exact_gamma(e);
            let back = restitution_of_gamma(g);
            assert!((back - e).abs() < 1e-9, "e = {e}: γ = {g}, e(γ) = {back}");
        }
    }

    #[test]
    fn rk4_step_is_converged() {
        // Halving the RK4 step changes e(γ) by less than 1e-10: the root is accurate far beyond
        // the 0.5 % that the DEM restitution test asks of it.
        for &g in &[0.1, 0.5, 1.0, 2.0] {
            let a = restitution_of_gamma(g);
            let b = restitution_of_gamma_with_step(g, 0.5e-4);
            assert!((a - b).abs() < 1e-10, "γ = {g}: {a} vs {b}");
        }
    }

    #[test]
    fn paper_beta_range() {
        for &e in &[1e-6, 0.1, 0.5, 0.9, 1.0] {
            let b = beta(e);
            assert!(b > -1.0 && b <= 0.0, "β({e}) = {b}");
        }
    }
}
