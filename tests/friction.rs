//! Tangential (Mindlin spring + Coulomb limit) behaviour of the Hertz–Mindlin law
//! (docs/model.md, "Contact law"; issue 2, "oblique impact").
//!
//! * Sliding regime (a ball on a plane wall, and two equal balls): when the contact point
//!   slides throughout, `F_t = μ F_n` at every step, so the tangential impulse is
//!   `J_t = μ J_n`, and the torque `T = −R n × F_t` spins the ball up by `Δω = R J_t / I`,
//!   `I = 2/5 m R²`. Rigid-body impulse theory says the contact point keeps sliding if
//!   `v_t / v_n > (1 + mR²/I) μ (1 + e) = 3.5 μ (1 + e)` (the same for two equal balls).
//! * Sticking and partial slip (Maw, Barnes & Thornton 1976, oblique impact of elastic
//!   spheres). For `v_t / v_n ≪ μ` the contact sticks and the tangential spring makes the
//!   contact point oscillate; its exit velocity equals the no-slip continuum solution of the
//!   same law (an RK4 integration in this file), which for a solid sphere with ν = 0.3 is
//!   `+0.955 v_t` (nearly one full tangential period per contact, so *not* reversed). Where
//!   rigid-body Coulomb theory predicts the contact point to stop (`v_t/v_n < 3.5 μ (1 + e)`)
//!   but the contact partly slips (`v_t/(μ v_n) = 3`), the spring reverses the contact-point
//!   velocity, as Maw found. Neither gains kinetic energy.
//! * A sphere–wall contact is the limit `R_j, m_j → ∞` of a sphere–sphere contact with the
//!   wall's own E and ν (docs/model.md, "Walls"): the kernel results differ by
//!   `O(R/R_j) + O(m/m_j)`, and a whole oblique impact on a huge ball equals one on a plane.
//! * A spinning ball dropped vertically on a wall is driven in the rolling direction
//!   `ω × n` by friction, which dissipates energy.
//!
//! Every run uses `Δt = t_c / 300` with `t_c` the Hertz contact time of docs/model.md at the normal
//! impact speed (`granula::scales::HertzCollision`); each test states its value.

mod common;

use granula::kernels::contact::{ContactForce, ContactKinematics};
use granula::kernels::hertz_mindlin::hertz_mindlin;
use granula::kernels::material::{effective_youngs_modulus, sphere_inertia, sphere_mass};
use granula::kernels::particles::{ParticleInit, Particles};
use granula::kernels::reference::{pair_kinematics, wall_kinematics, WallBody};
use granula::kernels::vec3::{add, cross, dot, neg, norm, norm2, scale, sub, Vec3};
use granula::kernels::walls::{Plane, Wall};
use granula::scales::HertzCollision;
use granula::scene::{Material, WallKind};
use granula::world::pair_law;
use granula::{Scene, World};

use common::{collide, Collision};

/// Ball radius, m.
const R: f64 = 1e-3;
/// Steps per Hertz contact time.
const STEPS_PER_CONTACT: f64 = 300.0;
/// Steps of free flight before the contact starts.
const APPROACH_STEPS: f64 = 5.0;
/// `1 + m R² / I` for a solid sphere: the contact point's tangential compliance in units of `1/m`.
const TANGENTIAL_MASS_FACTOR: f64 = 3.5;

/// The benchmark's steel with the given restitution and friction.
fn steel(restitution: f64, friction: f64) -> Material {
    let s = Material::steel();
    Material::new("steel", s.youngs_modulus, s.poisson_ratio, s.density, restitution, friction)
}

fn ball_mass() -> f64 {
    sphere_mass(R, Material::steel().density)
}

fn ball_inertia() -> f64 {
    sphere_inertia(ball_mass(), R)
}

/// Steel–steel `Y*`, Pa.
fn steel_pair_modulus() -> f64 {
    let s = Material::steel();
    effective_youngs_modulus(s.youngs_modulus, s.poisson_ratio, s.youngs_modulus, s.poisson_ratio)
}

/// `Δt = t_c / 300` for a contact of effective radius `r`, mass `m` at normal speed `v_n`.
fn time_step(r: f64, m: f64, v_n: f64) -> f64 {
    HertzCollision::new(r, m, steel_pair_modulus(), v_n).duration / STEPS_PER_CONTACT
}

