//! Analytic wall shapes: one file per kind. Each maps a sphere centre to the closest point of
//! the wall's surface, as a signed distance and the unit normal from the surface towards the
//! centre. The contact law then treats the wall as a sphere of infinite radius and mass with
//! the wall's own material (docs/model.md, "Walls").

mod cylinder;
mod plane;
mod rod;
mod sphere;

pub use cylinder::Cylinder;
pub use plane::Plane;
pub use rod::{Rod, ROD_HEAD, ROD_SHAFT};
pub use sphere::Sphere;

use crate::vec3::Vec3;

/// The closest surface point of a wall to a sphere centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Signed distance from the surface to the centre, m: positive on the side where spheres
    /// belong, negative once a centre has passed through the surface.
    pub distance: f64,
    /// Unit normal from the surface towards the centre (the contact normal `n`).
    pub normal: Vec3,
    /// Which part of the wall is touched (0 for single-part walls; see [`Rod`]).
    pub part: u8,
}

impl SurfacePoint {
    /// Overlap `δ = R − distance` of a sphere of radius `radius`; a contact exists while `δ > 0`.
    #[inline]
    pub fn overlap(&self, radius: f64) -> f64 {
        radius - self.distance
    }
}

/// A wall shape: the surface point closest to `x`, or `None` where the shape has no surface
/// facing `x` (beyond the open end of a finite cylinder or rod). The distance must change by
/// at most `|x − x'|` between two centres `x`, `x'` where spheres can be (it is the distance
/// to the surface): the world's skin list leaves a sphere out of a wall's candidates until it
/// has moved the skin (`granula::world::WALL_REBUILD_FRACTION`).
pub trait WallShape {
    /// Closest surface point to the sphere centre `x`.
    fn surface(&self, x: Vec3) -> Option<SurfacePoint>;
    /// Number of parts whose forces are reported separately.
    fn parts(&self) -> usize {
        1
    }
}

/// Every wall kind: the built-in shapes, and a user's shape through [`WallShape`].
#[derive(Clone, Debug)]
pub enum Wall {
    /// Infinite plane.
    Plane(Plane),
    /// Cylinder, inner or outer surface, finite or infinite.
    Cylinder(Cylinder),
    /// Sphere, inner or outer surface.
    Sphere(Sphere),
    /// Cylinder ending in a hemisphere of the same radius (head and shaft reported apart).
    Rod(Rod),
    /// A user's shape: the neighbour search and the wall stage ask it for the closest surface
    /// point like any other wall. It must return a unit normal and a distance that changes by
    /// at most the displacement of the centre where spheres can be (1-Lipschitz, as the
    /// distance to any fixed surface is): the skin list relies on it to leave a sphere out
    /// until it has moved the skin.
    Custom(std::sync::Arc<dyn WallShape + Send + Sync>),
}

impl core::fmt::Debug for dyn WallShape + Send + Sync {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "custom wall shape ({} parts)", self.parts())
    }
}

impl PartialEq for Wall {
    /// Built-in shapes by value, custom ones by identity (the same shared shape).
    fn eq(&self, other: &Wall) -> bool {
        match (self, other) {
            (Wall::Plane(a), Wall::Plane(b)) => a == b,
            (Wall::Cylinder(a), Wall::Cylinder(b)) => a == b,
            (Wall::Sphere(a), Wall::Sphere(b)) => a == b,
            (Wall::Rod(a), Wall::Rod(b)) => a == b,
            (Wall::Custom(a), Wall::Custom(b)) => std::sync::Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

impl WallShape for Wall {
    #[inline]
    fn surface(&self, x: Vec3) -> Option<SurfacePoint> {
        match self {
            Wall::Plane(w) => w.surface(x),
            Wall::Cylinder(w) => w.surface(x),
            Wall::Sphere(w) => w.surface(x),
            Wall::Rod(w) => w.surface(x),
            Wall::Custom(w) => w.surface(x),
        }
    }

    fn parts(&self) -> usize {
        match self {
            Wall::Plane(w) => w.parts(),
            Wall::Cylinder(w) => w.parts(),
            Wall::Sphere(w) => w.parts(),
            Wall::Rod(w) => w.parts(),
            Wall::Custom(w) => w.parts(),
        }
    }
}
