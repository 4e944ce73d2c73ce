//! Scene description: the TOML schema, its validation, and the validated [`Scene`] that a
//! [`crate::World`] is built from.
//!
//! Every error names the field (as a path such as `material[1].poisson_ratio`), the valid
//! range, and where the parser knows it, the line of the scene file.
//!
//! The types and the public API are in this file; `parse.rs` reads the TOML, `validate.rs`
//! holds the checks.

use std::path::{Path, PathBuf};

use granula_kernels::damping::DampingMode;

pub(crate) mod packing;
mod parse;
mod validate;
pub mod walls;

/// Largest initial overlap between two particles (or a particle and a wall), as a fraction of
/// the smaller radius, that a scene may contain. A packing at rest at E = 200 GPa overlaps by
/// about 1e-4 R; 1 % is a mistake (or a packing made at far lower stiffness).
pub const MAX_INITIAL_OVERLAP: f64 = 0.01;

/// A mistake in a scene: the field it concerns, what is wrong and how to fix it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{field}: {message}", location(.file, .line))]
pub struct SceneError {
    /// The scene file (or packing file), if the scene came from one.
    pub file: Option<PathBuf>,
    /// Line in that file, where known.
    pub line: Option<usize>,
    /// Path of the field, e.g. `material[0].poisson_ratio`.
    pub field: String,
    /// What is wrong and the valid range.
    pub message: String,
}

fn location(file: &Option<PathBuf>, line: &Option<usize>) -> String {
    match (file, line) {
        (Some(f), Some(l)) => format!("{}:{l}: ", f.display()),
        (Some(f), None) => format!("{}: ", f.display()),
        (None, Some(l)) => format!("line {l}: "),
        (None, None) => String::new(),
    }
}

impl SceneError {
    fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError { file: None, line: None, field: field.into(), message: message.into() }
    }
}

/// One material, SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Name used by particles, walls and pairs.
    pub name: String,
    /// Young's modulus `Y`, Pa (> 0).
    pub youngs_modulus: f64,
    /// Poisson's ratio `ν`, in (−1, 0.5).
    pub poisson_ratio: f64,
    /// Density, kg/m³ (> 0).
    pub density: f64,
    /// Coefficient of restitution `e` against itself, in (0, 1].
    pub restitution: f64,
    /// Coulomb friction `μ` against itself, ≥ 0.
    pub friction: f64,
}

/// Explicit contact values for one pair of different materials.
#[derive(Debug, Clone, PartialEq)]
pub struct PairOverride {
    /// Indices of the two materials.
    pub materials: [usize; 2],
    /// Coefficient of restitution, in (0, 1].
    pub restitution: f64,
    /// Coulomb friction, ≥ 0.
    pub friction: f64,
}

/// One particle of a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleSpec {
    /// Material index.
    pub material: usize,
    /// Radius, m.
    pub radius: f64,
    /// Centre, m.
    pub position: [f64; 3],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    pub angular_velocity: [f64; 3],
}

/// The shape of a wall. Directions need not be unit vectors: the world normalises them.
#[derive(Debug, Clone, PartialEq)]
pub enum WallKind {
    /// Infinite plane through `point` with `normal` towards the particles.
    Plane { point: [f64; 3], normal: [f64; 3] },
    /// Cylinder around the axis through `point` along `axis`; `length` infinite or finite.
    /// `inside`: the particles are inside (default for cylinders).
    Cylinder { point: [f64; 3], axis: [f64; 3], radius: f64, inside: bool, length: f64 },
    /// Sphere about `centre`; `inside`: the particles are inside (default: outside).
    Sphere { centre: [f64; 3], radius: f64, inside: bool },
    /// Cylinder ending in a hemisphere: `tip`, `axis` from the tip into the rod, total `length`.
    Rod { tip: [f64; 3], axis: [f64; 3], radius: f64, length: f64 },
    /// A user's shape (library only; no TOML form): see
    /// [`granula_kernels::walls::WallShape`]. Its parts are reported as `NAME.0`, `NAME.1`, …
    /// when it has more than one.
    Custom(CustomShape),
}

/// A user's wall shape, shared ([`WallKind::Custom`]); equal to another only if it is the same
/// shape object.
#[derive(Debug, Clone)]
pub struct CustomShape(pub std::sync::Arc<dyn granula_kernels::walls::WallShape + Send + Sync>);

impl PartialEq for CustomShape {
    fn eq(&self, other: &CustomShape) -> bool {
        std::sync::Arc::ptr_eq(&self.0, &other.0)
    }
}

/// One wall of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct WallSpec {
    /// Name used in `walls.csv` columns.
    pub name: String,
    /// Shape.
    pub kind: WallKind,
    /// Material index.
    pub material: usize,
}

