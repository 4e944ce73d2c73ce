//! ParaView files: VTK XML PolyData (`.vtp`) snapshots of the particles, a triangulated
//! surface of the rod, and a `.pvd` collection that lists snapshots with their times.
//!
//! The files are written by hand (no VTK library): version 1.0 XML with `header_type="UInt64"`,
//! little-endian. Particles are vertices (`Verts` cells, one per point, so that ParaView renders
//! them without a glyph filter) carrying the point arrays `velocity` (m/s, 3 components),
//! `speed` (m/s), `radius` (m) and `id` (UInt32, the stable id), in ascending stable-id order so
//! that snapshots taken at different times list the same particle at the same index. Use
//! ParaView's "Point Gaussian" representation with `radius` as the scale array (or a Glyph
//! filter with a sphere scaled by `radius`) to see balls.
//!
//! Every file is written atomically ([`write_atomic`]): `NAME.tmp` in the same directory, flushed
//! and `fsync`ed, then renamed over `NAME`, so a crash never leaves a file that looks complete.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use granula_kernels::particles::Particles;

/// A failure to write a file: the file it concerns, what was being done, and the I/O error.
///
/// Shared by the plots and the pictures (`plot`, `render`), which write their files the same way.
#[derive(Debug, thiserror::Error)]
#[error("{}: {action}: {source}", path.display())]
pub struct FileWriteError {
    /// The file that was to be written.
    pub path: PathBuf,
    /// What failed, e.g. "cannot create the temporary file out/x.vtp.tmp".
    pub action: String,
    /// The underlying error.
    #[source]
    pub source: io::Error,
}

/// Errors of the VTK writers; each names the file and the problem.
#[derive(Debug, thiserror::Error)]
pub enum VtkError {
    /// The file could not be written.
    #[error(transparent)]
    Write(#[from] FileWriteError),
    /// The data or the geometry given is unusable (empty, NaN, mismatched lengths, ...).
    #[error("{}: {problem}", path.display())]
    Invalid {
        /// The file that was to be written.
        path: PathBuf,
        /// What is wrong with the input.
        problem: String,
    },
}

/// How the arrays of a particle snapshot are stored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Encoding {
    /// Human-readable text; every `f64` in its shortest round-trip form (`{:e}`), so values
    /// read back bit for bit. About 20 bytes per value.
    #[default]
    Ascii,
    /// Inline base64 (`format="binary"`): for each array a `UInt64` byte count followed by the
    /// little-endian values, encoded as one base64 stream. Exact; about 11 bytes per `f64`.
    Base64,
}

/// Borrowed particle columns for the writers, in storage-slot order (any order: the writers sort
/// by `id`). All slices must have the same length.
#[derive(Clone, Copy, Debug)]
pub struct ParticleColumns<'a> {
    /// Position x, m.
    pub x: &'a [f64],
    /// Position y, m.
    pub y: &'a [f64],
    /// Position z, m.
    pub z: &'a [f64],
    /// Velocity x, m/s.
    pub vx: &'a [f64],
    /// Velocity y, m/s.
    pub vy: &'a [f64],
    /// Velocity z, m/s.
    pub vz: &'a [f64],
    /// Radius, m.
    pub radius: &'a [f64],
    /// Stable id of each slot (unique).
    pub id: &'a [u32],
}

impl<'a> ParticleColumns<'a> {
    /// The columns of a world's particle storage.
    pub fn from_particles(p: &'a Particles) -> Self {
        ParticleColumns { x: &p.x, y: &p.y, z: &p.z, vx: &p.vx, vy: &p.vy, vz: &p.vz, radius: &p.radius, id: &p.id }
    }

