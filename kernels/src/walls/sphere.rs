//! Spherical wall: inner (a spherical container) or outer surface.

use super::{SurfacePoint, WallShape};
use crate::vec3::{norm, scale, sub, Vec3};

/// The sphere of radius `radius` about `centre`; with `inside` spheres live inside
/// (distance `r − |x − c|`), otherwise outside (distance `|x − c| − r`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre, m.
    pub centre: Vec3,
    /// Radius, m.
    pub radius: f64,
    /// Spheres inside (true) or outside (false).
    pub inside: bool,
}

impl WallShape for Sphere {
    #[inline]
    fn surface(&self, x: Vec3) -> Option<SurfacePoint> {
        let rel = sub(x, self.centre);
        let d = norm(rel);
        // At the centre every direction is a normal; pick one deterministically.
        let out = if d > 0.0 { scale(rel, 1.0 / d) } else { [0.0, 0.0, 1.0] };
        Some(if self.inside {
            SurfacePoint { distance: self.radius - d, normal: scale(out, -1.0), part: 0 }
        } else {
            SurfacePoint { distance: d - self.radius, normal: out, part: 0 }
        })
    }
}
