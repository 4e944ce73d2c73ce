//! The LIGGGHTS case: the deck, the `read_data` file and the rod meshes of a granula scene.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use granula::kernels::vec3::{add, norm, scale};
use granula::scene::{ParticleSpec, Scene};
use granula::internals::stl::{self, RodGeometry, RodMesh};

use super::files;
use crate::error::{io_err, PeerError};

/// Everything the deck needs besides the balls.
#[derive(Clone, Debug, PartialEq)]
pub struct DeckSettings {
    /// Time step, s.
    pub dt: f64,
    /// Steps to run.
    pub steps: u64,
    /// Neighbour skin, m.
    pub skin: f64,
    /// Young's modulus of balls and rod, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio of balls and rod.
    pub poisson_ratio: f64,
    /// Density of the balls, kg/m³.
    pub density: f64,
    /// Coefficient of restitution (ball–ball and ball–rod).
    pub restitution: f64,
    /// Friction coefficient (ball–ball and ball–rod).
    pub friction: f64,
    /// The rod, in granula's frame (used as is). Its `length` is the meshed length from
    /// the tip, which [`impact_settings`] cuts to what the balls can reach.
    pub rod: RodGeometry,
    /// Head cell size, m.
    pub head_cell: f64,
    /// Shaft ring spacing, m.
    pub shaft_cell: f64,
    /// `curvature` of the head and shaft meshes, degrees; `None`: LIGGGHTS's default.
    pub curvature_deg: Option<f64>,
    /// Steps between thermo lines (and `check/timestep/gran` evaluations, which must match).
    pub thermo_every: u64,
    /// Largest distance a ball can travel during the run, m (sets the box margin).
    pub travel: f64,
    /// A comment line for the deck's header.
    pub title: String,
}

/// The simulation box: the balls (grown by 1.5 × the travel in every direction, so a ball
/// would have to move 1.5 × faster than any ball starts to leave it) and the rod, plus a
/// millimetre. The boundaries are fixed (`f f f`; shrink-wrapping with `m m m` cost 30 % more
/// per step with the mesh); a ball that leaves anyway is lost, which the comparison reports
/// from the atom count at the end.
pub fn simulation_box(balls: &[ParticleSpec], s: &DeckSettings) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for b in balls {
        for d in 0..3 {
            lo[d] = lo[d].min(b.position[d] - b.radius - 1.5 * s.travel);
            hi[d] = hi[d].max(b.position[d] + b.radius + 1.5 * s.travel);
        }
    }
    let a = s.rod.unit_axis();
    let end = add(s.rod.tip, scale(a, s.rod.length));
    for d in 0..3 {
        // A cylinder's extent across axis component a_d is r sqrt(1 − a_d²).
        let half = s.rod.radius * (1.0 - a[d] * a[d]).max(0.0).sqrt();
        let c = s.rod.head_centre();
        for p in [c, end] {
            lo[d] = lo[d].min(p[d] - half);
            hi[d] = hi[d].max(p[d] + half);
        }
        lo[d] = lo[d].min(s.rod.tip[d]);
        hi[d] = hi[d].max(s.rod.tip[d]);
        lo[d] -= 1e-3;
        hi[d] += 1e-3;
    }
    (lo, hi)
}

/// The `read_data` file: header, `Atoms` (`id type diameter density x y z`, type 1) and
/// `Velocities` (`id vx vy vz ωx ωy ωz`), every number in shortest round-trip form.
pub fn data_text(balls: &[ParticleSpec], density: f64, bx: ([f64; 3], [f64; 3]), title: &str) -> String {
    let mut t = String::with_capacity(120 * balls.len() + 400);
    let _ = writeln!(t, "LIGGGHTS data file written by granula: {title}");
    let _ = writeln!(t);
    let _ = writeln!(t, "{} atoms", balls.len());
    let _ = writeln!(t, "2 atom types");
    let _ = writeln!(t);
    for (d, name) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(t, "{:e} {:e} {name}lo {name}hi", bx.0[d], bx.1[d]);
    }
    let _ = writeln!(t);
    let _ = writeln!(t, "Atoms");
    let _ = writeln!(t);
    for (k, b) in balls.iter().enumerate() {
        let p = b.position;
        let _ = writeln!(t, "{} 1 {:e} {:e} {:e} {:e} {:e}", k + 1, 2.0 * b.radius, density, p[0], p[1], p[2]);
    }
    let _ = writeln!(t);
    let _ = writeln!(t, "Velocities");
    let _ = writeln!(t);
    for (k, b) in balls.iter().enumerate() {
        let (v, w) = (b.velocity, b.angular_velocity);
        let _ = writeln!(t, "{} {:e} {:e} {:e} {:e} {:e} {:e}", k + 1, v[0], v[1], v[2], w[0], w[1], w[2]);
    }
    t
}