/// Velocity of speed `v` at incidence `theta` from the wall normal `+z`, tangential part along `+x`.
fn incoming(v: f64, theta_deg: f64) -> Vec3 {
    let t = theta_deg.to_radians();
    [v * t.sin(), 0.0, -v * t.cos()]
}

/// Velocity of the contact point tangential to a wall with normal `n`, `v − R ω × n` minus its
/// normal part.
fn contact_point_tangential(v: Vec3, w: Vec3, n: Vec3) -> Vec3 {
    let v_c = sub(v, cross(scale(w, R), n));
    sub(v_c, scale(n, dot(v_c, n)))
}

fn kinetic_energy(w: &World, k: usize) -> f64 {
    let p = &w.particles;
    0.5 * p.mass[k] * norm2(p.velocity(k)) + 0.5 / p.inv_inertia[k] * norm2(p.angular_velocity(k))
}

/// One ball (steel of `material`) with velocity `v` and spin `w` falling on the steel plane
/// `z = 0`, run through the whole contact with time step `dt`.
fn ball_on_floor(material: Material, v: Vec3, w: Vec3, dt: f64) -> (Collision, World) {
    let max_steps = (4.0 * STEPS_PER_CONTACT) as u64;
    let mut scene = Scene::new(dt, max_steps as f64 * dt, vec![material]);
    let id = scene.add_particle(0, R, [0.0, 0.0, R + APPROACH_STEPS * v[2].abs() * dt], v);
    scene.particles[id].angular_velocity = w;
    scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 0);
    let (c, world) = collide(&scene, [0.0, 0.0, 1.0], |w| R - w.particles.z[0], max_steps);
    assert!(c.duration > 0.0, "the ball never touched the wall");
    assert!(world.contacts() == (0, 0), "the contact had not ended after {max_steps} steps");
    (c, world)
}

/// Relative difference `|a − b| / |b|`.
fn rel3(a: Vec3, b: Vec3) -> f64 {
    norm(sub(a, b)) / norm(b)
}

#[test]
fn sliding_impact_on_wall_gives_tangential_impulse_mu_times_normal() {
    let (e, mu, speed) = (0.9, 0.3, 5.0);
    let m = ball_mass();
    let i = ball_inertia();
    let n = [0.0, 0.0, 1.0];
    for theta in [70.0, 80.0] {
        let v_in = incoming(speed, theta);
        assert!(
            v_in[0] / -v_in[2] > TANGENTIAL_MASS_FACTOR * mu * (1.0 + e),
            "θ = {theta}°: not in the sliding regime of rigid-body impulse theory"
        );
        // Δt = t_c/300 ≈ 21 ns, 24 ns: t_c ≈ 6.3 µs at v_n = 1.71 m/s (θ = 70°), 7.2 µs at
        // 0.87 m/s (80°).
        let dt = time_step(R, m, -v_in[2]);
        let (_, w) = ball_on_floor(steel(e, mu), v_in, [0.0; 3], dt);
        let v_out = w.particles.velocity(0);
        let w_out = w.particles.angular_velocity(0);
        let j = scale(sub(v_out, v_in), m);
        let j_n = dot(j, n);
        let j_t = sub(j, scale(n, j_n));
        let impulse_ratio = norm(j_t) / (mu * j_n);
        // Spin from the torque T = −R n × F_t summed over the contact: Δω = −R n × J_t / I.
        let spin_predicted = scale(cross(n, j_t), -R / i);
        let spin_ratio = w_out[1] / spin_predicted[1];
        let vt_out = contact_point_tangential(v_out, w_out, n);
        eprintln!(
            "wall θ = {theta}°, Δt = {dt:.3e} s: J_t/(μ J_n) = {impulse_ratio:.12}, Δω/(R J_t/I) = {spin_ratio:.12}, \
             v_t out = {:.4} m/s",
            vt_out[0]
        );
        // Issue 2: J_t = μ J_n within 1 %. Not exactly: after the first (sliding) step the
        // slipped spring ξ = −(F_t + c_t v_t)/k_t holds the dashpot part too, and as k_t grows
        // faster than c_t at touchdown the next few steps fall below the limit (measured
        // 1 − J_t/(μ J_n) = 8e-4 at 70°, 2e-3 at 80°).
        assert!((impulse_ratio - 1.0).abs() < 0.01, "θ = {theta}°: J_t/(μ J_n) = {impulse_ratio}");
        assert!(j_t[0] < 0.0, "θ = {theta}°: friction must oppose the incoming slip (J_t = {j_t:?})");
        // Issue 2: rebound spin consistent with J_t within 1 %, sign included.
        assert!(rel3(w_out, spin_predicted) < 0.01, "θ = {theta}°: ω = {w_out:?}, R n × J_t / I predicts {spin_predicted:?}");
        assert!(w_out[1] > 0.0, "θ = {theta}°: a ball sliding along +x over the floor must spin up about +y");
        // Still sliding when it leaves: the contact-point velocity kept its sign.
        assert!(vt_out[0] > 0.0, "θ = {theta}°: the contact point stopped sliding (v_t = {vt_out:?})");
    }
}

