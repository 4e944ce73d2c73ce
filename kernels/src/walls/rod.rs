//! The rod of the benchmark: a cylinder of radius `r` ending in a hemisphere of radius `r`.

use super::{SurfacePoint, WallShape};
use crate::vec3::{any_perpendicular, dot, norm, scale, sub, Vec3};

/// Part index of the hemispherical head in [`SurfacePoint::part`].
pub const ROD_HEAD: u8 = 0;
/// Part index of the cylindrical shaft in [`SurfacePoint::part`].
pub const ROD_SHAFT: u8 = 1;

/// A rod with its tip at `tip`, its unit `axis` pointing from the tip into the rod, radius
/// `radius` and total length `length ≥ radius` from the tip. The head is the hemisphere of
/// radius `r` centred at `c = tip + r·axis`; the shaft is the cylinder from `c` to
/// `tip + length·axis`, whose far end is open. Spheres live outside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rod {
    /// Tip of the head, m.
    pub tip: Vec3,
    /// Unit axis from the tip into the rod.
    pub axis: Vec3,
    /// Radius of head and shaft, m.
    pub radius: f64,
    /// Total length from the tip, m.
    pub length: f64,
}

impl Rod {
    /// Centre of the hemispherical head, `tip + r·axis`.
    #[inline]
    pub fn head_centre(&self) -> Vec3 {
        [
            self.tip[0] + self.radius * self.axis[0],
            self.tip[1] + self.radius * self.axis[1],
            self.tip[2] + self.radius * self.axis[2],
        ]
    }
}

impl WallShape for Rod {
    #[inline]
    fn surface(&self, x: Vec3) -> Option<SurfacePoint> {
        let rel = sub(x, self.head_centre());
        let along = dot(rel, self.axis);
        if along <= 0.0 {
            // Head: distance from the head centre.
            let d = norm(rel);
            let out = if d > 0.0 { scale(rel, 1.0 / d) } else { scale(self.axis, -1.0) };
            return Some(SurfacePoint { distance: d - self.radius, normal: out, part: ROD_HEAD });
        }
        if along > self.length - self.radius {
            return None;
        }
        let radial = sub(rel, scale(self.axis, along));
        let rho = norm(radial);
        let out = if rho > 0.0 { scale(radial, 1.0 / rho) } else { any_perpendicular(self.axis) };
        Some(SurfacePoint { distance: rho - self.radius, normal: out, part: ROD_SHAFT })
    }

    fn parts(&self) -> usize {
        2
    }
}
