//! Output files: `walls.csv`, `energy.csv`, `state*.csv` and `summary.json`.
//!
//! Rows are written whole through buffered writers; state files are written to a temporary
//! file, synced and renamed, as VTK snapshots are (`crate::vtk`); `summary.json` is written last, to a
//! temporary file that is then renamed, so a directory holding a `summary.json` is always
//! from a finished run (or from an interrupted one, and then it says so: `crate::job`).
//!
//! A CSV file keeps its length and FNV-1a hash as it grows, so that a checkpoint can record
//! what the outputs held at its step ([`OutputRecord`]) and a resumed run can check them,
//! cut them back to that point and append ([`restore`], [`Csv::append`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use granula_kernels::vec3::{dot, norm, scale, sub, Vec3};

use crate::world::{Energy, World};

/// An output file that could not be written.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {source}", path.display())]
pub struct OutputError {
    /// The file.
    pub path: PathBuf,
    /// The cause.
    #[source]
    pub source: std::io::Error,
}

/// Attaches the path to an I/O result.
pub trait AtPath<T> {
    /// The error, with the file it concerns.
    fn at(self, path: &Path) -> Result<T, OutputError>;
}

impl<T> AtPath<T> for std::io::Result<T> {
    fn at(self, path: &Path) -> Result<T, OutputError> {
        self.map_err(|source| OutputError { path: path.to_path_buf(), source })
    }
}

/// A CSV file being written.
pub struct Csv {
    path: PathBuf,
    w: BufWriter<File>,
    length: u64,
    hash: u64,
}

impl Csv {
    /// Creates the file and writes its header.
    pub fn create(path: PathBuf, header: &str) -> Result<Csv, OutputError> {
        let f = File::create(&path).at(&path)?;
        let mut csv = Csv { path, w: BufWriter::new(f), length: 0, hash: crate::checkpoint::FNV_START };
        csv.write(format!("{header}\n").as_bytes())?;
        Ok(csv)
    }

    /// Continues the file `record` describes in `dir`, which [`restore`] has cut back to
    /// the recorded length: rows are appended after it.
    pub fn append(dir: &Path, record: &OutputRecord) -> Result<Csv, OutputError> {
        let path = dir.join(&record.name);
        let f = std::fs::OpenOptions::new().append(true).open(&path).at(&path)?;
        Ok(Csv { path, w: BufWriter::new(f), length: record.length, hash: record.hash })
    }

    fn write(&mut self, bytes: &[u8]) -> Result<(), OutputError> {
        self.length += bytes.len() as u64;
        self.hash = crate::checkpoint::fnv1a_continue(self.hash, bytes);
        self.w.write_all(bytes).at(&self.path)
    }

    /// Flushes the rows so far to the operating system and describes the file as it now is.
    pub fn record(&mut self) -> Result<OutputRecord, OutputError> {
        self.w.flush().at(&self.path)?;
        let name = self.path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        Ok(OutputRecord { name, length: self.length, hash: self.hash })
    }

    /// Writes one row of numbers (shortest round-trip representation).
    pub fn row(&mut self, values: &[f64]) -> Result<(), OutputError> {
        let mut line = String::with_capacity(24 * values.len());
        for (k, v) in values.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            line.push_str(&format!("{v:?}"));
        }
        line.push('\n');
        self.write(line.as_bytes())
    }

    /// Flushes the file to the operating system.
    pub fn finish(mut self) -> Result<(), OutputError> {
        self.w.flush().at(&self.path)
    }
}

/// An output file as it was at a checkpoint: its name in the output directory, its length
/// then, and the FNV-1a hash of those bytes.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputRecord {
    /// File name in the output directory.
    pub name: String,
    /// Bytes it held.
    pub length: u64,
    /// FNV-1a of those bytes.
    pub hash: u64,
}

impl OutputRecord {
    /// The record of the finished file `name` in `dir`, as it is on disk.
    pub fn of_file(dir: &Path, name: &str) -> Result<OutputRecord, OutputError> {
        let path = dir.join(name);
        let bytes = std::fs::read(&path).at(&path)?;
        Ok(OutputRecord { name: name.to_string(), length: bytes.len() as u64, hash: crate::checkpoint::fnv1a(&bytes) })
    }
}

