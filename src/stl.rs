//! Triangle meshes of the benchmark rod for codes that need the impactor as a mesh (LIGGGHTS,
//! `benches/peers/liggghts/`), written as ASCII STL.
//!
//! The rod is the one of [`crate::scene::WallKind::Rod`]: tip `t`, unit axis `a` from the tip
//! into the rod, radius `r`, total length `L` from the tip. The head is the hemisphere of
//! radius `r` about `c = t + r a`, the shaft the cylinder from `c` to `t + L a`.
//!
//! The head is triangulated in rings of constant polar angle `θ` (measured at `c` from `−a`,
//! so the tip is `θ = 0` and the rim `θ = π/2`): ring `k` sits at `θ_k = k (π/2)/K` and holds
//! `n_k = max(6, round(2π r sin θ_k / h))` points, every other ring turned by half a step,
//! and the strips between rings are closed by advancing along both rings at once. With the
//! ring spacing `r π/(2K) ≈ h √3/2` the triangles are nearly equilateral with edges of about
//! the cell size `h` (0.2 mm in the paper). Every vertex is computed as `c + r (unit vector)`,
//! so it lies on the sphere to rounding; the rim ring (`θ = π/2`, `cos θ = 0` exactly) is the
//! shaft's first ring, vertex for vertex, so head and shaft together are closed except at
//! the shaft's far end (open, as in granula). The shaft is a prism of the rim's `n_K` points,
//! in rings `shaft_cell` apart along the axis, each quad split into two triangles. All
//! triangles face outwards.

use std::io::Write;
use std::path::{Path, PathBuf};

use granula_kernels::vec3::{add, cross, dot, norm, scale, sub, Vec3};

/// A failure to build or write a mesh.
#[derive(Debug, thiserror::Error)]
pub enum StlError {
    /// The rod or the cell sizes are not usable.
    #[error("rod mesh: {0}")]
    Geometry(String),
    /// Writing failed.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause (shown in the message, not chained, so it is printed once).
        cause: std::io::Error,
    },
}

/// One triangle, three vertices, m.
pub type Triangle = [Vec3; 3];

/// The rod to mesh (SI units); `axis` need not be a unit vector.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RodGeometry {
    /// Tip of the head, m.
    pub tip: Vec3,
    /// From the tip into the rod.
    pub axis: Vec3,
    /// Radius of head and shaft, m.
    pub radius: f64,
    /// Total length from the tip (≥ radius), m.
    pub length: f64,
}

impl RodGeometry {
    /// Unit axis.
    pub fn unit_axis(&self) -> Vec3 {
        scale(self.axis, 1.0 / norm(self.axis))
    }

    /// Centre of the head, `tip + r·axis`.
    pub fn head_centre(&self) -> Vec3 {
        add(self.tip, scale(self.unit_axis(), self.radius))
    }
}

/// The rod as two triangle meshes sharing the rim.
#[derive(Clone, Debug, PartialEq)]
pub struct RodMesh {
    /// The hemispherical head.
    pub head: Vec<Triangle>,
    /// The cylindrical shaft (empty when `length == radius`).
    pub shaft: Vec<Triangle>,
    /// Number of head rings `K` (the pole is ring 0, the rim ring `K`).
    pub head_rings: usize,
    /// Points on the rim.
    pub rim_points: usize,
}