#[test]
fn sliding_impact_of_two_balls_gives_tangential_impulse_mu_times_normal() {
    let (e, mu, speed) = (0.9, 0.3, 5.0);
    let m = ball_mass();
    let i = ball_inertia();
    for theta in [70.0, 80.0] {
        // Ball 0 falls on ball 1 at rest; the initial line of centres is z.
        let v_in = incoming(speed, theta);
        assert!(
            v_in[0] / -v_in[2] > TANGENTIAL_MASS_FACTOR * mu * (1.0 + e),
            "θ = {theta}°: not in the sliding regime of rigid-body impulse theory"
        );
        // Δt = t_c/300 ≈ 18 ns, 21 ns with R* = R/2, m* = m/2: t_c ≈ 5.5 µs (θ = 70°), 6.3 µs (80°).
        let dt = time_step(R / 2.0, m / 2.0, -v_in[2]);
        let max_steps = (4.0 * STEPS_PER_CONTACT) as u64;
        let mut scene = Scene::new(dt, max_steps as f64 * dt, vec![steel(e, mu)]);
        scene.add_particle(0, R, [0.0, 0.0, 2.0 * R + APPROACH_STEPS * -v_in[2] * dt], v_in);
        scene.add_particle(0, R, [0.0; 3], [0.0; 3]);
        scene.validate().expect("valid two-ball scene");
        let mut w = World::new(&scene);
        // Impulse on ball 0 split at every step along the current line of centres n(t),
        // which turns by ~0.02 rad while the balls slide past each other, and the tangent
        // t(t) = y × n(t) of the plane of motion (the incoming slip direction): J_t is the
        // impulse against the slip, Σ −F·t Δt.
        let (mut j_n, mut j_t) = (0.0, 0.0);
        let mut impulse = [0.0; 3];
        let mut touched = false;
        let slots = |w: &World| [0, 1].map(|id| w.slot_of(id).expect("both balls exist"));
        for _ in 0..max_steps {
            w.step();
            // Storage slots follow the Morton order; the pair's force is on its `first` slot.
            let [s0, s1] = slots(&w);
            let (first, second, f) = w.pair_contacts();
            let listed = first.iter().zip(second).position(|(&a, &b)| {
                let (a, b) = (a as usize, b as usize);
                (a, b) == (s0, s1) || (a, b) == (s1, s0)
            });
            let Some(k) = listed.filter(|_| w.contacts().0 == 1) else {
                if touched {
                    break;
                }
                continue;
            };
            touched = true;
            let p = &w.particles;
            let r = sub(p.position(s0), p.position(s1));
            let n = scale(r, 1.0 / norm(r));
            let sign = if first[k] as usize == s0 { 1.0 } else { -1.0 };
            let force = scale([f.fx[k], f.fy[k], f.fz[k]], sign);
            let f_n = dot(force, n);
            impulse = add(impulse, scale(force, dt));
            j_n += f_n * dt;
            j_t -= dot(force, cross([0.0, 1.0, 0.0], n)) * dt;
        }
        assert!(touched && w.contacts() == (0, 0), "θ = {theta}°: the contact did not start and end within {max_steps} steps");
        // The summed pair forces are what moved ball 0 (velocity Verlet: Δv = Σ F Δt / m).
        let [s0, s1] = slots(&w);
        let momentum_change = scale(sub(w.particles.velocity(s0), v_in), m);
        assert!(rel3(impulse, momentum_change) < 1e-9, "Σ F Δt = {impulse:?}, m Δv = {momentum_change:?}");
        let impulse_ratio = j_t / (mu * j_n);
        // F_t = −f t with n × t = y, so T_i = T_j = −R n × F_t = R f y for equal radii: both
        // balls spin up about +y by R J_t / I.
        let spin_predicted = R * j_t / i;
        let p = &w.particles;
        let spin_ratios = [p.wy[s0] / spin_predicted, p.wy[s1] / spin_predicted];
        eprintln!(
            "pair θ = {theta}°, Δt = {dt:.3e} s: J_t/(μ J_n) = {impulse_ratio:.12}, Δω/(R J_t/I) = {:.12}, {:.12}",
            spin_ratios[0], spin_ratios[1]
        );
        // Issue 2: J_t = μ J_n within 1 %.
        assert!((impulse_ratio - 1.0).abs() < 0.01, "θ = {theta}°: J_t/(μ J_n) = {impulse_ratio}");
        for (b, s) in spin_ratios.into_iter().enumerate() {
            // Issue 2: rebound spin consistent with J_t within 1 %, sign included.
            assert!((s - 1.0).abs() < 0.01, "θ = {theta}°: ball {b} ω_y / (R J_t / I) = {s}");
        }
        for (b, slot) in [s0, s1].into_iter().enumerate() {
            let spin = w.particles.angular_velocity(slot);
            // The torques act about y only: no spin about x or z beyond rounding.
            assert!(spin[0].abs() + spin[2].abs() < 1e-9 * spin[1].abs(), "ball {b}: spin {spin:?} leaves the y axis");
        }
    }
}