    /// Checks lengths, emptiness, finiteness (and positive radii), unique ids; returns the
    /// slots in ascending stable-id order. The error text names the array and the particle.
    pub fn validate(&self) -> Result<Vec<usize>, String> {
        let n = self.x.len();
        let named: [(&str, &[f64]); 7] = [
            ("x", self.x),
            ("y", self.y),
            ("z", self.z),
            ("vx", self.vx),
            ("vy", self.vy),
            ("vz", self.vz),
            ("radius", self.radius),
        ];
        for (name, col) in named {
            if col.len() != n {
                return Err(format!("column {name} has {} entries but x has {n}", col.len()));
            }
        }
        if self.id.len() != n {
            return Err(format!("column id has {} entries but x has {n}", self.id.len()));
        }
        if n == 0 {
            return Err("no particles".to_string());
        }
        for (name, col) in named {
            if let Some(k) = col.iter().position(|v| !v.is_finite()) {
                return Err(format!("{name} of particle id {} (slot {k}) is {}", self.id[k], col[k]));
            }
        }
        if let Some(k) = (0..n).find(|&k| !speed(self.vx[k], self.vy[k], self.vz[k]).is_finite()) {
            return Err(format!("the speed of particle id {} (slot {k}) overflows", self.id[k]));
        }
        if let Some(k) = self.radius.iter().position(|&r| r <= 0.0) {
            return Err(format!("radius of particle id {} (slot {k}) is {}, not positive", self.id[k], self.radius[k]));
        }
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_unstable_by_key(|&k| self.id[k]);
        if let Some(w) = order.windows(2).find(|w| self.id[w[0]] == self.id[w[1]]) {
            return Err(format!("id {} appears twice (slots {} and {})", self.id[w[0]], w[0], w[1]));
        }
        Ok(order)
    }
}

/// Writes `path` atomically: the bytes go to `NAME.tmp` in the same directory, which is flushed,
/// `fsync`ed and renamed over `path`; the directory is then synced (best effort). On any error the
/// temporary file is removed and `path` is left as it was.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<(), FileWriteError>
where
    F: FnOnce(&mut BufWriter<File>) -> io::Result<()>,
{
    crate::atomic::write_atomic(path, write).map_err(|e| FileWriteError { path: e.path.clone(), action: e.action(), source: e.source })
}