/// The input deck (see the module documentation and the README for the reasons of each
/// setting). Type 1 is the balls, type 2 the rod; both get the same material.
pub fn deck_text(s: &DeckSettings, atoms: usize) -> String {
    let e = s.restitution;
    let mu = s.friction;
    let curvature = s.curvature_deg.map(|c| format!(" curvature {c:e}")).unwrap_or_default();
    let mut t = String::new();
    let w = &mut t;
    let _ = writeln!(w, "# LIGGGHTS 3.8 deck written by granula-peers (`granula-peers liggghts`): {}", s.title);
    let _ = writeln!(w, "# {atoms} balls from {}, rod meshes {} and {}.", files::DATA, files::HEAD, files::SHAFT);
    let _ = writeln!(w, "# Same balls, material, e, mu, dt, skin and steps as the granula run; paper damping");
    let _ = writeln!(w, "# (beta = ln e / sqrt(ln^2 e + pi^2)) with the normal force clipped at 0 (limitForce on),");
    let _ = writeln!(w, "# as granula's damping = \"paper\".");
    let _ = writeln!(w, "atom_style granular");
    let _ = writeln!(w, "atom_modify map array");
    let _ = writeln!(w, "boundary f f f");
    let _ = writeln!(w, "newton off");
    let _ = writeln!(w, "communicate single vel yes");
    let _ = writeln!(w, "units si");
    let _ = writeln!(w, "read_data {}", files::DATA);
    let _ = writeln!(w, "neighbor {:e} bin", s.skin);
    let _ = writeln!(w, "neigh_modify delay 0");
    let _ = writeln!(w, "hard_particles yes");
    let _ = writeln!(w, "fix m1 all property/global youngsModulus peratomtype {0:e} {0:e}", s.youngs_modulus);
    let _ = writeln!(w, "fix m2 all property/global poissonsRatio peratomtype {0:e} {0:e}", s.poisson_ratio);
    let _ = writeln!(w, "fix m3 all property/global coefficientRestitution peratomtypepair 2 {e:e} {e:e} {e:e} {e:e}");
    let _ = writeln!(w, "fix m4 all property/global coefficientFriction peratomtypepair 2 {mu:e} {mu:e} {mu:e} {mu:e}");
    let _ = writeln!(w, "pair_style gran model hertz tangential history limitForce on");
    let _ = writeln!(w, "pair_coeff * *");
    let _ = writeln!(w, "timestep {:e}", s.dt);
    let _ = writeln!(w, "fix head all mesh/surface/stress file {} type 2 scale 0.001{curvature}", files::HEAD);
    let _ = writeln!(w, "fix shaft all mesh/surface/stress file {} type 2 scale 0.001{curvature}", files::SHAFT);
    let _ = writeln!(w, "fix walls all wall/gran model hertz tangential history mesh n_meshes 2 meshes head shaft limitForce on");
    let _ = writeln!(w, "fix integr all nve/sphere");
    let _ = writeln!(w, "fix ts all check/timestep/gran {} 0.2 0.2", s.thermo_every);
    let _ = writeln!(w, "variable n equal step");
    for (k, c) in ["hx", "hy", "hz"].iter().enumerate() {
        let _ = writeln!(w, "variable {c} equal f_head[{}]", k + 1);
    }
    for (k, c) in ["sx", "sy", "sz"].iter().enumerate() {
        let _ = writeln!(w, "variable {c} equal f_shaft[{}]", k + 1);
    }
    let _ = writeln!(
        w,
        "fix out all print 1 \"${{n}} ${{hx}} ${{hy}} ${{hz}} ${{sx}} ${{sy}} ${{sz}}\" file {} screen no title \"# step head_fx head_fy head_fz shaft_fx shaft_fy shaft_fz (N, force of the balls on the mesh)\"",
        files::FORCES
    );
    let _ = writeln!(w, "thermo_style custom step atoms ke cpu");
    let _ = writeln!(w, "thermo {}", s.thermo_every);
    let _ = writeln!(w, "thermo_modify lost ignore norm no");
    let _ = writeln!(w, "run {}", s.steps);
    t
}

