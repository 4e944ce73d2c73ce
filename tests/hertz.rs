//! Elastic head-on Hertz impacts against the analytic solution (docs/model.md, "Analytic checks").
//!
//! With e = 1 and μ = 0 (both damping modes then have γ_n = 0) a head-on contact obeys
//! `m* δ'' = −K δ^(3/2)`, `K = 4/3 Y* sqrt(R*)`, whose solution gives
//!
//! * `δ_max = (15 m* v² / (16 Y* sqrt(R*)))^(2/5)`,
//! * `F_max = K δ_max^(3/2)`,
//! * `t_c = 2 (δ_max / v) ∫₀¹ dx / sqrt(1 − x^(5/2)) ≈ 2.868 (m*² / (R* Y*² v))^(1/5)`,
//!
//! all computed by `granula::scales::HertzCollision::new`. The simulated duration, peak
//! overlap and peak force must be within 1 % of these, and the rebound speed must equal the
//! approach speed (energy conservation). Cases: two equal steel balls (R = 1 mm), a steel
//! ball on a steel plane wall (the limit R* = R, m* = m), and a 1 mm steel ball against a
//! 2 mm glass ball (effective quantities), each at 1, 10 and 160 m/s.
//!
//! Time step: Δt = t_c / 300 of each case. Start: the bodies are a gap of 2.5 v Δt apart, so
//! the contact begins inside the run, part-way through a step.

mod common;

use common::{collide, pair_overlap, line_of_centres};
use granula::kernels::damping::DampingMode;
use granula::kernels::material::{effective_youngs_modulus, sphere_mass};
use granula::kernels::vec3::Vec3;
use granula::scales::HertzCollision;
use granula::scene::{Material, WallKind};
use granula::{Scene, World};

/// Steps per analytic collision time.
const STEPS_PER_COLLISION: f64 = 300.0;
/// Initial gap in units of `v Δt`: a few steps of free flight before the contact.
const GAP_STEPS: f64 = 2.5;
/// Relative speeds, m/s: quasi-static, moderate, and the benchmark's impact speed.
const SPEEDS: [f64; 3] = [1.0, 10.0, 160.0];

/// The benchmark steel, elastic and frictionless.
fn steel() -> Material {
    Material::new("steel", 200e9, 0.3, 7800.0, 1.0, 0.0)
}

/// Soda-lime glass, elastic and frictionless.
fn glass() -> Material {
    Material::new("glass", 63e9, 0.24, 2500.0, 1.0, 0.0)
}

/// `∫₀¹ dx / sqrt(1 − x^(5/2))` by composite Simpson after `x = 1 − u²`, which removes the
/// inverse-square-root singularity at x = 1: the integrand becomes `2u / sqrt(1 − (1 − u²)^(5/2))`,
/// smooth at u = 0 (limit 2/sqrt(5/2)); `1 − (1 − u²)^(5/2)` is evaluated without cancellation.
fn hertz_duration_integral() -> f64 {
    let f = |u: f64| {
        if u == 0.0 {
            2.0 / 2.5f64.sqrt()
        } else {
            2.0 * u / (-(2.5 * (-u * u).ln_1p()).exp_m1()).sqrt()
        }
    };
    let n = 200_000;
    let h = 1.0 / n as f64;
    let mut sum = f(0.0) + f(1.0);
    for k in 1..n {
        sum += if k % 2 == 1 { 4.0 } else { 2.0 } * f(k as f64 * h);
    }
    sum * h / 3.0
}

