//! One ball onto the head mesh (face, edge or vertex): LIGGGHTS and granula against Hertz.

use std::fmt::Write as _;
use std::path::Path;

use granula::kernels::damping::DampingMode;
use granula::kernels::material::{effective_youngs_modulus, sphere_mass};
use granula::kernels::vec3::{add, dot, norm, scale, sub, Vec3};
use granula::scales::HertzCollision;
use granula::scene::{Material, ParticleSpec, Scene, WallKind};
use granula::internals::stl::{self, RodGeometry, RodMesh};

use super::{files, read_forces, run, write_case, DeckSettings, HEAD_CELL, SHAFT_CELL};
use crate::error::PeerError;

/// Where a one-ball case aims on the head mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Aim {
    /// The centroid of a facet.
    Face,
    /// The midpoint of a facet edge.
    Edge,
    /// A mesh vertex (where about six facets meet).
    Vertex,
}

/// One single-ball impact on the head, both codes against Hertz.
#[derive(Clone, Debug, serde::Serialize)]
pub struct OneBall {
    /// Where it aimed.
    pub aim: Aim,
    /// Polar angle of the aim point from the tip, degrees.
    pub polar_deg: f64,
    /// Undamped Hertz, ball on a rigid sphere of the head's radius (`R* = r R/(r + R)`).
    pub hertz_sphere: HertzCollision,
    /// Undamped Hertz, ball on a flat wall (`R* = r`): what a flat facet and granula's
    /// locally flat analytic head compute.
    pub hertz_flat: HertzCollision,
    /// LIGGGHTS: largest force on the head along the ball's path, N.
    pub liggghts_peak: f64,
    /// LIGGGHTS: steps with a nonzero head force × Δt, s.
    pub liggghts_duration: f64,
    /// granula: largest force on the head along the ball's path, N.
    pub granula_peak: f64,
    /// granula: steps with a nonzero head force × Δt, s.
    pub granula_duration: f64,
    /// The restitution both codes were given.
    pub restitution: f64,
}

/// Settings of the one-ball case.
#[derive(Clone, Debug, PartialEq)]
pub struct OneBallSettings {
    /// Impact speed, m/s.
    pub velocity: f64,
    /// Time step, s.
    pub dt: f64,
    /// Coefficient of restitution (1: undamped, comparable with Hertz).
    pub restitution: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Ball radius, m.
    pub radius: f64,
    /// Polar angle of the aim point from the tip, degrees.
    pub polar_deg: f64,
    /// Head cell size, m.
    pub head_cell: f64,
    /// `curvature`, degrees; None: LIGGGHTS's default.
    pub curvature_deg: Option<f64>,
}

impl Default for OneBallSettings {
    fn default() -> Self {
        OneBallSettings {
            velocity: 160.0,
            dt: 1e-8,
            restitution: 1.0,
            friction: 0.3,
            radius: 1e-3,
            polar_deg: 30.0,
            head_cell: HEAD_CELL,
            curvature_deg: None,
        }
    }
}

/// The benchmark rod with its tip at the origin, axis +z.
pub fn one_ball_rod() -> RodGeometry {
    RodGeometry { tip: [0.0; 3], axis: [0.0, 0.0, 1.0], radius: granula::impact::ROD_RADIUS, length: 3.0 * granula::impact::ROD_RADIUS }
}

/// The aim point on the head mesh for `aim`, near polar angle `polar_deg`: returns the unit
/// direction from the head centre through it.
pub fn aim_direction(mesh: &RodMesh, rod: &RodGeometry, aim: Aim, polar_deg: f64) -> Vec3 {
    let c = rod.head_centre();
    let a = rod.unit_axis();
    let unit = |p: Vec3| {
        let d = sub(p, c);
        scale(d, 1.0 / norm(d))
    };
    let polar = |p: Vec3| (-dot(unit(p), a)).clamp(-1.0, 1.0).acos().to_degrees();
    let centroid = |t: &stl::Triangle| scale(add(add(t[0], t[1]), t[2]), 1.0 / 3.0);
    let best = mesh
        .head
        .iter()
        .min_by(|x, y| (polar(centroid(x)) - polar_deg).abs().total_cmp(&(polar(centroid(y)) - polar_deg).abs()))
        .copied()
        .unwrap_or([rod.tip; 3]);
    match aim {
        Aim::Face => unit(centroid(&best)),
        Aim::Edge => unit(scale(add(best[0], best[1]), 0.5)),
        Aim::Vertex => unit(best[0]),
    }
}