/// Why the outputs of a checkpoint could not be restored.
#[derive(Debug, thiserror::Error)]
pub enum RestoreError {
    /// A file could not be read or written.
    #[error(transparent)]
    Io(#[from] OutputError),
    /// A file no longer holds what it held at the checkpoint.
    #[error("{}: {problem}; the outputs of the interrupted run were changed since its checkpoint: resume from a checkpoint in the directory holding its original outputs", path.display())]
    Changed {
        /// The file.
        path: PathBuf,
        /// What differs.
        problem: String,
    },
}

/// Brings every file of `records` in `to` to what it held at the checkpoint, from the files
/// in `from` (the directory the checkpoint was written in): checks that each still begins
/// with the recorded bytes, then cuts it back to them (rows written after the checkpoint go)
/// or, for another directory, copies them there.
pub fn restore(records: &[OutputRecord], from: &Path, to: &Path) -> Result<(), RestoreError> {
    std::fs::create_dir_all(to).at(to)?;
    let same = std::fs::canonicalize(from).ok().is_some_and(|f| std::fs::canonicalize(to).ok() == Some(f));
    for r in records {
        let source = from.join(&r.name);
        let bytes = std::fs::read(&source).at(&source)?;
        let changed = |problem: String| RestoreError::Changed { path: source.clone(), problem };
        let prefix = usize::try_from(r.length).ok().and_then(|n| bytes.get(..n)).ok_or_else(|| changed(format!("{} bytes, the checkpoint recorded {}", bytes.len(), r.length)))?;
        if crate::checkpoint::fnv1a(prefix) != r.hash {
            return Err(changed(format!("its first {} bytes differ from those at the checkpoint (hash)", r.length)));
        }
        let target = to.join(&r.name);
        if same {
            if bytes.len() as u64 != r.length {
                let f = std::fs::OpenOptions::new().write(true).open(&target).at(&target)?;
                f.set_len(r.length).at(&target)?;
                f.sync_all().at(&target)?;
            }
        } else {
            std::fs::write(&target, prefix).at(&target)?;
        }
    }
    Ok(())
}

/// Removes `summary.json` from `out`, if there: a summary from an earlier run must not make
/// the directory look complete while a new run writes into it.
pub fn remove_summary(out: &Path) -> Result<(), OutputError> {
    let path = out.join("summary.json");
    match std::fs::remove_file(&path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(e).at(&path),
        _ => Ok(()),
    }
}

/// Header of `walls.csv`: `t`, then `PART.fx,PART.fy,PART.fz` per wall part.
pub fn walls_header(parts: &[String]) -> String {
    let mut h = String::from("t");
    for p in parts {
        h.push_str(&format!(",{p}.fx,{p}.fy,{p}.fz"));
    }
    h
}

/// Header of `energy.csv`.
pub const ENERGY_HEADER: &str =
    "t,kinetic_translational,kinetic_rotational,elastic,gravity_work,dissipated_damping,dissipated_friction";

/// One `energy.csv` row.
pub fn energy_row(t: f64, e: &Energy) -> [f64; 7] {
    [t, e.kinetic_translational, e.kinetic_rotational, e.elastic, e.gravity_work, e.dissipated_damping, e.dissipated_friction]
}

/// Writes the particle state by stable id: `id,x,y,z,vx,vy,vz,wx,wy,wz,radius`.
pub fn write_state(path: &Path, world: &World) -> Result<(), OutputError> {
    write_particles(path, &world.particles)
}

/// Writes a CSV file `header` then `rows` to `NAME.tmp`, syncs it and renames it to `path`,
/// so that a crash never leaves a file that looks complete.
fn write_csv_atomic(path: &Path, header: &str, rows: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>) -> Result<(), OutputError> {
    crate::atomic::write_atomic(path, |w| {
        writeln!(w, "{header}")?;
        rows(w)
    })
    .map_err(atomic_error)
}

/// An atomic write's failure as an [`OutputError`] naming the file that failed: the
/// temporary file, or `path` for the rename.
fn atomic_error(e: crate::atomic::AtomicWriteError) -> OutputError {
    OutputError { path: e.file().to_path_buf(), source: e.source }
}

/// [`write_state`] for particle columns; written to `NAME.tmp`, synced and renamed, so that
/// a crash never leaves a state file that looks complete.
pub fn write_particles(path: &Path, p: &granula_kernels::particles::Particles) -> Result<(), OutputError> {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_unstable_by_key(|&k| p.id[k]);
    write_csv_atomic(path, "id,x,y,z,vx,vy,vz,wx,wy,wz,radius", |w| {
        for k in order {
            writeln!(
                w,
                "{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
                p.id[k], p.x[k], p.y[k], p.z[k], p.vx[k], p.vy[k], p.vz[k], p.wx[k], p.wy[k], p.wz[k], p.radius[k]
            )?;
        }
        Ok(())
    })
}

/// A contact force `f` split along the unit normal `n`: `(F·n, |F − (F·n) n|)`.
fn normal_and_tangential(f: Vec3, n: Vec3) -> (f64, f64) {
    let normal = dot(f, n);
    (normal, norm(sub(f, scale(n, normal))))
}

/// Header of the contact files (`output.contacts_every`).
pub const CONTACTS_HEADER: &str = "id_i,id_j,overlap_m,normal_force_N,tangential_force_N,fx_N,fy_N,fz_N";

/// Writes the particle–particle contacts of the world's last force evaluation to `path`
/// ([`CONTACTS_HEADER`]), one row per contact with `id_i < id_j` (stable ids), sorted by
/// them: the overlap `δ = R_i + R_j − |x_i − x_j|` at the current positions (those the forces
/// were computed at), the force `F` on `id_i` (on `id_j` it is `−F`), its normal part `F·n`
/// (`n` from `id_j` to `id_i`; positive pushes the balls apart) and the length of its
/// tangential part `|F − (F·n) n|`. Written to `NAME.tmp`, synced and renamed, like
/// [`write_particles`]; the wall contacts are [`write_wall_contacts`]'s.
pub fn write_contacts(path: &Path, world: &World) -> Result<(), OutputError> {
    let p = &world.particles;
    let (first, second, forces) = world.pair_contacts();
    // (id_i, id_j, overlap, F·n, |F_t|, F)
    let mut rows: Vec<(u32, u32, f64, f64, f64, [f64; 3])> = Vec::new();
    for (k, (&a, &b)) in first.iter().zip(second).enumerate() {
        if !forces.in_contact[k] {
            continue;
        }
        let (a, b) = (a as usize, b as usize);
        let f = [forces.fx[k], forces.fy[k], forces.fz[k]];
        // The row's first particle is the one with the smaller id; the force is on it.
        let (i, j, f) = if p.id[a] < p.id[b] { (a, b, f) } else { (b, a, f.map(|c| -c)) };
        let r = sub(p.position(i), p.position(j));
        let d = norm(r);
        let (normal, tangential) = normal_and_tangential(f, r.map(|c| c / d));
        rows.push((p.id[i], p.id[j], (p.radius[i] + p.radius[j]) - d, normal, tangential, f));
    }
    rows.sort_unstable_by_key(|&(i, j, ..)| (i, j));
    write_csv_atomic(path, CONTACTS_HEADER, |w| {
        for (i, j, overlap, normal, tangential, [fx, fy, fz]) in rows {
            writeln!(w, "{i},{j},{overlap:?},{normal:?},{tangential:?},{fx:?},{fy:?},{fz:?}")?;
        }
        Ok(())
    })
}

/// Header of the wall contact files (`output.contacts_every` in a scene with walls).
pub const WALL_CONTACTS_HEADER: &str = "id,part,overlap_m,normal_force_N,tangential_force_N,fx_N,fy_N,fz_N";

/// Writes the particle–wall contacts of the world's last force evaluation to `path`
/// ([`WALL_CONTACTS_HEADER`]; [`crate::world::World::wall_contacts`]), one row per contact,
/// sorted by particle id and part: the particle's stable id, the wall part's name (`parts`,
/// in the order of [`crate::scene::walls::part_names`]), the overlap, the force `F` of the wall on
/// the particle, its normal part `F·n` (`n` from the wall towards the particle; positive
/// pushes it off) and the length of its tangential part. Written like [`write_particles`].
pub fn write_wall_contacts(path: &Path, world: &World, parts: &[String]) -> Result<(), OutputError> {
    let id = &world.particles.id;
    let mut rows: Vec<(u32, usize, f64, f64, f64, [f64; 3])> = world
        .wall_contacts()
        .map(|c| {
            let (normal, tangential) = normal_and_tangential(c.force, c.normal);
            (id[c.slot], c.part, c.overlap, normal, tangential, c.force)
        })
        .collect();
    rows.sort_unstable_by_key(|&(i, part, ..)| (i, part));
    write_csv_atomic(path, WALL_CONTACTS_HEADER, |w| {
        for (i, part, overlap, normal, tangential, [fx, fy, fz]) in rows {
            let name = &parts[part];
            writeln!(w, "{i},{name},{overlap:?},{normal:?},{tangential:?},{fx:?},{fy:?},{fz:?}")?;
        }
        Ok(())
    })
}

/// Writes `value` as pretty JSON to `path` through a temporary file and a rename.
pub fn write_json_atomic(path: &Path, value: &serde_json::Value) -> Result<(), OutputError> {
    crate::atomic::write_atomic(path, |f| {
        let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
        f.write_all(text.as_bytes())?;
        f.write_all(b"\n")
    })
    .map_err(atomic_error)
}
