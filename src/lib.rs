//! # granula
//!
//! A discrete element method (DEM) simulator for dense, fast granular impacts: spheres with
//! Hertz–Mindlin contacts with tangential history and Coulomb friction, analytic walls, and
//! velocity-Verlet integration. The compute kernels live in the `granula-kernels` crate;
//! this crate holds the scene format, the world and its time loop, outputs and the CLI.

// `!(x > 0.0)` and the like reject NaN together with the out-of-range values; the
// `partial_cmp` form clippy suggests would hide that.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod atomic;
pub mod checkpoint;
#[cfg(feature = "plots")]
pub mod convergence;
pub mod cpu;
pub mod force_curve;
#[cfg(feature = "plots")]
pub mod impact;
pub mod job;
pub mod neighbour;
pub mod output;
pub mod pack;
pub mod packing;
#[cfg(feature = "cli")]
pub mod peers;
#[cfg(feature = "plots")]
pub mod plot;
#[cfg(feature = "plots")]
pub mod render;
pub mod run;
pub mod scales;
pub mod scene;
pub mod stl;
pub mod team;
#[cfg(feature = "testing")]
pub mod testing;
pub mod vtk;
pub mod walls;
pub mod watch;
pub mod world;

pub use granula_kernels as kernels;
pub use scene::{Scene, SceneError};
pub use world::World;