/// Contact-point tangential velocity out/in of a sphere on a plane of the same material in the
/// no-slip limit (`μ → ∞`) of the model, from its continuum equations integrated by RK4.
///
/// In `x = δ/δ₀`, `τ = t v_n/δ₀` with `δ₀ = (m v_n² / K)^(2/5)`, `K = 4/3 Y* sqrt(R)`, the
/// normal motion is `x'' = −x^(3/2)`. The contact point (tangential mass `m/3.5`) carries the
/// spring `F_t = −k_t ξ`, `k_t = 8 G* sqrt(R δ)`, `ξ` the tangential displacement since first
/// touch, so `ξ'' = −3.5 · 6 (G*/Y*) x^(1/2) ξ` — independent of speed and size. The answer is
/// `ξ'(τ_end)/ξ'(0)`.
fn no_slip_tangential_restitution(shear_over_youngs: f64) -> f64 {
    let w2 = TANGENTIAL_MASS_FACTOR * 6.0 * shear_over_youngs;
    let rhs = |s: [f64; 4]| -> [f64; 4] {
        let x = s[0].max(0.0);
        [s[1], -x * x.sqrt(), s[3], -w2 * x.sqrt() * s[2]]
    };
    let h = 1e-4;
    let mut s = [0.0, 1.0, 0.0, 1.0];
    loop {
        let k1 = rhs(s);
        let k2 = rhs(core::array::from_fn(|q| s[q] + 0.5 * h * k1[q]));
        let k3 = rhs(core::array::from_fn(|q| s[q] + 0.5 * h * k2[q]));
        let k4 = rhs(core::array::from_fn(|q| s[q] + h * k3[q]));
        s = core::array::from_fn(|q| s[q] + h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q]));
        if s[0] <= 0.0 {
            return s[3];
        }
    }
}

