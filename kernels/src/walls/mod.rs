//! Analytic wall shapes: one file per kind. Each maps a sphere centre to the closest point of
//! the wall's surface, as a signed distance and the unit normal from the surface towards the
//! centre. The contact law then treats the wall as a sphere of infinite radius and mass with
//! the wall's own material (MODEL.md, "Contact geometry").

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
/// facing `x` (beyond the open end of a finite cylinder or rod).
pub trait WallShape {
    /// Closest surface point to the sphere centre `x`.
    fn surface(&self, x: Vec3) -> Option<SurfacePoint>;
    /// Number of parts whose forces are reported separately.
    fn parts(&self) -> usize {
        1
    }
}

/// Every built-in wall kind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Wall {
    /// Infinite plane.
    Plane(Plane),
    /// Cylinder, inner or outer surface, finite or infinite.
    Cylinder(Cylinder),
    /// Sphere, inner or outer surface.
    Sphere(Sphere),
    /// Cylinder ending in a hemisphere of the same radius (head and shaft reported apart).
    Rod(Rod),
}

impl WallShape for Wall {
    #[inline]
    fn surface(&self, x: Vec3) -> Option<SurfacePoint> {
        match self {
            Wall::Plane(w) => w.surface(x),
            Wall::Cylinder(w) => w.surface(x),
            Wall::Sphere(w) => w.surface(x),
            Wall::Rod(w) => w.surface(x),
        }
    }

    fn parts(&self) -> usize {
        match self {
            Wall::Plane(w) => w.parts(),
            Wall::Cylinder(w) => w.parts(),
            Wall::Sphere(w) => w.parts(),
            Wall::Rod(w) => w.parts(),
        }
    }
}
