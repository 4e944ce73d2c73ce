//! Scene description: the TOML schema, its validation, and the validated [`Scene`] that a
//! [`crate::World`] is built from.
//!
//! Every error names the field (as a path such as `material[1].poisson_ratio`), the valid
//! range, and where the parser knows it, the line of the scene file.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use granula_kernels::damping::DampingMode;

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
        let lines = LineIndex::new(text);
        let raw: RawScene = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| lines.line(s.start));
            let message = e.message().trim().replace('\n', " ");
            SceneError { file: None, line, field: parse_error_field(text, line, &message), message }
        })?;
        let mut spans = HashMap::new();
        let mut sources = Vec::new();
        let scene = lower(raw, base, &lines, &mut spans, &mut sources)?;
        scene.validate().map_err(|mut e| {
            // A particle from a packing file is located by its line in that file.
            let source = particle_index(&e.field).and_then(|k| sources.get(k).cloned().flatten());
            match source {
                Some((file, line)) => {
                    e.file = Some(file);
                    e.line = Some(line);
                }
                None => e.line = e.line.or_else(|| line_of(&spans, &e.field)),
            }
            e
        })?;
        Ok(scene)
    }

    /// Checks every physical constraint of the scene; the error names the offending field.
    pub fn validate(&self) -> Result<(), SceneError> {
        positive("simulation.dt", self.dt)?;
        positive("simulation.t_end", self.t_end)?;
        finite3("simulation.gravity", self.gravity)?;
        if !(self.skin.is_finite() && self.skin >= 0.0) {
            return Err(SceneError::new("simulation.skin", format!("{} must be a finite length ≥ 0 m", self.skin)));
        }
        if let Some([lo, hi]) = self.bounds {
            if !(0..3).all(|d| lo[d].is_finite() && hi[d].is_finite() && lo[d] < hi[d]) {
                return Err(SceneError::new("simulation.bounds", format!("{lo:?} to {hi:?}: the corners must be finite with min < max on every axis")));
            }
            if let Some(k) = self.particles.iter().position(|p| !(0..3).all(|d| lo[d] <= p.position[d] && p.position[d] <= hi[d])) {
                return Err(SceneError::new(
                    "simulation.bounds",
                    format!("particle {k} at {:?} starts outside the bounds {lo:?} to {hi:?}; widen them or move the particle", self.particles[k].position),
                ));
            }
        }
        if self.materials.is_empty() {
            return Err(SceneError::new("material", "the scene defines no [[material]]; add at least one"));
        }
        for (k, m) in self.materials.iter().enumerate() {
            let f = |name: &str| format!("material[{k}].{name}");
            if self.materials[..k].iter().any(|o| o.name == m.name) {
                return Err(SceneError::new(f("name"), format!("material \"{}\" is defined twice", m.name)));
            }
            positive(&f("youngs_modulus"), m.youngs_modulus)?;
            if !(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5) {
                return Err(SceneError::new(
                    f("poisson_ratio"),
                    format!("{} is outside the physical range −1 < ν < 0.5", m.poisson_ratio),
                ));
            }
            positive(&f("density"), m.density)?;
            restitution(&f("restitution"), m.restitution)?;
            friction(&f("friction"), m.friction)?;
        }
        for (k, p) in self.pairs.iter().enumerate() {
            let f = |name: &str| format!("pair[{k}].{name}");
            for &m in &p.materials {
                if m >= self.materials.len() {
                    return Err(SceneError::new(f("materials"), format!("material index {m} does not exist")));
                }
            }
            if self.pairs[..k].iter().any(|o| {
                let (a, b) = (o.materials[0], o.materials[1]);
                (a == p.materials[0] && b == p.materials[1]) || (a == p.materials[1] && b == p.materials[0])
            }) {
                return Err(SceneError::new(f("materials"), "this pair of materials is given twice"));
            }
            restitution(&f("restitution"), p.restitution)?;
            friction(&f("friction"), p.friction)?;
        }
        if self.particles.is_empty() {
            return Err(SceneError::new("particle", "the scene has no particles; add [[particle]] or [[particles]]"));
        }
        for (k, p) in self.particles.iter().enumerate() {
            let f = |name: &str| format!("particle[{k}].{name}");
            if p.material >= self.materials.len() {
                return Err(SceneError::new(f("material"), format!("material index {} does not exist", p.material)));
            }
            positive(&f("radius"), p.radius)?;
            finite3(&f("position"), p.position)?;
            finite3(&f("velocity"), p.velocity)?;
            finite3(&f("angular_velocity"), p.angular_velocity)?;
        }
        for (k, w) in self.walls.iter().enumerate() {
            let f = |name: &str| format!("wall[{k}].{name}");
            if w.name.is_empty() || w.name.contains([',', '"', '\n']) {
                return Err(SceneError::new(f("name"), "a wall name must be non-empty without commas, quotes or newlines"));
            }
            if self.walls[..k].iter().any(|o| o.name == w.name) {
                return Err(SceneError::new(f("name"), format!("wall \"{}\" is defined twice", w.name)));
            }
            if w.material >= self.materials.len() {
                return Err(SceneError::new(f("material"), format!("material index {} does not exist", w.material)));
            }
            match w.kind {
                WallKind::Custom(CustomShape(ref shape)) => {
                    if shape.parts() == 0 {
                        return Err(SceneError::new(f("parts"), "a custom wall must report at least one part"));
                    }
                }
                WallKind::Plane { point, normal } => {
                    finite3(&f("point"), point)?;
                    direction(&f("normal"), normal)?;
                }
                WallKind::Cylinder { point, axis, radius, length, .. } => {
                    finite3(&f("point"), point)?;
                    direction(&f("axis"), axis)?;
                    positive(&f("radius"), radius)?;
                    if !(length > 0.0) {
                        return Err(SceneError::new(f("length"), format!("{length} must be > 0 m (omit it for an infinite cylinder)")));
                    }
                }
                WallKind::Sphere { centre, radius, .. } => {
                    finite3(&f("centre"), centre)?;
                    positive(&f("radius"), radius)?;
                }
                WallKind::Rod { tip, axis, radius, length } => {
                    finite3(&f("tip"), tip)?;
                    direction(&f("axis"), axis)?;
                    positive(&f("radius"), radius)?;
                    positive(&f("length"), length)?;
                    if length < radius {
                        return Err(SceneError::new(
                            f("length"),
                            format!("{length} m is shorter than the head radius {radius} m; the length is measured from the tip"),
                        ));
                    }
                }
            }
        }
        if self.output.wall_every == 0 {
            return Err(SceneError::new("output.wall_every", "must be ≥ 1 (steps between rows)"));
        }
        if self.steps() == 0 {
            return Err(SceneError::new("simulation.t_end", format!("{} s is shorter than half a step dt = {} s", self.t_end, self.dt)));
        }
        crate::neighbour::check_initial_overlaps(self)
    }
}

