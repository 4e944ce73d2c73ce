//! Walls of a scene as kernel shapes, and the names of their reported parts.

use granula_kernels::walls::{Cylinder, Plane, Rod, Sphere, Wall};

use crate::scene::{CustomShape, WallKind, WallSpec};

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

/// The kernel shape of a validated wall (directions normalised).
pub fn shape(kind: &WallKind) -> Wall {
    match *kind {
        WallKind::Custom(CustomShape(ref shape)) => Wall::Custom(std::sync::Arc::clone(shape)),
        WallKind::Plane { point, normal } => Wall::Plane(Plane { point, normal: unit(normal) }),
        WallKind::Cylinder { point, axis, radius, inside, length } => {
            Wall::Cylinder(Cylinder { point, axis: unit(axis), radius, inside, length })
        }
        WallKind::Sphere { centre, radius, inside } => Wall::Sphere(Sphere { centre, radius, inside }),
        WallKind::Rod { tip, axis, radius, length } => Wall::Rod(Rod { tip, axis: unit(axis), radius, length }),
    }
}

/// Names of the parts whose forces are reported, in part order: `NAME` for single-part
/// walls, `NAME.head` and `NAME.shaft` for a rod.
pub fn part_names(wall: &WallSpec) -> Vec<String> {
    match wall.kind {
        WallKind::Rod { .. } => vec![format!("{}.head", wall.name), format!("{}.shaft", wall.name)],
        WallKind::Custom(CustomShape(ref shape)) if shape.parts() > 1 => (0..shape.parts()).map(|k| format!("{}.{k}", wall.name)).collect(),
        _ => vec![wall.name.clone()],
    }
}
