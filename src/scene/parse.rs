//! Reading a scene from TOML: the schema as the parser sees it, its lowering to a [`Scene`]
//! (materials by name, packing files, wall types) and the lines of the fields for the errors.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use granula_kernels::damping::DampingMode;

use super::{Material, OutputSpec, PairOverride, ParticleSpec, Scene, SceneError, WallKind, WallSpec};

/// [`Scene::from_toml`]: parses, lowers and validates; an error is located by the line of its
/// field (or, for a packing-file ball, by the file and line it came from).
pub(super) fn scene_from_toml(text: &str, base: &Path) -> Result<Scene, SceneError> {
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
        let csv_lines = crate::scene::packing::read_csv(&file, g, material, velocity, &mut particles)?;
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
