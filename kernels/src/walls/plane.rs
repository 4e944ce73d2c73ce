//! Infinite plane wall.

use super::{SurfacePoint, WallShape};
use crate::vec3::{dot, sub, Vec3};

/// The plane through `point` with unit normal `normal`; spheres live on the side `normal`
/// points to. Distance `(x − p)·n̂`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// A point of the plane, m.
    pub point: Vec3,
    /// Unit normal towards the spheres' side.
    pub normal: Vec3,
}

impl WallShape for Plane {
    #[inline]
    fn surface(&self, x: Vec3) -> Option<SurfacePoint> {
        Some(SurfacePoint { distance: dot(sub(x, self.point), self.normal), normal: self.normal, part: 0 })
    }
}