/// Elastic (e = 1) steel ball with no spin hitting the steel plane at normal speed 2 m/s and
/// tangential speed `v_t`, friction `μ`: returns (contact-point v_t out / in, E_out / E_in,
/// Δt, world).
fn elastic_oblique_impact(mu: f64, v_t: f64) -> (f64, f64, f64, World) {
    let n = [0.0, 0.0, 1.0];
    let v_in = [v_t, 0.0, -2.0];
    // Δt = t_c/300 ≈ 20 ns (t_c ≈ 6.1 µs at v_n = 2 m/s).
    let dt = time_step(R, ball_mass(), -v_in[2]);
    let (c, w) = ball_on_floor(steel(1.0, mu), v_in, [0.0; 3], dt);
    let v_out = w.particles.velocity(0);
    let w_out = w.particles.angular_velocity(0);
    let vt_out = contact_point_tangential(v_out, w_out, n);
    let energy_ratio = kinetic_energy(&w, 0) / (0.5 * ball_mass() * norm2(v_in));
    eprintln!(
        "elastic oblique impact μ = {mu}, v_t/(μ v_n) = {:.3}, Δt = {dt:.3e} s: contact-point v_t out/in = {:.6}, \
         E_out/E_in = {energy_ratio:.9}, normal e = {:.9}, Coulomb dissipation / E_in = {:.3e}",
        v_t / (mu * 2.0),
        vt_out[0] / v_t,
        c.normal_speed_out / -c.normal_speed_in,
        w.energy().dissipated_friction / (0.5 * ball_mass() * norm2(v_in))
    );
    assert!(vt_out[1].abs() < 1e-12 * v_t, "sideways contact-point velocity {vt_out:?}");
    (vt_out[0] / v_t, energy_ratio, dt, w)
}

#[test]
fn sticking_impact_follows_the_elastic_tangential_oscillation() {
    // v_t / v_n = 0.1 ≪ μ = 1: the contact sticks except where μ F_n → 0 at the very end. The
    // tangential spring then makes the contact point oscillate, with period shorter than the
    // contact (ω_t²/ω_n² = 3.5 k_t/(dF_n/dδ) = 3.5 · 2(1 − ν)/(2 − ν) ≈ 2.9 for a solid sphere,
    // ν = 0.3); over the whole contact it turns by nearly one full period, so the contact point
    // leaves with almost its incoming tangential velocity, not reversed: the no-slip solution
    // is v_t,out / v_t,in ≈ +0.955. Reversal needs partial slip (next test).
    let law = pair_law(&Scene::new(1.0, 1.0, vec![Material::steel()]), 0, 0);
    let expected = no_slip_tangential_restitution(law.shear_modulus / law.youngs_modulus);
    let (ratio, energy_ratio, _, _) = elastic_oblique_impact(1.0, 0.2);
    eprintln!("no-slip continuum solution: v_t out/in = {expected:.6}");
    // The Coulomb slip in the last steps (where μ F_n → 0) and the O(Δt²) integration error
    // each move the ratio by ~1e-4.
    assert!((ratio - expected).abs() < 1e-3, "contact-point v_t out/in = {ratio}, no-slip theory {expected}");
    assert!(energy_ratio <= 1.0, "the ball gained kinetic energy: E_out/E_in = {energy_ratio}");
}

#[test]
fn partial_slip_impact_reverses_contact_point_velocity() {
    // Maw, Barnes & Thornton (1976): between the no-slip limit above and gross sliding, rigid-body
    // Coulomb theory says the contact point is brought to rest (v_t/v_n < 3.5 μ (1 + e) = 7 here),
    // but the tangential spring stores part of the tangential motion and gives it back: the
    // contact point leaves with reversed tangential velocity. Here v_t/(μ v_n) = 3, i.e. Maw's
    // ψ₁ = 2(1 − ν)/(2 − ν) · v_t/(μ v_n) ≈ 2.5.
    let (mu, v_t) = (1.0, 6.0);
    assert!(v_t / 2.0 < TANGENTIAL_MASS_FACTOR * mu * 2.0, "rigid-body theory must predict sticking here");
    let (ratio, energy_ratio, _, w) = elastic_oblique_impact(mu, v_t);
    assert!(ratio < 0.0, "the contact-point tangential velocity was not reversed: out/in = {ratio}");
    assert!(energy_ratio <= 1.0, "the ball gained kinetic energy: E_out/E_in = {energy_ratio}");
    assert!(w.energy().dissipated_friction > 0.0, "slip must dissipate energy");
}

