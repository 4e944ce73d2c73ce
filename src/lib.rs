//! # granula
//!
//! A discrete element method (DEM) simulator for dense, fast granular flows and impacts:
//! spheres with Hertz–Mindlin contacts with tangential history and Coulomb friction, analytic
//! walls (and walls of one's own through [`WallShape`]), velocity-Verlet integration, a
//! Verlet skin list, and the same bits for any thread count. The pure compute kernels live
//! in the `granula-kernels` crate ([`kernels`]); this crate holds the scene format, the world
//! and its time loop, the jobs that write outputs, and the command line.
//!
//! Build a [`Scene`] (in code or from a TOML file, [`Scene::from_file`]), make a [`World`] of
//! it and step it; read its particles, energies and wall forces:
//!
//! ```
//! use granula::{Material, Scene, WallKind, World};
//!
//! // A 1 mm steel ball dropped from 2 mm onto a steel floor under gravity: it lands after
//! // 20 ms at 0.2 m/s and bounces.
//! let mut scene = Scene::new(1e-7, 3e-2, vec![Material::steel()]);
//! scene.gravity = [0.0, 0.0, -9.81];
//! scene.skin = 1e-4;
//! scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 0);
//! scene.add_particle(0, 1e-3, [0.0, 0.0, 3e-3], [0.0; 3]);
//! scene.validate()?;
//! let mut world = World::new(&scene);
//! let mut peak = 0.0f64;
//! world.run_for(scene.t_end, |w| peak = peak.max(w.wall_forces()[0][2].abs()));
//! // It has bounced: the floor felt far more than the ball's weight.
//! assert!(peak > 100.0 * world.particles.mass[0] * 9.81);
//! // The energy ledger closes: kinetic + elastic + dissipated − gravity's work stays at its
//! // initial 0 (to 1 % of the work gravity did).
//! let e = world.energy();
//! assert!(e.dissipated_damping > 0.0 && e.total().abs() < 1e-2 * e.gravity_work);
//! # Ok::<(), granula::SceneError>(())
//! ```
//!
//! The public modules: [`scene`] (the scene format and its validation), [`world`] (the world,
//! its options and what it reports), [`run`] (a scene file run with its outputs and
//! checkpoints), [`pack`] (forming packings), [`scales`] (collision times and the recommended
//! time step), [`watch`] (the time-step guard and the stability watch), [`geometry`] (nalgebra at the API edge), `impact` (the bundled benchmark, with
//! feature `plots`), `testing` (property-testing contact models, feature `testing`), and
//! [`kernels`]. What the command line, the tests and the benches use beyond these is in
//! [`internals`], with no promise of stability.

// `!(x > 0.0)` and the like reject NaN together with the out-of-range values; the
// `partial_cmp` form clippy suggests would hide that.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod geometry;
#[cfg(feature = "plots")]
pub mod impact;
pub mod pack;
pub mod run;
pub mod scales;
pub mod scene;
#[cfg(feature = "testing")]
pub mod testing;
pub mod watch;
pub mod world;


mod atomic;
mod checkpoint;
#[cfg(feature = "plots")]
mod convergence;
mod cpu;
mod force_curve;
mod job;
mod neighbour;
mod output;
#[cfg(feature = "plots")]
mod plot;
#[cfg(feature = "plots")]
mod render;
mod stl;
mod team;
mod vtk;

pub use granula_kernels as kernels;
pub use kernels::contact::{ContactForce, ContactKinematics, ContactModel};
pub use kernels::vec3::Vec3;
pub use kernels::walls::WallShape;
pub use scene::{Material, Scene, SceneError, WallKind};
pub use world::{BodyForce, BodyState, Energy, StepForces, WallContact, World, WorldOptions};

/// Building blocks of granula's own command line, tests, benches and peers: checkpoints, the
/// neighbour search, output writers, the stability watch and the like. Public so that they
/// can be tested from outside; no promise of stability.
pub mod internals {
    /// Checkpoints: the format, its fingerprint and the reader.
    pub mod checkpoint {
        pub use crate::checkpoint::*;
    }
    /// The convergence study of the impact (feature `plots`).
    #[cfg(feature = "plots")]
    pub mod convergence {
        pub use crate::convergence::*;
    }
    /// What the binary was compiled for and what the CPU has.
    pub mod cpu {
        pub use crate::cpu::*;
    }
    /// Force-curve metrics: block averages, impulses, peaks.
    pub mod force_curve {
        pub use crate::force_curve::*;
    }
    /// What the jobs (`run`, `impact`, `pack`) share: halting, checkpoint sections.
    pub mod job {
        pub use crate::job::*;
    }
    /// Contact detection: the cell search, the candidate lists, the accumulation index.
    pub mod neighbour {
        pub use crate::neighbour::*;
    }
    /// The output files: CSV, JSON and their headers.
    pub mod output {
        pub use crate::output::*;
    }
    /// Packing files and lattice packings.
    pub mod packing {
        pub use crate::scene::packing::*;
    }
    /// Plots (feature `plots`).
    #[cfg(feature = "plots")]
    pub mod plot {
        pub use crate::plot::*;
    }
    /// Particle pictures and slices (feature `plots`).
    #[cfg(feature = "plots")]
    pub mod render {
        pub use crate::render::*;
    }
    /// STL meshes of the rod.
    pub mod stl {
        pub use crate::stl::*;
    }
    /// ParaView files.
    pub mod vtk {
        pub use crate::vtk::*;
    }
}

/// The README's Rust examples, compiled and run as doc tests.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
