//! The error of the peer tools.

use std::path::{Path, PathBuf};

use granula::internals::force_curve;
use granula::internals::stl::StlError;

/// Why a peer step (LIGGGHTS or LAMMPS) failed.
#[derive(Debug, thiserror::Error)]
pub enum PeerError {
    /// Reading or writing a file failed.
    #[error("{}: {cause}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause (shown in the message, not chained, so it is printed once).
        cause: std::io::Error,
    },
    /// The mesh could not be built or written.
    #[error(transparent)]
    Stl(#[from] StlError),
    /// A granula output is missing a field or has a wrong one.
    #[error("{}: {message}", path.display())]
    Granula {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// LIGGGHTS could not be started or failed.
    #[error("LIGGGHTS: {0}")]
    Run(String),
    /// A LIGGGHTS (or LAMMPS) output could not be parsed.
    #[error("{}: {message}", path.display())]
    Parse {
        /// The file (or `log` for text).
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A setting is out of range.
    #[error("{0}")]
    Setting(String),
    /// Building the granula side failed.
    #[error(transparent)]
    Scene(#[from] granula::scene::SceneError),
    /// Building the impact scene failed.
    #[error(transparent)]
    Impact(#[from] granula::impact::ImpactError),
    /// A force curve could not be read.
    #[error(transparent)]
    Curve(#[from] force_curve::ForceCurveError),
    /// A LAMMPS step failed (the message names the file or the command).
    #[error("{0}")]
    Lammps(String),
}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> PeerError + '_ {
    move |cause| PeerError::Io { path: path.to_path_buf(), cause }
}
