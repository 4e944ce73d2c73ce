//! Checkpoints (issue 9, items 1 and 2, library part): everything the next step of a
//! [`World`] depends on, in a versioned binary file with a checksum, written atomically, and
//! read back into a world that continues bit for bit as the uninterrupted one would.
//!
//! Layout: the magic `GRANULA-CHECKPOINT\0`, the format [`VERSION`] (u32), a fingerprint of
//! the scene (u64: FNV-1a of its `Debug` text, so a checkpoint is refused for another scene),
//! the payload length (u64), the payload, and the FNV-1a 64 checksum of everything before it
//! (u64); little-endian. The payload is the granula version that wrote it (a checkpoint of
//! another version is refused: it may step differently), a job section (a length-prefixed block: empty for a
//! bare world, the scene and the outputs' bookkeeping of a `granula run` or `granula impact`
//! job, see [`crate::job`]) and then the world's state (`world_state::encode`): particle
//! columns in storage (Morton) order, time and step, the contact list with its keys and
//! tangential springs, the wall contacts and their springs, horizons, travels, frame
//! velocities and the steps since the build, the list counters, the energy ledger and
//! tallies. What a world derives from its scene and options
//! (laws, walls, Δt, the kernel variant, the thread team) is rebuilt from them.
//!
//! Reading refuses, with a message naming what is wrong, a file that is not a checkpoint,
//! of another version, of another scene, truncated, or corrupted (checksum); lengths are
//! checked against the bytes present before anything is allocated.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::scene::Scene;
use crate::world::{World, WorldOptions};

mod world_state;

/// Format version; a checkpoint of another version is refused. Version 2 added the job
/// section, version 3 the particles' frame velocities and the steps since the list build
/// (contact horizons measured in a frame per particle), version 4 the list's frame velocity
/// and the displacement measured in it (the skin criterion in the list's frame), version 5 the
/// scene's `output.vtk_every` and `output.contacts_every`.
pub const VERSION: u32 = 5;

const MAGIC: &[u8] = b"GRANULA-CHECKPOINT\0";

/// The granula version a checkpoint is written by and must be read by: another version may
/// compute another trajectory from the same state.
const GRANULA_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Why a checkpoint could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// The file could not be written or read.
    #[error("checkpoint {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// The bytes are not a usable checkpoint.
    #[error("checkpoint {}: {problem}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
}

/// The FNV-1a hash of no bytes (its offset basis).
pub const FNV_START: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a, 64 bits.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    fnv1a_continue(FNV_START, bytes)
}

/// FNV-1a of the bytes hashed into `hash` followed by `bytes` (a hash computed piecewise).
pub fn fnv1a_continue(hash: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(hash, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3))
}

/// The scene's fingerprint: FNV-1a of its `Debug` text.
pub fn scene_fingerprint(scene: &Scene) -> u64 {
    fnv1a(format!("{scene:?}").as_bytes())
}

/// Little-endian writer of the payload.
#[derive(Default)]
pub struct Encoder(pub Vec<u8>);

impl Encoder {
    /// A `u64`.
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// An `f64`, by its bits.
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    /// A column of `f64`.
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.f64(x));
    }
    /// A column of vectors.
    pub fn vec3s(&mut self, v: &[[f64; 3]]) {
        self.u64(v.len() as u64);
        v.iter().flatten().for_each(|&x| self.f64(x));
    }
    /// A column of `u64`.
    pub fn u64s(&mut self, v: &[u64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.u64(x));
    }
    /// A column of `u32`.
    pub fn u32s(&mut self, v: &[u32]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.0.extend_from_slice(&x.to_le_bytes()));
    }
    /// A column of `u16`.
    pub fn u16s(&mut self, v: &[u16]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.0.extend_from_slice(&x.to_le_bytes()));
    }
    /// A block of bytes.
    pub fn bytes(&mut self, v: &[u8]) {
        self.u64(v.len() as u64);
        self.0.extend_from_slice(v);
    }
    /// A UTF-8 string.
    pub fn str(&mut self, v: &str) {
        self.bytes(v.as_bytes());
    }
    /// A flag.
    pub fn bool(&mut self, v: bool) {
        self.u64(u64::from(v));
    }
    /// An optional `f64`.
    pub fn option_f64(&mut self, v: Option<f64>) {
        self.bool(v.is_some());
        self.f64(v.unwrap_or(0.0));
    }
    /// An optional `u64`.
    pub fn option_u64(&mut self, v: Option<u64>) {
        self.bool(v.is_some());
        self.u64(v.unwrap_or(0));
    }
}

