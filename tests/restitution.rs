//! Measured coefficient of restitution of damped head-on Hertz impacts, in both damping modes
//! (docs/model.md, "Damping", and Schwager & Pöschel 2007 on the linear dashpot model).
//!
//! The measured restitution is the normal separation speed over the approach speed of two
//! equal steel balls (R = 1 mm, μ = 0) for prescribed e ∈ {0.1, 0.3, 0.5, 0.7, 0.9, 1.0} at
//! 1 and 100 m/s, and of a ball on a steel plane wall at 1 m/s. In the variables of
//! `granula::kernels::damping` (x = δ/δ₀, τ = t v/δ₀) every one of these collisions is the same
//! ODE `x'' = −max(x^(3/2) + γ_n x^(1/4) x', 0)`, so the restitution depends on γ_n alone:
//!
//! * `exact` mode solves for the γ_n that rebounds with e: the measurement must equal e
//!   within 0.5 % (what remains is the time discretisation);
//! * `paper` mode takes γ_n = −sqrt(5) β from the β formula of docs/model.md, derived for a linear
//!   spring; with Hertz stiffness and the force clipped at zero it rebounds faster than e.
//!   Its measurement must not depend on the speed (within 2 %) and must not fall below e;
//!   its deviation from e is reported, not bounded;
//! * a wall is the limit R* = R, m* = m of the same law, so it rebounds as the pair does.
//!
//! Time steps: Δt = 5e-9 s at 1 m/s (pair t_c ≈ 6.1 µs: ≈ 1220 steps; wall ≈ 1400 steps) and
//! Δt = 2e-9 s at 100 m/s (pair t_c ≈ 2.43 µs: ≈ 1220 steps). The damping force uses the
//! half-step velocity, so the measured restitution converges to first order in Δt: at e = 0.1
//! it is low by ≈ 2.3/N relative with N steps per collision (−0.47 % at N ≈ 490, −0.23 % at
//! N ≈ 980), hence N ≈ 1200 to stay well inside the 0.5 % bound. The bodies start a gap of
//! 2.5 v Δt apart, so the contact begins inside the run.
//!
//! `cargo test --release --test restitution -- --nocapture` prints the table of docs/model.md,
//! "Damping".

mod common;

use common::{collide, pair_overlap, line_of_centres};
use granula::kernels::damping::DampingMode;
use granula::scene::{Material, WallKind};
use granula::{Scene, World};

/// Prescribed coefficients of restitution.
const RESTITUTIONS: [f64; 6] = [0.1, 0.3, 0.5, 0.7, 0.9, 1.0];
/// Approach speeds, m/s.
const SPEEDS: [f64; 2] = [1.0, 100.0];
/// Ball radius, m.
const RADIUS: f64 = 1e-3;
/// Initial gap in units of `v Δt`.
const GAP_STEPS: f64 = 2.5;
/// Longest run, s: several undamped pair collision times at 1 m/s (the slowest case), enough
/// for the slow separation after a heavily damped rebound.
const MAX_TIME: f64 = 30e-6;

/// Time step for approach speed `v`, s: about 1200 steps per pair collision.
fn time_step(v: f64) -> f64 {
    if v <= 1.0 {
        5e-9
    } else {
        2e-9
    }
}

/// The benchmark steel with restitution `e` and no friction.
fn steel(e: f64) -> Material {
    Material::new("steel", 200e9, 0.3, 7800.0, e, 0.0)
}

/// Step budget of one collision run at time step `dt`.
fn max_steps(dt: f64) -> u64 {
    (MAX_TIME / dt) as u64
}

/// Measured restitution of two equal steel balls approaching head-on at relative speed `v`.
fn pair_restitution(e: f64, v: f64, mode: DampingMode) -> f64 {
    let dt = time_step(v);
    let gap = GAP_STEPS * v * dt;
    let mut scene = Scene::new(dt, MAX_TIME, vec![steel(e)]);
    scene.damping = mode;
    scene.add_particle(0, RADIUS, [RADIUS + 0.5 * gap, 0.0, 0.0], [-0.5 * v, 0.0, 0.0]);
    scene.add_particle(0, RADIUS, [-RADIUS - 0.5 * gap, 0.0, 0.0], [0.5 * v, 0.0, 0.0]);
    let (c, _) = collide(&scene, line_of_centres(&scene), pair_overlap, max_steps(dt));
    assert!(collision_ended(&c, dt), "e = {e}, {v} m/s, {mode:?}: the pair collision did not end within {MAX_TIME} s");
    c.normal_speed_out / -c.normal_speed_in
}

