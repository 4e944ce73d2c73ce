//! # granula-peers
//!
//! Other DEM codes run side by side with granula on the impact benchmark (`benches/peers/`),
//! as a workspace crate of its own that uses granula through its public API only. The binary
//! is `cargo run --release -p granula-peers -- liggghts …` / `-- lammps …`; this library holds
//! its testable parts.
//!
//! - [`liggghts`]: LIGGGHTS 3.8 (Debian's `liggghts`), the code of the seed paper: writes an
//!   equivalent input deck for the impact benchmark (the head as an STL mesh written by
//!   [`granula::internals::stl`]), runs it serially, parses its log and compares the head-force curves
//!   and timings with a `granula impact` run (`benches/peers/liggghts/README.md`).
//! - [`lammps`]: LAMMPS (Debian's `lammps`, 2021, GRANULAR package), the rod exact on both
//!   sides: the deck, the comparison of the axial rod force and the time loops, and a one-ball
//!   check of its wall stiffness (`benches/peers/lammps/README.md`).

// `!(x > 0.0)` rejects NaN together with the out-of-range values, as in granula.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod error;
pub mod lammps;
pub mod liggghts;

pub use error::PeerError;