/// Reader of the payload; every read checks the bytes left, so a hostile length cannot make
/// it allocate more than the file holds.
pub struct Decoder<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Decoder<'a> {
    /// Reads `bytes` from the start.
    pub fn new(bytes: &'a [u8]) -> Self {
        Decoder { bytes, at: 0 }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        if self.bytes.len() - self.at < n {
            return Err(format!("truncated: {n} bytes needed at offset {}, {} left", self.at, self.bytes.len() - self.at));
        }
        let s = &self.bytes[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }

    /// A `u64`.
    pub fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().map_err(|_| "short read".to_string())?))
    }
    /// An `f64`.
    pub fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// A count of items of at least `size` bytes each, checked against the bytes left (so a
    /// hostile count cannot make a reader allocate more than the file holds).
    pub fn count(&mut self, size: usize) -> Result<usize, String> {
        let n = self.u64()?;
        let left = (self.bytes.len() - self.at) / size;
        if n > left as u64 {
            return Err(format!("a column of {n} entries at offset {}, but only {left} fit in the file", self.at));
        }
        Ok(n as usize)
    }
    /// A column of `f64`.
    pub fn f64s(&mut self) -> Result<Vec<f64>, String> {
        let n = self.count(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    /// A column of vectors.
    pub fn vec3s(&mut self) -> Result<Vec<[f64; 3]>, String> {
        let n = self.count(24)?;
        (0..n).map(|_| Ok([self.f64()?, self.f64()?, self.f64()?])).collect()
    }
    /// A column of `u64`.
    pub fn u64s(&mut self) -> Result<Vec<u64>, String> {
        let n = self.count(8)?;
        (0..n).map(|_| self.u64()).collect()
    }
    /// A column of `u32`.
    pub fn u32s(&mut self) -> Result<Vec<u32>, String> {
        let n = self.count(4)?;
        (0..n).map(|_| Ok(u32::from_le_bytes(self.take(4)?.try_into().map_err(|_| "short read".to_string())?))).collect()
    }
    /// A column of `u16`.
    pub fn u16s(&mut self) -> Result<Vec<u16>, String> {
        let n = self.count(2)?;
        (0..n).map(|_| Ok(u16::from_le_bytes(self.take(2)?.try_into().map_err(|_| "short read".to_string())?))).collect()
    }
    /// A block of bytes.
    pub fn bytes(&mut self) -> Result<&'a [u8], String> {
        let n = self.count(1)?;
        self.take(n)
    }
    /// A UTF-8 string.
    pub fn str(&mut self) -> Result<String, String> {
        let at = self.at;
        String::from_utf8(self.bytes()?.to_vec()).map_err(|_| format!("a string at offset {at} is not UTF-8"))
    }
    /// A flag (0 or 1).
    pub fn bool(&mut self) -> Result<bool, String> {
        match self.u64()? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(format!("a flag of value {v} at offset {}", self.at - 8)),
        }
    }
    /// An optional `f64`.
    pub fn option_f64(&mut self) -> Result<Option<f64>, String> {
        let some = self.bool()?;
        let v = self.f64()?;
        Ok(some.then_some(v))
    }
    /// An optional `u64`.
    pub fn option_u64(&mut self) -> Result<Option<u64>, String> {
        let some = self.bool()?;
        let v = self.u64()?;
        Ok(some.then_some(v))
    }
    /// Whether every byte was read.
    pub fn finished(&self) -> bool {
        self.at == self.bytes.len()
    }
}

/// The checkpoint of `world` (built from `scene`) as bytes, with an empty job section.
pub fn to_bytes(world: &World, scene: &Scene) -> Vec<u8> {
    to_bytes_with(world, scene, &[])
}

/// The checkpoint of `world` (built from `scene`) with the job section `job`.
pub fn to_bytes_with(world: &World, scene: &Scene, job: &[u8]) -> Vec<u8> {
    let mut state = Encoder::default();
    world_state::encode(world, &mut state);
    seal(scene_fingerprint(scene), job, &state.0)
}

/// A checkpoint of the job section `job` and the encoded world state `state` (empty for a
/// job between worlds), for the source of the fingerprint `fingerprint`.
pub fn seal(fingerprint: u64, job: &[u8], state: &[u8]) -> Vec<u8> {
    let mut payload = Encoder::default();
    payload.str(GRANULA_VERSION);
    payload.bytes(job);
    payload.0.extend_from_slice(state);
    let mut out = Vec::with_capacity(payload.0.len() + 64);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&fingerprint.to_le_bytes());
    out.extend_from_slice(&(payload.0.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload.0);
    let checksum = fnv1a(&out);
    out.extend_from_slice(&checksum.to_le_bytes());
    out
}

/// A checkpoint whose header, length and checksum were verified: its job section and the
/// world state behind it, not yet decoded.
pub struct Opened<'a> {
    path: &'a Path,
    fingerprint: u64,
    /// The job section (empty for a bare world).
    pub job: &'a [u8],
    state: &'a [u8],
}