/// An orthonormal pair perpendicular to the unit vector `a`.
fn basis(a: Vec3) -> (Vec3, Vec3) {
    // The coordinate axis least aligned with `a`, made perpendicular.
    let e = if a[0].abs() <= a[1].abs() && a[0].abs() <= a[2].abs() {
        [1.0, 0.0, 0.0]
    } else if a[1].abs() <= a[2].abs() {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let u = sub(e, scale(a, dot(e, a)));
    let u = scale(u, 1.0 / norm(u));
    let v = cross(a, u);
    (u, v)
}

/// Triangulates the strip between two closed rings of points `a` and `b` (angle-ordered,
/// each starting near angle 0): walks along both rings and closes each triangle with the
/// shorter of the two possible new cross edges (the Delaunay choice for a strip). Returns
/// index pairs `(ring, index)` with ring 0 = `a`, 1 = `b`.
fn strip(a: &[Vec3], b: &[Vec3]) -> Vec<[(u8, usize); 3]> {
    let (na, nb) = (a.len(), b.len());
    let mut tris = Vec::with_capacity(na + nb);
    let (mut i, mut j) = (0usize, 0usize);
    while i < na || j < nb {
        let advance_a = if i == na {
            false
        } else if j == nb {
            true
        } else {
            // Advancing on a adds the cross edge (a_{i+1}, b_j); on b, (a_i, b_{j+1}).
            norm(sub(a[(i + 1) % na], b[j % nb])) <= norm(sub(a[i % na], b[(j + 1) % nb]))
        };
        if advance_a {
            tris.push([(0, i % na), (0, (i + 1) % na), (1, j % nb)]);
            i += 1;
        } else {
            tris.push([(0, i % na), (1, (j + 1) % nb), (1, j % nb)]);
            j += 1;
        }
    }
    tris
}

/// Flips `t` if its normal points towards `inside` (a point on the inner side).
fn face_out(t: Triangle, outward: Vec3) -> Triangle {
    let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
    if dot(n, outward) < 0.0 {
        [t[0], t[2], t[1]]
    } else {
        t
    }
}

/// Meshes `rod` with head cells of edge about `head_cell` and shaft rings `shaft_cell` apart
/// (the shaft's circumferential spacing is the rim's, about `head_cell`).
pub fn rod_mesh(rod: &RodGeometry, head_cell: f64, shaft_cell: f64) -> Result<RodMesh, StlError> {
    let bad = |m: String| Err(StlError::Geometry(m));
    let an = norm(rod.axis);
    if !(an.is_finite() && an > 0.0) {
        return bad(format!("axis {:?} has no direction", rod.axis));
    }
    if !(rod.radius.is_finite() && rod.radius > 0.0) {
        return bad(format!("radius {} must be > 0", rod.radius));
    }
    if !(rod.length.is_finite() && rod.length >= rod.radius) {
        return bad(format!("length {} must be ≥ the radius {}", rod.length, rod.radius));
    }
    if !(head_cell.is_finite() && head_cell > 0.0 && head_cell <= rod.radius) {
        return bad(format!("head cell {head_cell} must be in (0, radius]"));
    }
    if !(shaft_cell.is_finite() && shaft_cell > 0.0) {
        return bad(format!("shaft cell {shaft_cell} must be > 0"));
    }
    let r = rod.radius;
    let a = rod.unit_axis();
    let (u, v) = basis(a);
    let c = rod.head_centre();
    let quarter = std::f64::consts::FRAC_PI_2;
    let turn = 2.0 * std::f64::consts::PI;
    // Rings about h √3/2 apart along the meridian: equilateral triangles of edge h.
    let rings = ((quarter * r) / (head_cell * 3f64.sqrt() / 2.0)).ceil().max(1.0) as usize;
    if rings > 1_000_000 {
        return bad(format!("head cell {head_cell} gives {rings} rings; too fine"));
    }
    let point = |sin_t: f64, cos_t: f64, phi: f64| -> Vec3 {
        // Unit direction from the centre, then c + r·dir: on the sphere to rounding.
        let (s, co) = phi.sin_cos();
        let dir = add(add(scale(u, sin_t * co), scale(v, sin_t * s)), scale(a, -cos_t));
        add(c, scale(dir, r))
    };
    // Ring k: (count, offset in steps, points).
    let mut ring_pts: Vec<(usize, f64, Vec<Vec3>)> = Vec::with_capacity(rings + 1);
    ring_pts.push((1, 0.0, vec![rod.tip]));
    for k in 1..=rings {
        let (sin_t, cos_t) = if k == rings { (1.0, 0.0) } else { (k as f64 * quarter / rings as f64).sin_cos() };
        let n = ((turn * r * sin_t / head_cell).round() as usize).max(6);
        let off = if k % 2 == 1 { 0.5 } else { 0.0 };
        let pts = (0..n).map(|j| point(sin_t, cos_t, turn * (j as f64 + off) / n as f64)).collect();
        ring_pts.push((n, off, pts));
    }
    let mut head = Vec::new();
    // Pole fan.
    {
        let (n1, _, ref p1) = ring_pts[1];
        for j in 0..n1 {
            let t = [rod.tip, p1[j], p1[(j + 1) % n1]];
            head.push(face_out(t, scale(a, -1.0)));
        }
    }
    for k in 1..rings {
        let (_, _, ref pa) = ring_pts[k];
        let (_, _, ref pb) = ring_pts[k + 1];
        for t in strip(pa, pb) {
            let pick = |(ring, idx): (u8, usize)| if ring == 0 { pa[idx] } else { pb[idx] };
            let tri = [pick(t[0]), pick(t[1]), pick(t[2])];
            let centroid = scale(add(add(tri[0], tri[1]), tri[2]), 1.0 / 3.0);
            head.push(face_out(tri, sub(centroid, c)));
        }
    }
    // Shaft: the rim ring translated along the axis.
    let (n_rim, _, ref rim) = ring_pts[rings];
    let shaft_len = rod.length - r;
    let mut shaft = Vec::new();
    if shaft_len > 0.0 {
        let segments = (shaft_len / shaft_cell).ceil().max(1.0) as usize;
        let mut prev: Vec<Vec3> = rim.clone();
        for s in 1..=segments {
            let along = if s == segments { shaft_len } else { shaft_len * s as f64 / segments as f64 };
            let next: Vec<Vec3> = rim.iter().map(|&p| add(p, scale(a, along))).collect();
            for j in 0..n_rim {
                let j1 = (j + 1) % n_rim;
                let out = sub(prev[j], add(c, scale(a, dot(sub(prev[j], c), a))));
                shaft.push(face_out([prev[j], prev[j1], next[j1]], out));
                shaft.push(face_out([prev[j], next[j1], next[j]], out));
            }
            prev = next;
        }
    }
    Ok(RodMesh { head, shaft, head_rings: rings, rim_points: n_rim })
}

/// Writes `path` atomically: into `path.tmp`, flushed and fsynced, then renamed over `path`.
pub fn write_atomic(path: &Path, body: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<(), StlError> {
    crate::atomic::write_atomic(path, |w| body(w)).map_err(|e| StlError::Io { path: e.file().to_path_buf(), cause: e.source })
}

/// Writes `triangles` as an ASCII STL solid named `name`, coordinates divided by `unit`
/// (`unit = 1e-3` writes millimetres; read back with LIGGGHTS's `scale 0.001`). Numbers are
/// written in the shortest form that reads back to the same `f64`.
pub fn write_ascii(path: &Path, name: &str, triangles: &[Triangle], unit: f64) -> Result<(), StlError> {
    write_atomic(path, |w| {
        writeln!(w, "solid {name}")?;
        for t in triangles {
            let n = cross(sub(t[1], t[0]), sub(t[2], t[0]));
            let l = norm(n);
            let n = if l > 0.0 { scale(n, 1.0 / l) } else { n };
            writeln!(w, "facet normal {:e} {:e} {:e}", n[0], n[1], n[2])?;
            writeln!(w, "outer loop")?;
            for p in t {
                writeln!(w, "vertex {:e} {:e} {:e}", p[0] / unit, p[1] / unit, p[2] / unit)?;
            }
            writeln!(w, "endloop")?;
            writeln!(w, "endfacet")?;
        }
        writeln!(w, "endsolid {name}")
    })
}

/// Reads the triangles of an ASCII STL file (coordinates multiplied by `unit`).
pub fn read_ascii(path: &Path, unit: f64) -> Result<Vec<Triangle>, StlError> {
    let text = std::fs::read_to_string(path).map_err(|cause| StlError::Io { path: path.to_path_buf(), cause })?;
    let mut out = Vec::new();
    let mut cur: Vec<Vec3> = Vec::with_capacity(3);
    for (k, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        if it.next() != Some("vertex") {
            continue;
        }
        let mut p = [0.0; 3];
        for x in &mut p {
            *x = it
                .next()
                .and_then(|s| s.parse::<f64>().ok())
                .ok_or_else(|| StlError::Geometry(format!("{}:{}: bad vertex line", path.display(), k + 1)))?
                * unit;
        }
        cur.push(p);
        if cur.len() == 3 {
            out.push([cur[0], cur[1], cur[2]]);
            cur.clear();
        }
    }
    if !cur.is_empty() {
        return Err(StlError::Geometry(format!("{}: vertex count is not a multiple of 3", path.display())));
    }
    Ok(out)
}