/// The files of a written case.
#[derive(Clone, Debug)]
pub struct Case {
    /// The case directory.
    pub dir: PathBuf,
    /// The mesh that was written.
    pub mesh: RodMesh,
    /// The settings.
    pub settings: DeckSettings,
    /// Balls in the data file.
    pub atoms: usize,
}

/// Writes the deck, the data file and both meshes into `dir` (created if needed), each
/// atomically.
pub fn write_case(dir: &Path, balls: &[ParticleSpec], settings: &DeckSettings) -> Result<Case, PeerError> {
    if !(settings.dt.is_finite() && settings.dt > 0.0) {
        return Err(PeerError::Setting(format!("dt {} must be > 0", settings.dt)));
    }
    if settings.thermo_every == 0 {
        return Err(PeerError::Setting("thermo interval must be ≥ 1".into()));
    }
    if balls.is_empty() {
        return Err(PeerError::Setting("no balls".into()));
    }
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let mesh = stl::rod_mesh(&settings.rod, settings.head_cell, settings.shaft_cell)?;
    stl::write_ascii(&dir.join(files::HEAD), "head", &mesh.head, 1e-3)?;
    stl::write_ascii(&dir.join(files::SHAFT), "shaft", &mesh.shaft, 1e-3)?;
    let bx = simulation_box(balls, settings);
    let data = data_text(balls, settings.density, bx, &settings.title);
    stl::write_atomic(&dir.join(files::DATA), |w| w.write_all(data.as_bytes()))?;
    let deck = deck_text(settings, balls.len());
    stl::write_atomic(&dir.join(files::DECK), |w| w.write_all(deck.as_bytes()))?;
    Ok(Case { dir: dir.to_path_buf(), mesh, settings: settings.clone(), atoms: balls.len() })
}

/// Length of the rod to mesh, from the tip: no ball starts beyond the tip, so in free flight
/// none gets further than `travel = v_max t_end` past it; the mesh covers 1.25 × that plus
/// 2 mm (at least the head plus 2 mm), capped at the rod's length. The facets further along
/// could never be touched but would cost LIGGGHTS time every step.
pub fn meshed_length(radius: f64, length: f64, travel: f64) -> f64 {
    (radius + 2e-3).max(1.25 * travel + 2e-3).min(length)
}

/// The deck settings for an impact scene.
pub fn impact_settings(scene: &Scene, rod: &granula::impact::Rod, head_cell: f64, shaft_cell: f64, curvature_deg: Option<f64>) -> DeckSettings {
    let m = &scene.materials[0];
    let (e, mu) = scene.pair_values(0, 0);
    let vmax = scene.particles.iter().map(|p| norm(p.velocity)).fold(0.0, f64::max);
    DeckSettings {
        dt: scene.dt,
        steps: scene.steps(),
        skin: scene.skin,
        youngs_modulus: m.youngs_modulus,
        poisson_ratio: m.poisson_ratio,
        density: m.density,
        restitution: e,
        friction: mu,
        rod: RodGeometry { tip: rod.tip, axis: rod.axis, radius: rod.radius, length: meshed_length(rod.radius, rod.length, vmax * scene.t_end) },
        head_cell,
        shaft_cell,
        curvature_deg,
        thermo_every: 1000,
        travel: vmax * scene.t_end,
        title: format!("impact of {} balls at {vmax} m/s, dt {:e} s, {} steps", scene.particles.len(), scene.dt, scene.steps()),
    }
}