/// Verifies the header, the length and the checksum of the checkpoint `bytes` (`path` names
/// the source in errors).
pub fn open<'a>(bytes: &'a [u8], path: &'a Path) -> Result<Opened<'a>, CheckpointError> {
    let invalid = |problem: String| CheckpointError::Invalid { path: path.to_path_buf(), problem };
    let header = MAGIC.len() + 4 + 8 + 8;
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(invalid("not a granula checkpoint (no magic header)".into()));
    }
    if bytes.len() < header + 8 {
        return Err(invalid(format!("truncated: {} bytes, a checkpoint has at least {}", bytes.len(), header + 8)));
    }
    let version = u32::from_le_bytes(bytes[MAGIC.len()..MAGIC.len() + 4].try_into().expect("4 bytes"));
    if version != VERSION {
        return Err(invalid(format!("format version {version}, this granula reads version {VERSION}")));
    }
    let fingerprint = u64::from_le_bytes(bytes[MAGIC.len() + 4..MAGIC.len() + 12].try_into().expect("8 bytes"));
    let length = u64::from_le_bytes(bytes[MAGIC.len() + 12..header].try_into().expect("8 bytes"));
    if length != (bytes.len() - header - 8) as u64 {
        return Err(invalid(format!("truncated or padded: the header announces {length} payload bytes, the file holds {}", bytes.len() - header - 8)));
    }
    let (body, tail) = bytes.split_at(bytes.len() - 8);
    let checksum = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
    if fnv1a(body) != checksum {
        return Err(invalid(format!("corrupted: checksum {:016x}, stored {checksum:016x}", fnv1a(body))));
    }
    let mut d = Decoder::new(&body[header..]);
    let written_by = d.str().map_err(invalid)?;
    if written_by != GRANULA_VERSION {
        return Err(invalid(format!("written by granula {written_by}, this is granula {GRANULA_VERSION}: resume it with the version that wrote it")));
    }
    let job = d.bytes().map_err(invalid)?;
    Ok(Opened { path, fingerprint, job, state: &body[header + d.at..] })
}

impl Opened<'_> {
    /// The fingerprint of what the checkpoint was written for.
    pub fn fingerprint(&self) -> u64 {
        self.fingerprint
    }

    /// A world of `scene` with `options` in the checkpoint's state; refused if the checkpoint
    /// was written for another scene.
    pub fn world(&self, scene: &Scene, options: WorldOptions) -> Result<World, CheckpointError> {
        let invalid = |problem: String| CheckpointError::Invalid { path: self.path.to_path_buf(), problem };
        if self.fingerprint != scene_fingerprint(scene) {
            return Err(invalid("written for another scene (fingerprint differs): resume it with the scene it came from".into()));
        }
        let mut world = World::with_options(scene, options);
        let mut d = Decoder::new(self.state);
        world_state::decode(&mut world, &mut d).map_err(invalid)?;
        if !d.finished() {
            return Err(invalid("bytes left after the state: not a checkpoint of this granula".into()));
        }
        Ok(world)
    }
}

/// A world of `scene` with `options`, in the state of the checkpoint `bytes` (`path` names
/// the source in errors); its job section, if any, is skipped.
pub fn from_bytes(bytes: &[u8], scene: &Scene, options: WorldOptions, path: &Path) -> Result<World, CheckpointError> {
    open(bytes, path)?.world(scene, options)
}

/// Writes the checkpoint of `world` to `path` atomically: to `path.tmp`, synced, then renamed
/// over `path`, so that a crash while writing leaves any previous checkpoint intact.
pub fn write(path: &Path, world: &World, scene: &Scene) -> Result<(), CheckpointError> {
    write_with(path, world, scene, &[])
}

/// [`write()`] with the job section `job`.
pub fn write_with(path: &Path, world: &World, scene: &Scene, job: &[u8]) -> Result<(), CheckpointError> {
    write_bytes(path, &to_bytes_with(world, scene, job))
}

/// Writes the checkpoint `bytes` to `path` atomically, as [`write()`].
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    // The temporary file is `path` with the extension `tmp` (run.ckpt → run.tmp), where
    // tests/checkpoint.rs and tests/resume.rs block it to make a write fail.
    crate::atomic::write_atomic_via(path, &path.with_extension("tmp"), |f| f.write_all(bytes))
        .map_err(|e| CheckpointError::Io { path: path.to_path_buf(), source: e.source })
}

/// Reads the checkpoint at `path` into a world of `scene` with `options`.
pub fn read(path: &Path, scene: &Scene, options: WorldOptions) -> Result<World, CheckpointError> {
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Io { path: path.to_path_buf(), source })?;
    from_bytes(&bytes, scene, options, path)
}