fn positive(field: &str, v: f64) -> Result<(), SceneError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SceneError::new(field, format!("{v} must be a finite number > 0 (SI units)")))
    }
}

fn finite3(field: &str, v: [f64; 3]) -> Result<(), SceneError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(SceneError::new(field, format!("{v:?} must have three finite components (no nan or inf)")))
    }
}

/// A direction: finite and not zero (the world normalises it).
fn direction(field: &str, v: [f64; 3]) -> Result<(), SceneError> {
    finite3(field, v)?;
    let n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if n2 > 0.0 && n2.is_finite() {
        Ok(())
    } else {
        Err(SceneError::new(field, format!("{v:?} must be a non-zero direction")))
    }
}

fn restitution(field: &str, e: f64) -> Result<(), SceneError> {
    if e > 0.0 && e <= 1.0 {
        Ok(())
    } else {
        Err(SceneError::new(field, format!("{e} is outside (0, 1]: the coefficient of restitution must satisfy 0 < e ≤ 1")))
    }
}

fn friction(field: &str, mu: f64) -> Result<(), SceneError> {
    if mu.is_finite() && mu >= 0.0 {
        Ok(())
    } else {
        Err(SceneError::new(field, format!("{mu} must be a finite friction coefficient ≥ 0")))
    }
}

/// The particle index of a field path `particle[k]…`.
fn particle_index(field: &str) -> Option<usize> {
    field.strip_prefix("particle[")?.split(']').next()?.parse().ok()
}

