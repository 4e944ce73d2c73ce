//! Cylinder wall: inner (a container) or outer surface, infinite or finite (open ends).

use super::{SurfacePoint, WallShape};
use crate::vec3::{any_perpendicular, dot, norm, scale, sub, Vec3};

/// Lateral surface of the cylinder of radius `radius` around the line through `point` along
/// the unit `axis`. With `inside`, spheres live inside (distance `r − ρ`); otherwise outside
/// (distance `ρ − r`), `ρ` being the distance of the centre from the axis. A finite cylinder
/// covers `0 ≤ (x − point)·axis ≤ length`; its ends are open (no caps, no rim edges).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// A point on the axis (the start of a finite cylinder), m.
    pub point: Vec3,
    /// Unit axis direction.
    pub axis: Vec3,
    /// Radius, m.
    pub radius: f64,
    /// Spheres inside (true) or outside (false).
    pub inside: bool,
    /// Length along the axis from `point`, m; `f64::INFINITY` for an infinite cylinder.
    pub length: f64,
}

impl WallShape for Cylinder {
    #[inline]
    fn surface(&self, x: Vec3) -> Option<SurfacePoint> {
        let rel = sub(x, self.point);
        let along = dot(rel, self.axis);
        if !(0.0..=self.length).contains(&along) && self.length.is_finite() {
            return None;
        }
        let radial = sub(rel, scale(self.axis, along));
        let rho = norm(radial);
        // On the axis the radial direction is undefined; any perpendicular one is exact.
        let out = if rho > 0.0 { scale(radial, 1.0 / rho) } else { any_perpendicular(self.axis) };
        Some(if self.inside {
            SurfacePoint { distance: self.radius - rho, normal: scale(out, -1.0), part: 0 }
        } else {
            SurfacePoint { distance: rho - self.radius, normal: out, part: 0 }
        })
    }
}