/// A scene with the ball's steel (material 0), a glass wall material (1) and one steel ball.
fn ball_and_wall_scene() -> Scene {
    let glass = Material::new("glass", 70e9, 0.22, 2500.0, 0.8, 0.4);
    let mut scene = Scene::new(1e-8, 1e-8, vec![steel(0.9, 0.3), glass]);
    scene.add_particle(0, R, [0.0; 3], [0.0; 3]);
    scene
}

/// The kernel on one contact, seen as a pair with a partner of radius `radius_ratio · R` and
/// mass `mass_ratio · m` of the wall's material, and as the plane wall itself; both at the same
/// normal, overlap, velocity and spin, with tangential spring `spring` before the step.
/// Returns (pair kinematics, pair force, pair lever −n × F_t, pair spring after) and the same
/// for the wall.
fn pair_and_wall(radius_ratio: f64, mass_ratio: f64, spring: Vec3) -> [(ContactKinematics, ContactForce, Vec3, Vec3); 2] {
    let scene = ball_and_wall_scene();
    let law = pair_law(&scene, 0, 1);
    let dt = 1e-8;
    let n = [1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0];
    let overlap = 5e-6;
    let x_i = [2e-4, -1e-4, 3e-4];
    // Approaching at 1 m/s with a contact-point slip of ~0.1 m/s, small enough for the dashpot
    // c_t v_t alone to stay below the Coulomb limit.
    let t1 = [2.0 / 3.0, 1.0 / 3.0, -2.0 / 3.0];
    let t2 = cross(n, t1);
    let v_i = add(scale(n, -1.0), add(scale(t1, 0.08), scale(t2, 0.03)));
    let w_i = [20.0, -30.0, 10.0];
    let m = ball_mass();
    let r_j = radius_ratio * R;
    let mut p = Particles::default();
    p.push(ParticleInit { position: x_i, velocity: v_i, angular_velocity: w_i, radius: R, mass: m, material: 0 });
    p.push(ParticleInit {
        position: sub(x_i, scale(n, R + r_j - overlap)),
        velocity: [0.0; 3],
        angular_velocity: [0.0; 3],
        radius: r_j,
        mass: mass_ratio * m,
        material: 1,
    });
    let wall = WallBody {
        shape: Wall::Plane(Plane { point: sub(x_i, scale(n, R - overlap)), normal: n }),
        material: 1,
        velocity: [0.0; 3],
    };
    let pair = pair_kinematics(&p, 0, 1).expect("the partner overlaps the ball");
    let (plane, _) = wall_kinematics(&p, 0, &wall).expect("the wall overlaps the ball");
    [pair, plane].map(|kin| {
        let mut xi = spring;
        let f = hertz_mindlin(&law, &kin, &mut xi, dt);
        (kin, f, neg(cross(kin.normal, f.tangential)), xi)
    })
}