/// Measured restitution of a steel ball hitting a steel plane wall (x = 0) at speed `v`.
fn wall_restitution(e: f64, v: f64, mode: DampingMode) -> f64 {
    let dt = time_step(v);
    let mut scene = Scene::new(dt, MAX_TIME, vec![steel(e)]);
    scene.damping = mode;
    scene.add_particle(0, RADIUS, [RADIUS + GAP_STEPS * v * dt, 0.0, 0.0], [-v, 0.0, 0.0]);
    scene.add_wall("plane", WallKind::Plane { point: [0.0; 3], normal: [1.0, 0.0, 0.0] }, 0);
    let overlap = |w: &World| w.particles.radius[0] - w.particles.x[0];
    let (c, _) = collide(&scene, [1.0, 0.0, 0.0], overlap, max_steps(dt));
    assert!(collision_ended(&c, dt), "e = {e}, {v} m/s, {mode:?}: the wall collision did not end within {MAX_TIME} s");
    c.normal_speed_out / -c.normal_speed_in
}

/// Whether the collision was seen and ended (force gone, bodies apart) within the step budget.
fn collision_ended(c: &common::Collision, dt: f64) -> bool {
    c.duration > 0.0 && c.world_steps < max_steps(dt)
}

/// One row of the table: measured restitution at each speed in each mode.
struct Row {
    prescribed: f64,
    /// `exact` mode at `SPEEDS[0]`, `SPEEDS[1]`.
    exact: [f64; 2],
    /// `paper` mode at `SPEEDS[0]`, `SPEEDS[1]`.
    paper: [f64; 2],
}

/// Measured pair restitution for every prescribed e, speed and damping mode.
fn measure_table() -> Vec<Row> {
    RESTITUTIONS
        .iter()
        .map(|&e| Row {
            prescribed: e,
            exact: SPEEDS.map(|v| pair_restitution(e, v, DampingMode::Exact)),
            paper: SPEEDS.map(|v| pair_restitution(e, v, DampingMode::Paper)),
        })
        .collect()
}

#[test]
fn restitution_table() {
    let rows = measure_table();
    println!("| prescribed e | exact @1 m/s | exact @100 m/s | paper @1 m/s | paper @100 m/s | paper deviation % |");
    println!("|---|---|---|---|---|---|");
    for r in &rows {
        let deviation = 100.0 * (0.5 * (r.paper[0] + r.paper[1]) / r.prescribed - 1.0);
        println!(
            "| {:.1} | {:.5} | {:.5} | {:.5} | {:.5} | {:+.2} |",
            r.prescribed, r.exact[0], r.exact[1], r.paper[0], r.paper[1], deviation
        );
    }
    println!("(paper deviation: mean of the two paper columns relative to the prescribed e)");
    // Dissipation is never negative in either mode (the clipped force only removes energy),
    // so no collision may rebound faster than it came in; 1e-6 is Verlet's exit error at e = 1.
    for r in &rows {
        for got in r.exact.iter().chain(&r.paper) {
            assert!(*got > 0.0 && *got < 1.0 + 1e-6, "e = {}: measured restitution {got} outside (0, 1]", r.prescribed);
        }
    }
}

#[test]
fn exact_mode_rebounds_with_the_prescribed_restitution() {
    for r in measure_table() {
        for (k, got) in r.exact.iter().enumerate() {
            // 0.5 %: the bound; γ_n is exact to 1e-9, so this bounds the DEM time
            // discretisation, O(Δt) and ≈ 0.2 % at e = 0.1 with ≈ 1200 steps per collision.
            assert!(
                (got / r.prescribed - 1.0).abs() < 0.005,
                "exact mode, e = {} at {} m/s: measured {got}",
                r.prescribed,
                SPEEDS[k]
            );
        }
    }
}

#[test]
fn paper_mode_restitution_is_speed_independent_and_not_below_prescribed() {
    for r in measure_table() {
        let [slow, fast] = r.paper;
        // 2 %: the bound; the restitution depends on γ_n alone, so only the time
        // discretisation may separate the two speeds.
        assert!(
            (fast / slow - 1.0).abs() < 0.02,
            "paper mode, e = {}: {slow} at {} m/s vs {fast} at {} m/s",
            r.prescribed,
            SPEEDS[0],
            SPEEDS[1]
        );
        // Sanity bound: clipping the force at zero can only make the rebound faster than the
        // linear-spring β formula intends; 1e-6 is Verlet's exit error at e = 1 (no damping).
        for (k, got) in r.paper.iter().enumerate() {
            assert!(
                *got >= r.prescribed * (1.0 - 1e-6),
                "paper mode, e = {} at {} m/s: measured {got} below the prescribed value",
                r.prescribed,
                SPEEDS[k]
            );
        }
    }
}

#[test]
fn wall_restitution_equals_pair_restitution() {
    let v = SPEEDS[0];
    for e in RESTITUTIONS {
        for mode in [DampingMode::Exact, DampingMode::Paper] {
            let wall = wall_restitution(e, v, mode);
            let pair = pair_restitution(e, v, mode);
            println!("{mode:?}, e = {e} at {v} m/s: wall {wall:.5}, pair {pair:.5}");
            // 0.5 %: both are the same dimensionless collision (D) resolved in ≥ 1200 steps,
            // so they differ by discretisation error only, bounded as in exact mode.
            assert!((wall / pair - 1.0).abs() < 0.005, "{mode:?}, e = {e} at {v} m/s: wall {wall} vs pair {pair}");
        }
    }
}