/// The field a TOML parse error concerns: the table enclosing `line` (`material[1]` for the
/// second `[[material]]`) and the key named in the message or written on that line.
fn parse_error_field(text: &str, line: Option<usize>, message: &str) -> String {
    let Some(line) = line else { return "scene".into() };
    let mut table = String::new();
    let mut counts: HashMap<String, usize> = HashMap::new();
    let mut key = None;
    for (k, l) in text.lines().take(line).enumerate() {
        let l = l.trim();
        if let Some(name) = l.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let n = counts.entry(name.trim().to_string()).or_insert(0);
            table = format!("{}[{}]", name.trim(), *n);
            *n += 1;
        } else if let Some(name) = l.strip_prefix('[').and_then(|r| r.split(']').next()) {
            table = name.trim().to_string();
        } else if k + 1 == line {
            key = l.split('=').next().map(str::trim).filter(|k| !k.is_empty() && !k.starts_with('#') && l.contains('='));
        }
    }
    let named = ["missing field `", "unknown field `"]
        .iter()
        .find_map(|p| message.split(p).nth(1).and_then(|r| r.split('`').next()));
    match (named.or(key), table.is_empty()) {
        (Some(k), false) => format!("{table}.{k}"),
        (Some(k), true) => k.to_string(),
        (None, false) => table,
        (None, true) => "scene".into(),
    }
}

/// Byte offset → 1-based line number.
struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex { starts }
    }

    fn line(&self, offset: usize) -> usize {
        self.starts.partition_point(|&s| s <= offset)
    }
}

/// The line of a field path, or of its nearest enclosing entry (`particle[3]` for
/// `particle[3].radius`).
fn line_of(spans: &HashMap<String, usize>, field: &str) -> Option<usize> {
    let mut key = field;
    loop {
        if let Some(&l) = spans.get(key) {
            return Some(l);
        }
        key = &key[..key.rfind(['.', '['])?];
    }
}

// ---- The TOML schema as the parser sees it -------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    simulation: RawSimulation,
    #[serde(default)]
    material: Vec<Spanned<RawMaterial>>,
    #[serde(default)]
    pair: Vec<Spanned<RawPair>>,
    #[serde(default)]
    particle: Vec<Spanned<RawParticle>>,
    #[serde(default)]
    particles: Vec<Spanned<RawParticles>>,
    #[serde(default)]
    wall: Vec<Spanned<RawWall>>,
    #[serde(default)]
    output: Option<RawOutput>,
}

