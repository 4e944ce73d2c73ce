//! Other DEM codes run side by side with granula on the same scene (`benches/peers/`).
//!
//! - [`liggghts`]: LIGGGHTS 3.8 (Debian's `liggghts`), the code of the seed paper: writes an
//!   equivalent input deck for the impact benchmark (the head as an STL mesh written by
//!   [`crate::stl`]), runs it serially, parses its log and compares the head-force curves
//!   and timings with a `granula impact` run.

pub mod liggghts;