/// Output settings.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputSpec {
    /// Output directory (relative paths are relative to the working directory).
    pub dir: PathBuf,
    /// Steps between rows of `walls.csv` and `energy.csv` (≥ 1).
    pub wall_every: u64,
    /// Steps between intermediate `state_NNNNNNNN.csv` files; 0: final state only.
    pub state_every: u64,
    /// Steps between ParaView snapshots `particles_NNNNNNNN.vtp` (from step 0 on, listed in
    /// `particles.pvd` at the end of the run); 0: none.
    pub vtk_every: u64,
    /// Steps between `contacts_NNNNNNNN.csv` files of the particle–particle contacts and, in
    /// a scene with walls, `wall_contacts_NNNNNNNN.csv` of the particle–wall contacts (from
    /// step 0 on, [`crate::output::write_contacts`], [`crate::output::write_wall_contacts`]);
    /// 0: none.
    pub contacts_every: u64,
}

/// A validated scene in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Time step, s.
    pub dt: f64,
    /// End time, s.
    pub t_end: f64,
    /// Gravitational acceleration, m/s².
    pub gravity: [f64; 3],
    /// Verlet skin `s`, m.
    pub skin: f64,
    /// Domain bounds `[min corner, max corner]`, m: a particle whose centre leaves them stops
    /// the run (the stability watch, `crate::watch`). `None`: unbounded.
    pub bounds: Option<[[f64; 3]; 2]>,
    /// How the damping follows from the restitution.
    pub damping: DampingMode,
    /// Materials.
    pub materials: Vec<Material>,
    /// Explicit pair values.
    pub pairs: Vec<PairOverride>,
    /// Particles, in stable-id order.
    pub particles: Vec<ParticleSpec>,
    /// Walls.
    pub walls: Vec<WallSpec>,
    /// Output settings.
    pub output: OutputSpec,
}

impl Scene {
    /// Number of time steps, `round(t_end / dt)`.
    pub fn steps(&self) -> u64 {
        (self.t_end / self.dt).round() as u64
    }

    /// Restitution and friction of the pair of materials `a`, `b`: the `[[pair]]` entry if
    /// given, otherwise the smaller restitution and the smaller friction of the two.
    pub fn pair_values(&self, a: usize, b: usize) -> (f64, f64) {
        if let Some(p) = self
            .pairs
            .iter()
            .find(|p| (p.materials[0] == a && p.materials[1] == b) || (p.materials[0] == b && p.materials[1] == a))
        {
            return (p.restitution, p.friction);
        }
        let (ma, mb) = (&self.materials[a], &self.materials[b]);
        (ma.restitution.min(mb.restitution), ma.friction.min(mb.friction))
    }

    /// Loads and validates a scene file. Packing CSV files are read relative to the file.
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: Some(path.to_path_buf()),
            line: None,
            field: "scene".into(),
            message: format!("cannot read the scene file: {e}"),
        })?;
        let base = path.parent().unwrap_or(Path::new("."));
        Scene::from_toml(&text, base).map_err(|mut e| {
            if e.file.is_none() {
                e.file = Some(path.to_path_buf());
            }
            e
        })
    }

    /// Parses and validates a scene from TOML text; `base` resolves packing files.
    pub fn from_toml(text: &str, base: &Path) -> Result<Scene, SceneError> {
        parse::scene_from_toml(text, base)
    }
}

impl Material {
    /// A material from its constants (SI units); checked when the scene is validated.
    pub fn new(name: &str, youngs_modulus: f64, poisson_ratio: f64, density: f64, restitution: f64, friction: f64) -> Self {
        Material { name: name.into(), youngs_modulus, poisson_ratio, density, restitution, friction }
    }

    /// The benchmark's steel: E = 200 GPa, ν = 0.3, ρ = 7800 kg/m³, e = 0.9, μ = 0.3 (docs/model.md).
    pub fn steel() -> Self {
        Material::new("steel", 200e9, 0.3, 7800.0, 0.9, 0.3)
    }
}

impl Scene {
    /// An empty scene built in code: no gravity, zero skin, exact damping, outputs in `out`.
    /// Add materials, particles and walls through the public fields or the helpers below,
    /// then call [`Scene::validate`].
    pub fn new(dt: f64, t_end: f64, materials: Vec<Material>) -> Scene {
        Scene {
            dt,
            t_end,
            gravity: [0.0; 3],
            skin: 0.0,
            bounds: None,
            damping: DampingMode::Exact,
            materials,
            pairs: Vec::new(),
            particles: Vec::new(),
            walls: Vec::new(),
            output: OutputSpec { dir: PathBuf::from("out"), wall_every: 1, state_every: 0, vtk_every: 0, contacts_every: 0 },
        }
    }

    /// Adds a particle at rest in spin; returns its stable id.
    /// `position` and `velocity` are anything that converts into `[f64; 3]`: an array, or a
    /// nalgebra `Point3<f64>` or `Vector3<f64>` ([`crate::geometry`]).
    pub fn add_particle(&mut self, material: usize, radius: f64, position: impl Into<[f64; 3]>, velocity: impl Into<[f64; 3]>) -> usize {
        let (position, velocity) = (position.into(), velocity.into());
        self.particles.push(ParticleSpec { material, radius, position, velocity, angular_velocity: [0.0; 3] });
        self.particles.len() - 1
    }

    /// Adds a wall; returns its index.
    pub fn add_wall(&mut self, name: &str, kind: WallKind, material: usize) -> usize {
        self.walls.push(WallSpec { name: name.into(), kind, material });
        self.walls.len() - 1
    }
}
