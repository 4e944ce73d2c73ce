//! # granula-kernels
//!
//! The pure compute kernels of granula, a discrete element method simulator: the
//! Hertz–Mindlin contact law with tangential history, the analytic wall shapes, and
//! velocity-Verlet integration, as free functions over structure-of-arrays columns.
//! No I/O, and no allocation inside a step once buffers have their capacity.
//!
//! The physics is stated in docs/model.md of the granula repository; each function's doc comment
//! gives the formula it implements, in SI units.

// `!(x > 0.0)` and the like reject NaN together with the out-of-range values; the
// `partial_cmp` form clippy suggests would hide that.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod contact;
pub mod damping;
pub mod hertz_mindlin;
pub mod horizon;
pub mod integrate;
pub mod material;
pub mod morton;
pub mod particles;
pub mod reference;
pub mod simd;
pub mod stage;
pub mod vec3;
pub mod walls;