#[test]
fn duration_constant_2_868_is_the_rounded_exact_coefficient() {
    // t_c = 2 (δ_max / v) I with I = ∫₀¹ dx / sqrt(1 − x^(5/2)) = (2/5) B(2/5, 1/2)
    //     = (2/5) sqrt(π) Γ(2/5) / Γ(9/10) ≈ 1.47162, and δ_max / v = (15/16)^(2/5) (m*²/(R* Y*² v))^(1/5),
    // so the coefficient is 2 I (15/16)^(2/5) = (4 sqrt(π) Γ(2/5) / (5 Γ(9/10))) (15/16)^(2/5) ≈ 2.86825.
    let integral = hertz_duration_integral();
    let exact = 2.0 * integral * (15.0f64 / 16.0).powf(0.4);
    println!("∫₀¹ dx/sqrt(1 − x^(5/2)) = {integral:.7}, exact t_c coefficient = {exact:.6} (rounded: 2.868)");
    // Γ(2/5) = 2.218159543757688, Γ(9/10) = 1.068628702119319 (16 digits); 1e-9: Simpson's
    // error with 2·10⁵ intervals is far smaller, so this checks the substitution is right.
    let from_gamma = 0.4 * core::f64::consts::PI.sqrt() * 2.218_159_543_757_688 / 1.068_628_702_119_319;
    assert!((integral / from_gamma - 1.0).abs() < 1e-9, "quadrature {integral} vs Beta function {from_gamma}");
    // 2.868 is the coefficient rounded to 4 digits: half a unit in its last place is 1.7e-4 relative.
    assert!((2.868 / exact - 1.0).abs() < 1.8e-4, "2.868 vs exact {exact}");
    // The rounding is far below the 1 % tolerance of the collision checks below.
    let m = sphere_mass(1e-3, 7800.0);
    let y = effective_youngs_modulus(200e9, 0.3, 200e9, 0.3);
    let formula = HertzCollision::new(0.5e-3, 0.5 * m, y, 1.0).duration;
    let exact_tc = exact * ((0.25 * m * m) / (0.5e-3 * y * y)).powf(0.2);
    assert!((formula / exact_tc - 1.0).abs() < 1.8e-4, "HertzCollision duration {formula} vs exact {exact_tc}");
    // The constant the convergence study compares with is the integral itself.
    assert!((granula::scales::HERTZ_DURATION_INTEGRAL / (2.0 * integral) - 1.0).abs() < 1e-12, "HERTZ_DURATION_INTEGRAL vs 2 I = {}", 2.0 * integral);
    let collision = HertzCollision::new(0.5e-3, 0.5 * m, y, 1.0);
    assert!((collision.exact_duration() / exact_tc - 1.0).abs() < 1e-12, "exact_duration {} vs {exact_tc}", collision.exact_duration());
}

/// Runs `scene` in both damping modes (identical when e = 1) and checks it against `hertz`.
fn check_against_hertz(case: &str, mut scene: Scene, normal: Vec3, overlap_of: fn(&World) -> f64, hertz: HertzCollision) {
    let max_steps = (GAP_STEPS + 2.0 * STEPS_PER_COLLISION) as u64;
    scene.damping = DampingMode::Exact;
    let (exact, _) = collide(&scene, normal, overlap_of, max_steps);
    scene.damping = DampingMode::Paper;
    let (paper, _) = collide(&scene, normal, overlap_of, max_steps);
    let v = hertz.speed;
    println!(
        "{case} at {v} m/s, Δt = {:.3e} s: t_c {:.5e} s (Hertz {:.5e}, {:+.4} %), δ_max {:.4e} m (Hertz {:.4e}, {:+.4} %), \
         F_max {:.4e} N (Hertz {:.4e}, {:+.4} %), rebound/approach − 1 = {:+.2e}",
        scene.dt,
        exact.duration,
        hertz.duration,
        100.0 * (exact.duration / hertz.duration - 1.0),
        exact.peak_overlap,
        hertz.peak_overlap,
        100.0 * (exact.peak_overlap / hertz.peak_overlap - 1.0),
        exact.peak_force,
        hertz.peak_force,
        100.0 * (exact.peak_force / hertz.peak_force - 1.0),
        exact.normal_speed_out / -exact.normal_speed_in - 1.0,
    );
    // With e = 1 both modes have zero damping, so they must run the same arithmetic.
    assert_eq!(
        (exact.duration, exact.peak_overlap, exact.peak_force, exact.normal_speed_out),
        (paper.duration, paper.peak_overlap, paper.peak_force, paper.normal_speed_out),
        "{case} at {v} m/s: the elastic collision differs between damping modes"
    );
    let c = exact;
    assert!((c.normal_speed_in + v).abs() < 1e-12 * v, "{case}: approach speed {} is not {v}", -c.normal_speed_in);
    // 1 %: the original specification's tolerance; Δt = t_c/300 bounds the duration's sampling
    // error to 0.33 %.
    let within = |got: f64, want: f64, what: &str| {
        assert!((got / want - 1.0).abs() < 0.01, "{case} at {v} m/s: {what} {got:e} vs Hertz {want:e} (> 1 %)");
    };
    within(c.duration, hertz.duration, "duration");
    within(c.peak_overlap, hertz.peak_overlap, "peak overlap");
    within(c.peak_force, hertz.peak_force, "peak force");
    // 1e-6: e = 1 dissipates nothing and velocity Verlet is time-reversible, so its O((Δt/t_c)²)
    // energy error inside the contact returns on exit; what remains comes from the non-smooth
    // start and end of the force ∝ δ^(3/2) and stays below 1e-7 even at Δt = t_c/100.
    let rebound = c.normal_speed_out / v;
    assert!((rebound - 1.0).abs() < 1e-6, "{case} at {v} m/s: rebound speed / approach speed = {rebound}");
}

