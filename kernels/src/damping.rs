//! Normal and tangential damping coefficients of the Hertz–Mindlin law from a coefficient of
//! restitution `e`.
//!
//! With Hertz stiffness `k_n = 4/3 Y* sqrt(R* δ)` the damping of docs/model.md ("Damping"),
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
    /// The β formula of docs/model.md ("Damping"), as LIGGGHTS applies it (the benchmark uses it).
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

/// `γ_t = sqrt(2/3) γ_n`, i.e. the same β for both directions (docs/model.md, "Damping").
#[inline]
fn gamma_t_from_gamma_n(gamma_n: f64) -> f64 {
    gamma_n * (2.0f64 / 3.0).sqrt()
}

/// Restitution of the dimensionless collision (D) for damping `γ_n`, integrated with RK4.
///
/// The step is `h = min(5e-4, 0.1/γ_n)` so that the damping term stays well inside RK4's
/// stability region for large `γ_n`, graded near `τ = 0`. The end of the collision, where
/// the force vanishes during the rebound, is located inside its step.
pub fn restitution_of_gamma(gamma_n: f64) -> f64 {
    restitution_of_gamma_with_step(gamma_n, (0.1 / gamma_n).min(5e-4))
}

/// [`restitution_of_gamma`] with an explicit largest RK4 step `h_max` (dimensionless time).
pub fn restitution_of_gamma_with_step(gamma_n: f64, h_max: f64) -> f64 {
    // The force of (D) before clipping; the collision ends where it reaches zero.
    let raw = |x: f64, v: f64| -> f64 {
        let x = x.max(0.0);
        x * x.sqrt() + gamma_n * x.sqrt().sqrt() * v
    };
    let step = |x: f64, v: f64, h: f64| -> (f64, f64) {
        let k1x = v;
        let k1v = -raw(x, v);
        let k2x = v + 0.5 * h * k1v;
        let k2v = -raw(x + 0.5 * h * k1x, v + 0.5 * h * k1v);
        let k3x = v + 0.5 * h * k2v;
        let k3v = -raw(x + 0.5 * h * k2x, v + 0.5 * h * k2v);
        let k4x = v + h * k3v;
        let k4v = -raw(x + h * k3x, v + h * k3v);
        (x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x), v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v))
    };
    // x^(1/4) is not smooth at τ = 0. Start from the series solution of (D),
    // x = τ − 16/45 γ τ^(9/4) − 4/35 τ^(7/2), v = 1 − 4/5 γ τ^(5/4) − 2/5 τ^(5/2) (to the
    // orders shown), at τ₀ = 1e-6 h_max, then grade the step geometrically (h ∝ τ) so that RK4
    // keeps its fourth order instead of the O(h^(5/4)) of a uniform start.
    let tau0 = 1e-6 * h_max;
    let t14 = tau0.sqrt().sqrt();
    let (mut x, mut v, mut tau) = (
        tau0 - 16.0 / 45.0 * gamma_n * tau0 * tau0 * t14 - 4.0 / 35.0 * tau0 * tau0 * tau0.sqrt() * tau0,
        1.0 - 0.8 * gamma_n * tau0 * t14 - 0.4 * tau0 * tau0 * tau0.sqrt(),
        tau0,
    );
    // Far longer than any collision of (D) with γ_n ≤ 1e6; a safety bound only.
    for _ in 0..2_000_000_000u64 {
        let h = h_max.min(0.05 * tau);
        let (xn, vn) = step(x, v, h);
        if vn < 0.0 && raw(xn, vn) <= 0.0 {
            // The force vanished inside this step: locate the end by bisection on the step
            // length, integrating the smooth unclipped force up to it; after it the spheres
            // separate at constant speed.
            let (mut lo, mut hi) = (0.0f64, h);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                let (xm, vm) = step(x, v, mid);
                if vm < 0.0 && raw(xm, vm) <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return -step(x, v, hi).1;
        }
        (x, v) = (xn, vn);
        tau += h;
    }
    -v.min(0.0)
}

/// The `γ_n` for which (D) rebounds with restitution `e` (0 < e ≤ 1).
///
/// `e(γ)` decreases monotonically from `e(0) = 1`; the root is bracketed by doubling, then
/// found by the Illinois variant of regula falsi (superlinear, and never leaves the bracket),
/// to a relative width of 1e-13 — far below the RK4 error.
pub fn exact_gamma(restitution: f64) -> f64 {
    if restitution >= 1.0 {
        return 0.0;
    }
    let f = |g: f64| restitution_of_gamma(g) - restitution;
    let (mut lo, mut f_lo) = (0.0f64, 1.0 - restitution);
    let mut hi = 1.0f64;
    let mut f_hi = f(hi);
    while f_hi > 0.0 {
        (lo, f_lo) = (hi, f_hi);
        hi *= 2.0;
        f_hi = f(hi);
    }
    // Which end was replaced last time: when the same end is replaced twice, the other
    // end's value is halved (Illinois), which keeps the convergence superlinear.
    let mut replaced = 0i8;
    for _ in 0..100 {
        let mid = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        let f_mid = f(mid);
        if f_mid == 0.0 {
            return mid;
        }
        if f_mid > 0.0 {
            (lo, f_lo) = (mid, f_mid);
            if replaced == 1 {
                f_hi *= 0.5;
            }
            replaced = 1;
        } else {
            (hi, f_hi) = (mid, f_mid);
            if replaced == -1 {
                f_lo *= 0.5;
            }
            replaced = -1;
        }
        if hi - lo <= 1e-13 * hi {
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
            let b = restitution_of_gamma_with_step(g, 2.5e-4);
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