/// Runs the one-ball case for `aim` in `dir`: LIGGGHTS through the same deck writer (one
/// ball, the head mesh) and granula with its analytic rod.
pub fn one_ball(binary: &Path, dir: &Path, s: &OneBallSettings, aim: Aim, run_liggghts: bool) -> Result<OneBall, PeerError> {
    let steel = Material { restitution: s.restitution, friction: s.friction, ..Material::steel() };
    let rod = one_ball_rod();
    let mesh = stl::rod_mesh(&rod, s.head_cell, SHAFT_CELL)?;
    let n = aim_direction(&mesh, &rod, aim, s.polar_deg);
    let c = rod.head_centre();
    let gap = 0.01 * s.radius;
    let position = add(c, scale(n, rod.radius + s.radius + gap));
    let velocity = scale(n, -s.velocity);
    let mass = sphere_mass(s.radius, steel.density);
    let y = effective_youngs_modulus(steel.youngs_modulus, steel.poisson_ratio, steel.youngs_modulus, steel.poisson_ratio);
    let r_sphere = s.radius * rod.radius / (s.radius + rod.radius);
    let hertz_sphere = HertzCollision::new(r_sphere, mass, y, s.velocity);
    let hertz_flat = HertzCollision::new(s.radius, mass, y, s.velocity);
    let t_end = gap / s.velocity + 3.0 * hertz_flat.duration;
    let steps = (t_end / s.dt).ceil() as u64;
    let ball = ParticleSpec { material: 0, radius: s.radius, position, velocity, angular_velocity: [0.0; 3] };
    let d = scale(n, -1.0); // the ball's direction of travel

    // granula.
    let mut scene = Scene::new(s.dt, steps as f64 * s.dt, vec![steel.clone()]);
    scene.damping = DampingMode::Paper;
    scene.skin = 0.1 * s.radius;
    scene.particles.push(ball);
    scene.add_wall("rod", WallKind::Rod { tip: rod.tip, axis: rod.axis, radius: rod.radius, length: rod.length }, 0);
    scene.validate()?;
    let mut world = granula::world::World::new(&scene);
    let (mut g_peak, mut g_steps) = (0.0f64, 0u64);
    for _ in 0..steps {
        world.step();
        let f = dot(world.wall_forces()[granula::kernels::walls::ROD_HEAD as usize], d);
        g_peak = g_peak.max(f);
        if f != 0.0 {
            g_steps += 1;
        }
    }

    // LIGGGHTS.
    let (mut l_peak, mut l_steps) = (f64::NAN, 0u64);
    let case_dir = dir.join(format!("{aim:?}").to_lowercase());
    let settings = DeckSettings {
        dt: s.dt,
        steps,
        skin: 0.1 * s.radius,
        youngs_modulus: steel.youngs_modulus,
        poisson_ratio: steel.poisson_ratio,
        density: steel.density,
        restitution: s.restitution,
        friction: s.friction,
        rod,
        head_cell: s.head_cell,
        shaft_cell: SHAFT_CELL,
        curvature_deg: s.curvature_deg,
        thermo_every: 100,
        travel: s.velocity * t_end,
        title: format!("one ball at {} m/s onto a head {aim:?}, polar angle {:.1} deg", s.velocity, s.polar_deg),
    };
    write_case(&case_dir, std::slice::from_ref(&ball), &settings)?;
    if run_liggghts {
        run(binary, &case_dir)?;
        let forces = read_forces(&case_dir.join(files::FORCES))?;
        l_peak = 0.0;
        for r in &forces {
            let f = dot(r.1, d);
            l_peak = l_peak.max(f);
            if f != 0.0 {
                l_steps += 1;
            }
        }
    }
    Ok(OneBall {
        aim,
        polar_deg: s.polar_deg,
        hertz_sphere,
        hertz_flat,
        liggghts_peak: l_peak,
        liggghts_duration: l_steps as f64 * s.dt,
        granula_peak: g_peak,
        granula_duration: g_steps as f64 * s.dt,
        restitution: s.restitution,
    })
}

/// The one-ball results as a table.
pub fn print_one_ball(results: &[OneBall], s: &OneBallSettings) -> String {
    let mut t = String::new();
    let w = &mut t;
    let _ = writeln!(
        w,
        "one steel ball (r = {} mm) at {} m/s along the head normal at polar angle ~{} deg, dt = {:e} s, e = {}, mu = {}",
        s.radius * 1e3,
        s.velocity,
        s.polar_deg,
        s.dt,
        s.restitution,
        s.friction
    );
    if let Some(r) = results.first() {
        let _ = writeln!(
            w,
            "  Hertz, ball on rigid sphere R = 10 mm (R* = {:.4} mm): peak {:.1} N, duration {:.3} µs",
            1e3 * s.radius * granula::impact::ROD_RADIUS / (s.radius + granula::impact::ROD_RADIUS),
            r.hertz_sphere.peak_force,
            r.hertz_sphere.duration * 1e6
        );
        let _ = writeln!(
            w,
            "  Hertz, ball on a flat wall (R* = r):               peak {:.1} N, duration {:.3} µs",
            r.hertz_flat.peak_force,
            r.hertz_flat.duration * 1e6
        );
    }
    let _ = writeln!(w, "{:<8} {:>14} {:>10} {:>10} {:>14} {:>10} {:>10}", "aim", "LIGGGHTS peak", "/Hertz", "duration", "granula peak", "/Hertz", "duration");
    for r in results {
        let h = r.hertz_sphere;
        let _ = writeln!(
            w,
            "{:<8} {:>12.1} N {:>10.3} {:>7.3} µs {:>12.1} N {:>10.3} {:>7.3} µs",
            format!("{:?}", r.aim).to_lowercase(),
            r.liggghts_peak,
            r.liggghts_peak / h.peak_force,
            r.liggghts_duration * 1e6,
            r.granula_peak,
            r.granula_peak / h.peak_force,
            r.granula_duration * 1e6
        );
    }
    let _ = writeln!(w, "  (ratios against the ball-on-sphere Hertz peak; durations are steps with a nonzero force × dt)");
    t
}