/// A head-on collision of a ball of material 0 and radius `r0` at +x with one of material
/// `m1` and radius `r1` at −x, approaching at relative speed `v`.
fn ball_pair(materials: Vec<Material>, r0: f64, m1: usize, r1: f64, v: f64) -> (Scene, HertzCollision) {
    let mass0 = sphere_mass(r0, materials[0].density);
    let mass1 = sphere_mass(r1, materials[m1].density);
    let y = effective_youngs_modulus(
        materials[0].youngs_modulus,
        materials[0].poisson_ratio,
        materials[m1].youngs_modulus,
        materials[m1].poisson_ratio,
    );
    let hertz = HertzCollision::new(r0 * r1 / (r0 + r1), mass0 * mass1 / (mass0 + mass1), y, v);
    let dt = hertz.duration / STEPS_PER_COLLISION;
    let gap = GAP_STEPS * v * dt;
    let mut scene = Scene::new(dt, 3.0 * hertz.duration, materials);
    // Zero total momentum: each ball moves against the other with its share of v.
    let (v0, v1) = (v * mass1 / (mass0 + mass1), v * mass0 / (mass0 + mass1));
    scene.add_particle(0, r0, [r0 + 0.5 * gap, 0.0, 0.0], [-v0, 0.0, 0.0]);
    scene.add_particle(m1, r1, [-r1 - 0.5 * gap, 0.0, 0.0], [v1, 0.0, 0.0]);
    (scene, hertz)
}

/// Overlap of particle 0 with the plane x = 0.
fn wall_overlap(w: &World) -> f64 {
    w.particles.radius[0] - w.particles.x[0]
}

#[test]
fn equal_steel_balls_match_hertz() {
    for v in SPEEDS {
        let (scene, hertz) = ball_pair(vec![steel()], 1e-3, 0, 1e-3, v);
        let normal = line_of_centres(&scene);
        check_against_hertz("steel–steel, R = 1 mm", scene, normal, pair_overlap, hertz);
    }
}

#[test]
fn steel_ball_on_steel_plane_matches_hertz_wall_limit() {
    let r = 1e-3;
    for v in SPEEDS {
        let material = steel();
        let m = sphere_mass(r, material.density);
        let y = effective_youngs_modulus(material.youngs_modulus, material.poisson_ratio, material.youngs_modulus, material.poisson_ratio);
        // Wall limit R_j, m_j → ∞: R* = R, m* = m; the wall keeps its own E and ν.
        let hertz = HertzCollision::new(r, m, y, v);
        let dt = hertz.duration / STEPS_PER_COLLISION;
        let mut scene = Scene::new(dt, 3.0 * hertz.duration, vec![material]);
        scene.add_particle(0, r, [r + GAP_STEPS * v * dt, 0.0, 0.0], [-v, 0.0, 0.0]);
        scene.add_wall("plane", WallKind::Plane { point: [0.0; 3], normal: [1.0, 0.0, 0.0] }, 0);
        check_against_hertz("steel ball on steel plane, R = 1 mm", scene, [1.0, 0.0, 0.0], wall_overlap, hertz);
    }
}

#[test]
fn steel_and_glass_balls_of_radius_ratio_1_to_2_match_hertz() {
    for v in SPEEDS {
        let (scene, hertz) = ball_pair(vec![steel(), glass()], 1e-3, 1, 2e-3, v);
        let normal = line_of_centres(&scene);
        check_against_hertz("steel R = 1 mm – glass R = 2 mm", scene, normal, pair_overlap, hertz);
    }
}
