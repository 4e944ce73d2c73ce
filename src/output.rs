//! Output files: `walls.csv`, `energy.csv`, `state*.csv` and `summary.json`.
//!
//! Rows are written whole through buffered writers; `summary.json` is written last, to a
//! temporary file that is then renamed, so a directory holding a `summary.json` is always
//! from a finished run.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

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
}

impl Csv {
    /// Creates the file and writes its header.
    pub fn create(path: PathBuf, header: &str) -> Result<Csv, OutputError> {
        let f = File::create(&path).at(&path)?;
        let mut csv = Csv { path, w: BufWriter::new(f) };
        writeln!(csv.w, "{header}").at(&csv.path)?;
        Ok(csv)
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
        self.w.write_all(line.as_bytes()).at(&self.path)
    }

    /// Flushes the file to the operating system.
    pub fn finish(mut self) -> Result<(), OutputError> {
        self.w.flush().at(&self.path)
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

/// [`write_state`] for particle columns.
pub fn write_particles(path: &Path, p: &granula_kernels::particles::Particles) -> Result<(), OutputError> {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_unstable_by_key(|&k| p.id[k]);
    let mut w = BufWriter::new(File::create(path).at(path)?);
    writeln!(w, "id,x,y,z,vx,vy,vz,wx,wy,wz,radius").at(path)?;
    for k in order {
        writeln!(
            w,
            "{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
            p.id[k], p.x[k], p.y[k], p.z[k], p.vx[k], p.vy[k], p.vz[k], p.wx[k], p.wy[k], p.wz[k], p.radius[k]
        )
        .at(path)?;
    }
    w.flush().at(path)
}

/// Writes `value` as pretty JSON to `path` through a temporary file and a rename.
pub fn write_json_atomic(path: &Path, value: &serde_json::Value) -> Result<(), OutputError> {
    let tmp = path.with_extension("json.tmp");
    {
        let mut f = File::create(&tmp).at(&tmp)?;
        let text = serde_json::to_string_pretty(value).map_err(std::io::Error::other).at(&tmp)?;
        f.write_all(text.as_bytes()).at(&tmp)?;
        f.write_all(b"\n").at(&tmp)?;
        f.sync_all().at(&tmp)?;
    }
    std::fs::rename(&tmp, path).at(path)
}
