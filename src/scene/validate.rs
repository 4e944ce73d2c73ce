//! The checks of a [`Scene`]: every physical constraint, each error naming the offending field
//! and the valid range.

use super::{CustomShape, Scene, SceneError, WallKind, MAX_INITIAL_OVERLAP};
use crate::neighbour::{CellSearch, Spheres};

impl Scene {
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
        check_initial_overlaps(self)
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

/// Rejects a scene whose particles overlap each other (or coincide) by more than
/// [`MAX_INITIAL_OVERLAP`] of the smaller radius, or overlap a wall likewise.
pub(crate) fn check_initial_overlaps(scene: &Scene) -> Result<(), SceneError> {
    let n = scene.particles.len();
    let col = |d: usize| -> Vec<f64> { scene.particles.iter().map(|p| p.position[d]).collect() };
    let (x, y, z) = (col(0), col(1), col(2));
    let radius: Vec<f64> = scene.particles.iter().map(|p| p.radius).collect();
    let id: Vec<u32> = (0..n as u32).collect();
    let spheres = Spheres { x: &x, y: &y, z: &z, radius: &radius, id: &id };
    let (mut pi, mut pj, mut keys) = (Vec::new(), Vec::new(), Vec::new());
    CellSearch::default().find(spheres, 0.0, &mut pi, &mut pj, &mut keys);
    for (&a, &b) in pi.iter().zip(&pj) {
        let (a, b) = (a as usize, b as usize);
        let r = [x[a] - x[b], y[a] - y[b], z[a] - z[b]];
        let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        let r_min = radius[a].min(radius[b]);
        if d == 0.0 {
            return Err(SceneError {
                file: None,
                line: None,
                field: format!("particle[{b}].position"),
                message: format!("particle[{b}] has the same centre as particle[{a}]; move one of them"),
            });
        }
        let overlap = radius[a] + radius[b] - d;
        if overlap > MAX_INITIAL_OVERLAP * r_min {
            return Err(SceneError {
                file: None,
                line: None,
                field: format!("particle[{b}].position"),
                message: format!(
                    "particle[{b}] overlaps particle[{a}] by {:.3} % of the smaller radius (at most {} % allowed): \
                     centres {d:e} m apart, radii {:e} and {:e} m; move them apart",
                    100.0 * overlap / r_min,
                    100.0 * MAX_INITIAL_OVERLAP,
                    radius[a],
                    radius[b]
                ),
            });
        }
    }
    for (w, wall) in scene.walls.iter().enumerate() {
        let shape = super::walls::shape(&wall.kind);
        for (k, p) in scene.particles.iter().enumerate() {
            use granula_kernels::walls::WallShape;
            let Some(sp) = shape.surface(p.position) else { continue };
            let overlap = sp.overlap(p.radius);
            if overlap > MAX_INITIAL_OVERLAP * p.radius {
                return Err(SceneError {
                    file: None,
                    line: None,
                    field: format!("particle[{k}].position"),
                    message: format!(
                        "particle[{k}] overlaps wall[{w}] \"{}\" by {:.3} % of its radius (at most {} % allowed){}",
                        wall.name,
                        100.0 * overlap / p.radius,
                        100.0 * MAX_INITIAL_OVERLAP,
                        if sp.distance <= 0.0 { "; its centre is on the wrong side of the wall" } else { "" }
                    ),
                });
            }
        }
    }
    Ok(())
}