type S<T> = Spanned<T>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSimulation {
    dt: S<f64>,
    t_end: S<f64>,
    #[serde(default)]
    gravity: Option<S<[f64; 3]>>,
    #[serde(default)]
    skin: Option<S<f64>>,
    #[serde(default)]
    bounds: Option<S<[[f64; 3]; 2]>>,
    #[serde(default)]
    damping: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    name: S<String>,
    youngs_modulus: S<f64>,
    poisson_ratio: S<f64>,
    density: S<f64>,
    restitution: S<f64>,
    friction: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPair {
    materials: S<[String; 2]>,
    restitution: S<f64>,
    friction: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParticle {
    material: S<String>,
    radius: S<f64>,
    position: S<[f64; 3]>,
    #[serde(default)]
    velocity: Option<S<[f64; 3]>>,
    #[serde(default)]
    angular_velocity: Option<S<[f64; 3]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParticles {
    file: S<String>,
    material: S<String>,
    #[serde(default)]
    velocity: Option<S<[f64; 3]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWall {
    name: S<String>,
    #[serde(rename = "type")]
    kind: S<String>,
    material: S<String>,
    #[serde(default)]
    point: Option<S<[f64; 3]>>,
    #[serde(default)]
    normal: Option<S<[f64; 3]>>,
    #[serde(default)]
    axis: Option<S<[f64; 3]>>,
    #[serde(default)]
    centre: Option<S<[f64; 3]>>,
    #[serde(default)]
    tip: Option<S<[f64; 3]>>,
    #[serde(default)]
    radius: Option<S<f64>>,
    #[serde(default)]
    length: Option<S<f64>>,
    #[serde(default)]
    side: Option<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawOutput {
    #[serde(default)]
    dir: Option<String>,
    #[serde(default)]
    wall_every: Option<S<i64>>,
    #[serde(default)]
    state_every: Option<S<i64>>,
    #[serde(default)]
    vtk_every: Option<S<i64>>,
    #[serde(default)]
    contacts_every: Option<S<i64>>,
}

/// Records the line of `path` and returns the value.
fn take<T>(s: S<T>, path: String, lines: &LineIndex, spans: &mut HashMap<String, usize>) -> T {
    spans.insert(path, lines.line(s.span().start));
    s.into_inner()
}

/// Where a particle came from: `Some((file, line))` for a packing-file ball.
type Source = Option<(PathBuf, usize)>;

fn lower(
    raw: RawScene,
    base: &Path,
    lines: &LineIndex,
    spans: &mut HashMap<String, usize>,
    sources: &mut Vec<Source>,
) -> Result<Scene, SceneError> {
    let at = |s: &std::ops::Range<usize>| Some(lines.line(s.start));
    let sim = raw.simulation;
    let dt = take(sim.dt, "simulation.dt".into(), lines, spans);
    let t_end = take(sim.t_end, "simulation.t_end".into(), lines, spans);
    let gravity = sim.gravity.map(|g| take(g, "simulation.gravity".into(), lines, spans)).unwrap_or([0.0; 3]);
    let skin_given = sim.skin.map(|s| take(s, "simulation.skin".into(), lines, spans));
    let bounds = sim.bounds.map(|b| take(b, "simulation.bounds".into(), lines, spans));
    let damping = match sim.damping {
        None => DampingMode::Exact,
        Some(d) => {
            let line = at(&d.span());
            match d.into_inner().as_str() {
                "paper" => DampingMode::Paper,
                "exact" => DampingMode::Exact,
                other => {
                    return Err(SceneError {
                        file: None,
                        line,
                        field: "simulation.damping".into(),
                        message: format!("\"{other}\" is not a damping mode: use \"paper\" or \"exact\""),
                    })
                }
            }
        }
    };

    let mut materials = Vec::new();
    for (k, m) in raw.material.into_iter().enumerate() {
        spans.insert(format!("material[{k}]"), lines.line(m.span().start));
        let m = m.into_inner();
        let p = |f: &str| format!("material[{k}].{f}");
        materials.push(Material {
            name: take(m.name, p("name"), lines, spans),
            youngs_modulus: take(m.youngs_modulus, p("youngs_modulus"), lines, spans),
            poisson_ratio: take(m.poisson_ratio, p("poisson_ratio"), lines, spans),
            density: take(m.density, p("density"), lines, spans),
            restitution: take(m.restitution, p("restitution"), lines, spans),
            friction: take(m.friction, p("friction"), lines, spans),
        });
    }
    let material_index = |name: &str, field: String, line: Option<usize>| -> Result<usize, SceneError> {
        materials.iter().position(|m| m.name == name).ok_or_else(|| SceneError {
            file: None,
            line,
            field,
            message: format!(
                "unknown material \"{name}\"; defined: {}",
                materials.iter().map(|m| format!("\"{}\"", m.name)).collect::<Vec<_>>().join(", ")
            ),
        })
    };

    let mut pairs = Vec::new();
    for (k, p) in raw.pair.into_iter().enumerate() {
        spans.insert(format!("pair[{k}]"), lines.line(p.span().start));
        let p = p.into_inner();
        let line = at(&p.materials.span());
        let [a, b] = p.materials.into_inner();
        let field = format!("pair[{k}].materials");
        pairs.push(PairOverride {
            materials: [material_index(&a, field.clone(), line)?, material_index(&b, field, line)?],
            restitution: take(p.restitution, format!("pair[{k}].restitution"), lines, spans),
            friction: take(p.friction, format!("pair[{k}].friction"), lines, spans),
        });
    }

    let mut particles = Vec::new();
    for p in raw.particle {
        let k = particles.len();
        spans.insert(format!("particle[{k}]"), lines.line(p.span().start));
        let p = p.into_inner();
        let line = at(&p.material.span());
        particles.push(ParticleSpec {
            material: material_index(&p.material.into_inner(), format!("particle[{k}].material"), line)?,
            radius: take(p.radius, format!("particle[{k}].radius"), lines, spans),
            position: take(p.position, format!("particle[{k}].position"), lines, spans),
            velocity: p.velocity.map(|v| take(v, format!("particle[{k}].velocity"), lines, spans)).unwrap_or([0.0; 3]),
            angular_velocity: p
                .angular_velocity
                .map(|v| take(v, format!("particle[{k}].angular_velocity"), lines, spans))
                .unwrap_or([0.0; 3]),
        });
        sources.push(None);
    }
    for (g, set) in raw.particles.into_iter().enumerate() {
        let set_line = lines.line(set.span().start);
        let set = set.into_inner();
        let line = at(&set.material.span());
        let material = material_index(&set.material.into_inner(), format!("particles[{g}].material"), line)?;
        let velocity = set.velocity.map(|v| take(v, format!("particles[{g}].velocity"), lines, spans)).unwrap_or([0.0; 3]);
        let file = base.join(set.file.into_inner());
        let first = particles.len();
        let csv_lines = crate::packing::read_csv(&file, g, material, velocity, &mut particles)?;
        for k in first..particles.len() {
            spans.insert(format!("particle[{k}]"), set_line);
        }
        sources.extend(csv_lines.into_iter().map(|l| Some((file.clone(), l))));
    }

    let mut walls = Vec::new();
    for (k, w) in raw.wall.into_iter().enumerate() {
        spans.insert(format!("wall[{k}]"), lines.line(w.span().start));
        let w = w.into_inner();
        walls.push(lower_wall(k, w, lines, spans, &material_index)?);
    }

    let output = match raw.output {
        None => OutputSpec { dir: PathBuf::from("out"), wall_every: 1, state_every: 0, vtk_every: 0, contacts_every: 0 },
        Some(o) => {
            let count = |v: Option<S<i64>>, name: &str, default: u64, spans: &mut HashMap<String, usize>| {
                let Some(v) = v else { return Ok(default) };
                let line = at(&v.span());
                let n = take(v, format!("output.{name}"), lines, spans);
                u64::try_from(n).map_err(|_| SceneError {
                    file: None,
                    line,
                    field: format!("output.{name}"),
                    message: format!("{n} must be a step count ≥ 0"),
                })
            };
            OutputSpec {
                dir: PathBuf::from(o.dir.unwrap_or_else(|| "out".into())),
                wall_every: count(o.wall_every, "wall_every", 1, spans)?,
                state_every: count(o.state_every, "state_every", 0, spans)?,
                vtk_every: count(o.vtk_every, "vtk_every", 0, spans)?,
                contacts_every: count(o.contacts_every, "contacts_every", 0, spans)?,
            }
        }
    };

    // Default skin: 5 % of the largest diameter (0.1 mm for the benchmark's 2 mm balls).
    let skin = skin_given.unwrap_or_else(|| 0.1 * particles.iter().map(|p| p.radius).fold(0.0, f64::max));
    Ok(Scene { dt, t_end, gravity, skin, bounds, damping, materials, pairs, particles, walls, output })
}

/// Looks up a material by name for a field, or the error naming the field and its line.
type MaterialIndex<'a> = dyn Fn(&str, String, Option<usize>) -> Result<usize, SceneError> + 'a;

fn lower_wall(
    k: usize,
    w: RawWall,
    lines: &LineIndex,
    spans: &mut HashMap<String, usize>,
    material_index: &MaterialIndex,
) -> Result<WallSpec, SceneError> {
    let wall_line = spans.get(&format!("wall[{k}]")).copied();
    let kind_line = Some(lines.line(w.kind.span().start));
    let kind_name = w.kind.into_inner();
    let name = take(w.name, format!("wall[{k}].name"), lines, spans);
    let material_line = Some(lines.line(w.material.span().start));
    let material = material_index(&w.material.into_inner(), format!("wall[{k}].material"), material_line)?;
    let err = |field: &str, line: Option<usize>, message: String| SceneError {
        file: None,
        line,
        field: format!("wall[{k}].{field}"),
        message,
    };
    // Which keys each kind takes; anything else given is a mistake, not silently ignored.
    let allowed: &[&str] = match kind_name.as_str() {
        "plane" => &["point", "normal"],
        "cylinder" => &["point", "axis", "radius", "length", "side"],
        "sphere" => &["centre", "radius", "side"],
        "rod" => &["tip", "axis", "radius", "length"],
        other => {
            return Err(err(
                "type",
                kind_line,
                format!("\"{other}\" is not a wall type: use \"plane\", \"cylinder\", \"sphere\" or \"rod\""),
            ))
        }
    };
    let given: [(&str, Option<usize>); 8] = [
        ("point", w.point.as_ref().map(|s| lines.line(s.span().start))),
        ("normal", w.normal.as_ref().map(|s| lines.line(s.span().start))),
        ("axis", w.axis.as_ref().map(|s| lines.line(s.span().start))),
        ("centre", w.centre.as_ref().map(|s| lines.line(s.span().start))),
        ("tip", w.tip.as_ref().map(|s| lines.line(s.span().start))),
        ("radius", w.radius.as_ref().map(|s| lines.line(s.span().start))),
        ("length", w.length.as_ref().map(|s| lines.line(s.span().start))),
        ("side", w.side.as_ref().map(|s| lines.line(s.span().start))),
    ];
    for (key, line) in given {
        if line.is_some() && !allowed.contains(&key) {
            return Err(err(key, line, format!("a {kind_name} wall has no `{key}`; its keys are {}", allowed.join(", "))));
        }
    }
    let need3 = |v: Option<S<[f64; 3]>>, key: &str, spans: &mut HashMap<String, usize>| {
        v.map(|v| take(v, format!("wall[{k}].{key}"), lines, spans))
            .ok_or_else(|| err(key, wall_line, format!("a {kind_name} wall needs `{key}`")))
    };
    let need = |v: Option<S<f64>>, key: &str, spans: &mut HashMap<String, usize>| {
        v.map(|v| take(v, format!("wall[{k}].{key}"), lines, spans))
            .ok_or_else(|| err(key, wall_line, format!("a {kind_name} wall needs `{key}`")))
    };
    let side = |v: Option<S<String>>| -> Result<bool, SceneError> {
        match v {
            None => Ok(kind_name == "cylinder"),
            Some(s) => {
                let line = Some(lines.line(s.span().start));
                match s.into_inner().as_str() {
                    "inner" => Ok(true),
                    "outer" => Ok(false),
                    other => Err(err("side", line, format!("\"{other}\" is not a side: use \"inner\" or \"outer\""))),
                }
            }
        }
    };
    let kind = match kind_name.as_str() {
        "plane" => WallKind::Plane { point: need3(w.point, "point", spans)?, normal: need3(w.normal, "normal", spans)? },
        "cylinder" => WallKind::Cylinder {
            point: need3(w.point, "point", spans)?,
            axis: need3(w.axis, "axis", spans)?,
            radius: need(w.radius, "radius", spans)?,
            inside: side(w.side)?,
            length: w.length.map(|v| take(v, format!("wall[{k}].length"), lines, spans)).unwrap_or(f64::INFINITY),
        },
        "sphere" => WallKind::Sphere {
            centre: need3(w.centre, "centre", spans)?,
            radius: need(w.radius, "radius", spans)?,
            inside: side(w.side)?,
        },
        _ => WallKind::Rod {
            tip: need3(w.tip, "tip", spans)?,
            axis: need3(w.axis, "axis", spans)?,
            radius: need(w.radius, "radius", spans)?,
            length: need(w.length, "length", spans)?,
        },
    };
    Ok(WallSpec { name, kind, material })
}

impl Material {
    /// A material from its constants (SI units); checked when the scene is validated.
    pub fn new(name: &str, youngs_modulus: f64, poisson_ratio: f64, density: f64, restitution: f64, friction: f64) -> Self {
        Material { name: name.into(), youngs_modulus, poisson_ratio, density, restitution, friction }
    }

    /// The benchmark's steel: E = 200 GPa, ν = 0.3, ρ = 7800 kg/m³, e = 0.9, μ = 0.3 (MODEL.md).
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
    pub fn add_particle(&mut self, material: usize, radius: f64, position: [f64; 3], velocity: [f64; 3]) -> usize {
        self.particles.push(ParticleSpec { material, radius, position, velocity, angular_velocity: [0.0; 3] });
        self.particles.len() - 1
    }

    /// Adds a wall; returns its index.
    pub fn add_wall(&mut self, name: &str, kind: WallKind, material: usize) -> usize {
        self.walls.push(WallSpec { name: name.into(), kind, material });
        self.walls.len() - 1
    }
}