/// Writes a particle snapshot as VTK PolyData to `path` (conventionally `*.vtp`): points at the
/// centres (m), one vertex cell per point, point arrays `velocity` (m/s), `speed` (m/s),
/// `radius` (m) and `id` (UInt32), in ascending stable-id order.
///
/// Errors: mismatched column lengths, no particles, a non-finite value or non-positive radius
/// (the message names the array and the particle id), a repeated id, or an I/O failure.
pub fn write_particles(path: &Path, p: &ParticleColumns<'_>, encoding: Encoding) -> Result<(), VtkError> {
    let order = p.validate().map_err(|problem| VtkError::Invalid { path: path.to_path_buf(), problem })?;
    let n = order.len();
    let format = match encoding {
        Encoding::Ascii => "ascii",
        Encoding::Base64 => "binary",
    };
    let f64_array = |out: &mut BufWriter<File>, name: &str, comps: usize, values: &mut dyn Iterator<Item = f64>| {
        writeln!(
            out,
            r#"        <DataArray type="Float64" Name="{name}" NumberOfComponents="{comps}" format="{format}">"#
        )?;
        match encoding {
            Encoding::Ascii => write_ascii(out, values.map(Ascii::F64), comps)?,
            Encoding::Base64 => write_base64(out, &values.flat_map(f64::to_le_bytes).collect::<Vec<u8>>())?,
        }
        writeln!(out, "        </DataArray>")
    };
    let int_array = |out: &mut BufWriter<File>, ty: &str, name: &str, values: &mut dyn Iterator<Item = u64>| {
        writeln!(out, r#"        <DataArray type="{ty}" Name="{name}" format="{format}">"#)?;
        match (encoding, ty) {
            (Encoding::Ascii, _) => write_ascii(out, values.map(Ascii::Int), 1)?,
            (Encoding::Base64, "UInt32") => {
                write_base64(out, &values.flat_map(|v| (v as u32).to_le_bytes()).collect::<Vec<u8>>())?
            }
            (Encoding::Base64, _) => {
                write_base64(out, &values.flat_map(|v| (v as i64).to_le_bytes()).collect::<Vec<u8>>())?
            }
        }
        writeln!(out, "        </DataArray>")
    };
    write_atomic(path, |out| {
        writeln!(out, r#"<?xml version="1.0"?>"#)?;
        writeln!(out, r#"<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#)?;
        writeln!(out, "  <PolyData>")?;
        writeln!(
            out,
            r#"    <Piece NumberOfPoints="{n}" NumberOfVerts="{n}" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">"#
        )?;
        writeln!(out, r#"      <PointData Scalars="speed" Vectors="velocity">"#)?;
        f64_array(out, "velocity", 3, &mut order.iter().flat_map(|&k| [p.vx[k], p.vy[k], p.vz[k]]))?;
        f64_array(out, "speed", 1, &mut order.iter().map(|&k| speed(p.vx[k], p.vy[k], p.vz[k])))?;
        f64_array(out, "radius", 1, &mut order.iter().map(|&k| p.radius[k]))?;
        int_array(out, "UInt32", "id", &mut order.iter().map(|&k| u64::from(p.id[k])))?;
        writeln!(out, "      </PointData>")?;
        writeln!(out, "      <Points>")?;
        f64_array(out, "Points", 3, &mut order.iter().flat_map(|&k| [p.x[k], p.y[k], p.z[k]]))?;
        writeln!(out, "      </Points>")?;
        writeln!(out, "      <Verts>")?;
        int_array(out, "Int64", "connectivity", &mut (0..n as u64))?;
        int_array(out, "Int64", "offsets", &mut (1..=n as u64))?;
        writeln!(out, "      </Verts>")?;
        writeln!(out, "    </Piece>")?;
        writeln!(out, "  </PolyData>")?;
        writeln!(out, "</VTKFile>")
    })?;
    Ok(())
}

/// [`write_particles`] for a world's particle storage.
pub fn write_particles_of(path: &Path, particles: &Particles, encoding: Encoding) -> Result<(), VtkError> {
    write_particles(path, &ParticleColumns::from_particles(particles), encoding)
}

/// Speed `|v|`, m/s, as written to the `speed` array.
#[inline]
pub fn speed(vx: f64, vy: f64, vz: f64) -> f64 {
    (vx * vx + vy * vy + vz * vz).sqrt()
}

/// A triangle surface: vertices (m) and triangles as vertex indices, counter-clockwise seen
/// from outside (normals point out of the solid).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions, m.
    pub points: Vec<[f64; 3]>,
    /// Triangles, indices into `points`, oriented outward.
    pub triangles: Vec<[u32; 3]>,
}

/// The closed surface of a rod: a hemisphere of radius `radius` (m) whose pole is `tip` (m), a
/// cylinder of the same radius continuing along `axis` (from the tip into the rod; any length)
/// to the total length `length` (m, ≥ `radius`, measured from the tip), and a flat disc closing
/// the far end (the physical rod is open there; the disc makes the surface watertight).
///
/// `facets_around` (3 to 100 000) is the number of vertices on each ring around the axis; the
/// hemisphere has `ceil(facets_around/4)` rings, so facets are roughly square. Every vertex lies
/// on the analytic surface to rounding.
pub fn rod_surface(
    tip: [f64; 3],
    axis: [f64; 3],
    radius: f64,
    length: f64,
    facets_around: usize,
) -> Result<TriMesh, String> {
    if !tip.iter().chain(&axis).all(|v| v.is_finite()) {
        return Err(format!("rod tip {tip:?} or axis {axis:?} is not finite"));
    }
    let norm = speed(axis[0], axis[1], axis[2]);
    if norm == 0.0 || !norm.is_finite() {
        return Err(format!("rod axis {axis:?} has no direction"));
    }
    if !(radius > 0.0 && radius.is_finite()) {
        return Err(format!("rod radius {radius} is not a positive number"));
    }
    if !(length.is_finite() && length >= radius) {
        return Err(format!("rod length {length} is not at least the radius {radius}"));
    }
    if !(3..=100_000).contains(&facets_around) {
        return Err(format!("facets_around = {facets_around} is outside 3..=100000"));
    }
    let a = [axis[0] / norm, axis[1] / norm, axis[2] / norm];
    let (e1, e2) = perpendicular_basis(a);
    let centre = add(tip, scale(a, radius));
    let n = facets_around;
    let rings = n.div_ceil(4);
    let shaft = length - radius;
    let has_shaft = shaft > 1e-12 * radius;
    let around: Vec<(f64, f64)> = (0..n)
        .map(|j| {
            let phi = std::f64::consts::TAU * j as f64 / n as f64;
            (phi.cos(), phi.sin())
        })
        .collect();
    let mut mesh = TriMesh::default();
    mesh.points.push(tip);
    // Ring k (1..=rings) at polar angle θ_k = (π/2) k / rings from the pole.
    for k in 1..=rings {
        let (ct, st) = if k == rings {
            (0.0, 1.0)
        } else {
            let theta = std::f64::consts::FRAC_PI_2 * k as f64 / rings as f64;
            (theta.cos(), theta.sin())
        };
        for &(c, s) in &around {
            let radial = add(scale(e1, c), scale(e2, s));
            mesh.points.push(add(centre, add(scale(a, -radius * ct), scale(radial, radius * st))));
        }
    }
    let mut ring_start: Vec<usize> = (0..rings).map(|k| 1 + k * n).collect();
    if has_shaft {
        let end = add(centre, scale(a, shaft));
        ring_start.push(mesh.points.len());
        for &(c, s) in &around {
            mesh.points.push(add(end, scale(add(scale(e1, c), scale(e2, s)), radius)));
        }
    }
    let cap_centre = add(centre, scale(a, if has_shaft { shaft } else { 0.0 }));
    let cap = mesh.points.len();
    mesh.points.push(cap_centre);
    let idx = |start: usize, j: usize| (start + j % n) as u32;
    // Fan around the pole, then quads between consecutive rings, then the end disc.
    for j in 0..n {
        mesh.triangles.push([0, idx(ring_start[0], j + 1), idx(ring_start[0], j)]);
    }
    for w in ring_start.windows(2) {
        for j in 0..n {
            let (a0, b0, c0, d0) = (idx(w[0], j), idx(w[0], j + 1), idx(w[1], j + 1), idx(w[1], j));
            mesh.triangles.push([a0, b0, c0]);
            mesh.triangles.push([a0, c0, d0]);
        }
    }
    let last = *ring_start.last().unwrap_or(&1);
    for j in 0..n {
        mesh.triangles.push([cap as u32, idx(last, j), idx(last, j + 1)]);
    }
    Ok(mesh)
}

/// Writes the rod of [`rod_surface`] (tip and length in m, `axis` from the tip into the rod) as a
/// triangulated VTK PolyData surface (ASCII) to `path`.
pub fn write_rod(
    path: &Path,
    tip: [f64; 3],
    axis: [f64; 3],
    radius: f64,
    length: f64,
    facets_around: usize,
) -> Result<(), VtkError> {
    let mesh = rod_surface(tip, axis, radius, length, facets_around)
        .map_err(|problem| VtkError::Invalid { path: path.to_path_buf(), problem })?;
    write_mesh(path, &mesh)
}

/// Writes a triangle surface as VTK PolyData (ASCII, `Polys` cells) to `path`.
pub fn write_mesh(path: &Path, mesh: &TriMesh) -> Result<(), VtkError> {
    let invalid = |problem: String| VtkError::Invalid { path: path.to_path_buf(), problem };
    if mesh.points.is_empty() || mesh.triangles.is_empty() {
        return Err(invalid("the surface has no triangles".into()));
    }
    if let Some(k) = mesh.points.iter().position(|p| !p.iter().all(|v| v.is_finite())) {
        return Err(invalid(format!("vertex {k} is not finite: {:?}", mesh.points[k])));
    }
    let np = mesh.points.len();
    if let Some(t) = mesh.triangles.iter().position(|t| t.iter().any(|&i| i as usize >= np)) {
        return Err(invalid(format!("triangle {t} refers to a vertex beyond the {np} vertices")));
    }
    let nt = mesh.triangles.len();
    write_atomic(path, |out| {
        writeln!(out, r#"<?xml version="1.0"?>"#)?;
        writeln!(out, r#"<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#)?;
        writeln!(out, "  <PolyData>")?;
        writeln!(
            out,
            r#"    <Piece NumberOfPoints="{np}" NumberOfVerts="0" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="{nt}">"#
        )?;
        writeln!(out, "      <Points>")?;
        writeln!(out, r#"        <DataArray type="Float64" Name="Points" NumberOfComponents="3" format="ascii">"#)?;
        write_ascii(out, mesh.points.iter().flatten().map(|&v| Ascii::F64(v)), 3)?;
        writeln!(out, "        </DataArray>")?;
        writeln!(out, "      </Points>")?;
        writeln!(out, "      <Polys>")?;
        writeln!(out, r#"        <DataArray type="Int64" Name="connectivity" format="ascii">"#)?;
        write_ascii(out, mesh.triangles.iter().flatten().map(|&i| Ascii::Int(u64::from(i))), 3)?;
        writeln!(out, "        </DataArray>")?;
        writeln!(out, r#"        <DataArray type="Int64" Name="offsets" format="ascii">"#)?;
        write_ascii(out, (1..=nt as u64).map(|i| Ascii::Int(3 * i)), 1)?;
        writeln!(out, "        </DataArray>")?;
        writeln!(out, "      </Polys>")?;
        writeln!(out, "    </Piece>")?;
        writeln!(out, "  </PolyData>")?;
        writeln!(out, "</VTKFile>")
    })?;
    Ok(())
}

/// Writes a ParaView collection (`.pvd`) listing `(time in s, file)` entries; file names are
/// written as given (ParaView resolves relative names against the `.pvd` file's directory).
/// Errors: no entries, a non-finite time, an empty file name, or an I/O failure.
pub fn write_collection(path: &Path, entries: &[(f64, &str)]) -> Result<(), VtkError> {
    let invalid = |problem: String| VtkError::Invalid { path: path.to_path_buf(), problem };
    if entries.is_empty() {
        return Err(invalid("the collection has no entries".into()));
    }
    if let Some((t, f)) = entries.iter().find(|(t, _)| !t.is_finite()) {
        return Err(invalid(format!("the time of {f} is {t}")));
    }
    if let Some(k) = entries.iter().position(|(_, f)| f.is_empty()) {
        return Err(invalid(format!("entry {k} has an empty file name")));
    }
    let mut text = String::new();
    text.push_str("<?xml version=\"1.0\"?>\n");
    text.push_str("<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n");
    for (t, f) in entries {
        let _ = writeln!(text, r#"    <DataSet timestep="{t:e}" group="" part="0" file="{}"/>"#, xml_escape(f));
    }
    text.push_str("  </Collection>\n</VTKFile>\n");
    write_atomic(path, |out| out.write_all(text.as_bytes()))?;
    Ok(())
}

/// Escapes the five XML special characters for use in an attribute value.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

enum Ascii {
    F64(f64),
    Int(u64),
}

/// Writes values separated by spaces, `per_line` to a line, indented.
fn write_ascii(out: &mut impl Write, values: impl Iterator<Item = Ascii>, per_line: usize) -> io::Result<()> {
    let per_line = per_line.max(1) * if per_line == 1 { 8 } else { 2 };
    for (k, v) in values.enumerate() {
        if k % per_line == 0 {
            if k > 0 {
                out.write_all(b"\n")?;
            }
            out.write_all(b"          ")?;
        } else {
            out.write_all(b" ")?;
        }
        match v {
            Ascii::F64(x) => write!(out, "{x:e}")?,
            Ascii::Int(i) => write!(out, "{i}")?,
        }
    }
    out.write_all(b"\n")
}

const BASE64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Writes one inline binary array: base64 of (UInt64 byte count, little-endian) ++ `data`,
/// encoded as a single stream, on one indented line.
fn write_base64(out: &mut impl Write, data: &[u8]) -> io::Result<()> {
    let mut bytes = Vec::with_capacity(8 + data.len());
    bytes.extend_from_slice(&(data.len() as u64).to_le_bytes());
    bytes.extend_from_slice(data);
    out.write_all(b"          ")?;
    out.write_all(&base64_encode(&bytes))?;
    out.write_all(b"\n")
}

/// Standard base64 (RFC 4648 alphabet, `=` padding).
pub fn base64_encode(bytes: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [chunk[0], *chunk.get(1).unwrap_or(&0), *chunk.get(2).unwrap_or(&0)];
        let v = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        let sextet = |shift: u32| BASE64[((v >> shift) & 63) as usize];
        out.push(sextet(18));
        out.push(sextet(12));
        out.push(if chunk.len() > 1 { sextet(6) } else { b'=' });
        out.push(if chunk.len() > 2 { sextet(0) } else { b'=' });
    }
    out
}

fn perpendicular_basis(a: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    // The coordinate axis least aligned with `a`, made perpendicular and normalised.
    let k = (0..3).min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs())).unwrap_or(0);
    let mut h = [0.0; 3];
    h[k] = 1.0;
    let e1 = cross(a, h);
    let e1 = scale(e1, 1.0 / speed(e1[0], e1[1], e1[2]));
    let e2 = cross(a, e1);
    (e1, e2)
}

fn add(p: [f64; 3], q: [f64; 3]) -> [f64; 3] {
    [p[0] + q[0], p[1] + q[1], p[2] + q[2]]
}

fn scale(p: [f64; 3], s: f64) -> [f64; 3] {
    [p[0] * s, p[1] * s, p[2] * s]
}

fn cross(p: [f64; 3], q: [f64; 3]) -> [f64; 3] {
    [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]]
}