#[test]
fn wall_contact_is_the_limit_of_a_huge_partner_in_the_kernel() {
    let m_ratio = 1e12;
    // A spring along the incoming slip (no cancellation with the dashpot): 1e-8 m stays below
    // the Coulomb limit, 1e-5 m exceeds it and slips.
    let [_, (kin, _, _, _)] = pair_and_wall(1e6, m_ratio, [0.0; 3]);
    let slip = {
        let v = kin.relative_velocity;
        let vt = sub(v, scale(kin.normal, dot(v, kin.normal)));
        scale(vt, 1.0 / norm(vt))
    };
    for (spring_len, sliding) in [(1e-8, false), (1e-5, true)] {
        for r_ratio in [1e3, 1e6] {
            let [(kp, fp, cp, xp), (kw, fw, cw, xw)] = pair_and_wall(r_ratio, m_ratio, scale(slip, spring_len));
            assert_eq!(fw.sliding, sliding, "spring {spring_len} m: wall contact sliding = {}", fw.sliding);
            assert_eq!(fp.sliding, sliding, "spring {spring_len} m: pair contact sliding = {}", fp.sliding);
            // What differs between the two contacts: R* = R R_j/(R + R_j), m* = m m_j/(m + m_j),
            // and δ, n through the rounding of d ≈ R_j.
            let eps_r = 1.0 / (1.0 + r_ratio);
            let eps_m = 1.0 / (1.0 + m_ratio);
            let eps_delta = (kp.overlap - kw.overlap).abs() / kw.overlap;
            assert!(eps_delta < 8.0 * f64::EPSILON * r_ratio * R / kw.overlap, "δ differs by {eps_delta:e} relative");
            assert!((kp.radius / kw.radius - 1.0 + eps_r).abs() < 1e-12, "R* = {}, R = {}", kp.radius, kw.radius);
            assert!(rel3(kp.relative_velocity, kw.relative_velocity) < 1e-15, "v_rel differs");
            assert!(rel3(kp.normal, kw.normal) < 1e-15, "n differs");
            // Every term of the law is R*^a m*^b δ^c with |a|, |b| ≤ 1/2, |c| ≤ 3/2 (k_n δ, c_n v_n,
            // k_t ξ, c_t v_t, and ξ = −(F_t + c_t v_t)/k_t after a slip), so each changes by at most
            // ½ε_R + ½ε_m + 3/2 ε_δ to first order; the factor 2 covers the partial cancellation of
            // F_t and c_t v_t in the slipped spring.
            let bound = 2.0 * (0.5 * eps_r + 0.5 * eps_m + 1.5 * eps_delta);
            let diffs = [
                ("force", rel3(fp.force, fw.force)),
                ("tangential force", rel3(fp.tangential, fw.tangential)),
                ("torque lever −n×F_t", rel3(cp, cw)),
                ("spring after", rel3(xp, xw)),
                ("normal energy", (fp.normal_energy - fw.normal_energy).abs() / fw.normal_energy),
                ("spring energy", (fp.spring_energy - fw.spring_energy).abs() / fw.spring_energy),
            ];
            let listed: Vec<String> = diffs.iter().map(|(what, d)| format!("{what} {d:.3e}")).collect();
            eprintln!("R_j/R = {r_ratio:e}, spring {spring_len:e} m, bound {bound:.3e}: {}", listed.join(", "));
            for (what, d) in diffs {
                assert!(d <= bound, "R_j/R = {r_ratio:e}, spring {spring_len} m: {what} differs by {d:e} > {bound:e}");
            }
        }
    }
}

#[test]
fn oblique_impact_on_huge_ball_equals_impact_on_plane_wall() {
    let r_j = 1e3;
    let v_in = incoming(5.0, 70.0);
    let spin_in = [0.0, -1500.0, 300.0];
    // Δt = t_c/300 ≈ 21 ns (t_c ≈ 6.3 µs at v_n = 1.71 m/s on the steel–steel modulus; the
    // glass wall is softer, so its contact is longer and still resolved).
    let dt = time_step(R, ball_mass(), -v_in[2]);
    let max_steps = (6.0 * STEPS_PER_CONTACT) as u64;
    let run = |huge_ball: bool| -> (Collision, World) {
        let mut scene = ball_and_wall_scene();
        scene.dt = dt;
        scene.t_end = max_steps as f64 * dt;
        scene.particles[0].position = [0.0, 0.0, R + APPROACH_STEPS * -v_in[2] * dt];
        scene.particles[0].velocity = v_in;
        scene.particles[0].angular_velocity = spin_in;
        if huge_ball {
            // Glass ball of radius 1e6 R, mass 1e18 m, touching the plane z = 0 from below.
            scene.add_particle(1, r_j, [0.0, 0.0, -r_j], [0.0; 3]);
        } else {
            scene.add_wall("plane", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 1);
        }
        let gap = |w: &World| {
            if huge_ball {
                common::pair_overlap(w)
            } else {
                w.particles.radius[0] - w.particles.z[0]
            }
        };
        let (c, w) = collide(&scene, [0.0, 0.0, 1.0], gap, max_steps);
        assert!(c.duration > 0.0 && w.contacts() == (0, 0), "huge ball = {huge_ball}: contact did not start and end");
        (c, w)
    };
    let (cb, ball) = run(true);
    let (cw, wall) = run(false);
    let small = ball.slot_of(0).expect("the small ball exists");
    let (vb, vw) = (ball.particles.velocity(small), wall.particles.velocity(0));
    let (wb, ww) = (ball.particles.angular_velocity(small), wall.particles.angular_velocity(0));
    let d_v = rel3(vb, vw);
    let d_w = rel3(wb, ww);
    let d_t = (cb.duration - cw.duration).abs() / cw.duration;
    eprintln!(
        "huge ball vs plane, Δt = {dt:.3e} s, {} steps of contact: v {vb:?} vs {vw:?} (rel {d_v:.3e}), ω {wb:?} vs {ww:?} (rel {d_w:.3e}), \
         duration rel {d_t:.3e}",
        (cw.duration / dt).round()
    );
    assert!(rel3(wb, spin_in) > 0.1, "the impact must change the spin substantially for the comparison to mean anything");
    // The law differs by at most ~R/R_j = 1e-6 relative at every step (test above); the rebound
    // is an impulse, i.e. that force integrated over a contact whose duration changes by the
    // same order, so 10 R/R_j leaves room for both and for the one-step timing of the start.
    let bound = 10.0 * R / r_j;
    assert!(d_v < bound, "rebound velocity differs by {d_v:e} > {bound:e}");
    assert!(d_w < bound, "rebound spin differs by {d_w:e} > {bound:e}");
}

