//! # granula-kernels
//!
//! The pure compute kernels of granula, a discrete element method simulator: the
//! Hertz–Mindlin contact law with tangential history, the analytic wall shapes, and
//! velocity-Verlet integration, as free functions over structure-of-arrays columns.
//! No I/O, and no allocation inside a step once buffers have their capacity.
//!
//! The physics is stated in MODEL.md of the granula repository; each function's doc comment
//! gives the formula it implements, in SI units.

pub mod damping;
pub mod hertz_mindlin;
pub mod horizon;
pub mod integrate;
pub mod material;
pub mod morton;
pub mod particles;
pub mod reference;
pub mod simd;
pub mod vec3;
pub mod walls;
