//! Minimal 3-vector arithmetic on `[f64; 3]`, the plain data type of the kernels.
//!
//! Every operation is written out component by component in a fixed order so that the
//! scalar reference produces the same bits on every build of the same instruction level.

/// A 3-vector in SI units.
pub type Vec3 = [f64; 3];

/// `a + b`
#[inline]
pub fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a − b`
#[inline]
pub fn sub(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `s a`
#[inline]
pub fn scale(a: Vec3, s: f64) -> Vec3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `a · b`
#[inline]
pub fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a × b`
#[inline]
pub fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `|a|²`
#[inline]
pub fn norm2(a: Vec3) -> f64 {
    dot(a, a)
}

/// `|a|` (correctly rounded square root of the squared norm).
#[inline]
pub fn norm(a: Vec3) -> f64 {
    norm2(a).sqrt()
}

/// `−a`
#[inline]
pub fn neg(a: Vec3) -> Vec3 {
    [-a[0], -a[1], -a[2]]
}

/// A unit vector perpendicular to the unit vector `a`, chosen deterministically.
///
/// Used where a normal is geometrically undefined (a sphere centre exactly on a cylinder's
/// axis): any perpendicular direction is then as good as any other.
#[inline]
pub fn any_perpendicular(a: Vec3) -> Vec3 {
    // Cross with the coordinate axis least aligned with `a`: never degenerate.
    let pick = if a[0].abs() <= a[1].abs() && a[0].abs() <= a[2].abs() {
        [1.0, 0.0, 0.0]
    } else if a[1].abs() <= a[2].abs() {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let p = cross(a, pick);
    scale(p, 1.0 / norm(p))
}