#[test]
fn spinning_ball_dropped_on_wall_rolls_off_in_direction_of_spin_cross_normal() {
    // Vertical drop at 1 m/s with spin 5000 rad/s about +y (R ω = 5 m/s > 3.5 μ (1+e) v_n
    // = 2.1 m/s: the contact slides throughout), elastic so that the only loss is friction.
    let (e, mu) = (1.0, 0.3);
    let n = [0.0, 0.0, 1.0];
    let v_in = [0.0, 0.0, -1.0];
    let spin_in = [0.0, 5000.0, 0.0];
    // Δt = t_c/300 ≈ 23 ns (t_c ≈ 7.0 µs at v_n = 1 m/s).
    let dt = time_step(R, ball_mass(), -v_in[2]);
    let energy_in = 0.5 * ball_mass() * norm2(v_in) + 0.5 * ball_inertia() * norm2(spin_in);
    let (_, w) = ball_on_floor(steel(e, mu), v_in, spin_in, dt);
    let v_out = w.particles.velocity(0);
    let spin_out = w.particles.angular_velocity(0);
    let rolling = cross(spin_in, n);
    let rolling = scale(rolling, 1.0 / norm(rolling));
    let v_t = sub(v_out, scale(n, dot(v_out, n)));
    let j_n = ball_mass() * (v_out[2] - v_in[2]);
    let impulse_ratio = ball_mass() * norm(v_t) / (mu * j_n);
    let energy_out = kinetic_energy(&w, 0);
    let friction = w.energy().dissipated_friction;
    let tangential_in = 0.5 * ball_inertia() * norm2(spin_in);
    let tangential_out = 0.5 * ball_mass() * norm2(v_t) + 0.5 * ball_inertia() * norm2(spin_out);
    eprintln!(
        "spinning drop, Δt = {dt:.3e} s: v_t = {v_t:?} m/s along ω×n = {rolling:?}, J_t/(μ J_n) = {impulse_ratio:.12}, \
         ω out = {spin_out:?}; E_out/E_in = {:.9}, tangential loss {:.4e} J, friction dissipation {friction:.4e} J",
        energy_out / energy_in,
        tangential_in - tangential_out
    );
    // Direction: along +ω × n, with no sideways component beyond rounding.
    assert!(dot(v_t, rolling) > 0.0, "the ball must move along ω × n = {rolling:?}, moves {v_t:?}");
    assert!(norm(sub(v_t, scale(rolling, dot(v_t, rolling)))) < 1e-12 * norm(v_t), "sideways drift {v_t:?}");
    // Sliding throughout: the impulse is μ J_n (same 1 % as the oblique impacts).
    assert!((impulse_ratio - 1.0).abs() < 0.01, "J_t/(μ J_n) = {impulse_ratio}");
    // Friction brakes the spin.
    assert!(spin_out[1] < spin_in[1], "spin must decrease: {spin_out:?}");
    // Dissipative.
    assert!(energy_out <= energy_in, "kinetic energy rose: {energy_in:e} → {energy_out:e} J");
    assert!(tangential_out < tangential_in, "friction gained energy: {tangential_in:e} → {tangential_out:e} J");
    assert!(friction > 0.0, "the recorded Coulomb dissipation is {friction:e} J");
}

