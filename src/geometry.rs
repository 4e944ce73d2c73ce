//! granula's vectors at the API edge. Inside, a vector is a plain `[f64; 3]`
//! ([`Vec3`]), in the kernels' columns and in every function; at
//! the edge it converts to and from nalgebra's `Vector3<f64>` and `Point3<f64>`, the types of
//! rapier and parry, so that their users pass and read their own types.
//!
//! Functions that take a position or a velocity accept anything that converts into a
//! `[f64; 3]` (`impl Into<Vec3>`): an array, a `Vector3<f64>` or a `Point3<f64>`.
//!
//! ```
//! use granula::geometry::{point, vector};
//! use granula::{Material, Scene, World};
//! use nalgebra::{Point3, Vector3};
//!
//! let mut scene = Scene::new(1e-7, 1e-6, vec![Material::steel()]);
//! scene.add_particle(0, 1e-3, Point3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0));
//! scene.validate()?;
//! let mut world = World::new(&scene);
//! world.run_for(1e-6, |_| {});
//! let p: Point3<f64> = point(world.particles.position(0));
//! let v: Vector3<f64> = vector(world.particles.velocity(0));
//! assert!((p.x - 1e-6).abs() < 1e-15 && v.x == 1.0);
//! # Ok::<(), granula::SceneError>(())
//! ```

use nalgebra::{Point3, Vector3};

use crate::kernels::vec3::Vec3;

/// A position as a nalgebra point.
#[inline]
pub fn point(v: Vec3) -> Point3<f64> {
    Point3::from(v)
}

/// A vector (velocity, force, normal…) as a nalgebra vector.
#[inline]
pub fn vector(v: Vec3) -> Vector3<f64> {
    Vector3::from(v)
}
