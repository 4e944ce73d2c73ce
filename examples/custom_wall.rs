//! A wall of the user's own shape: a ball rolling in a parabolic trough `z = x²/(2ρ)`
//! (curvature radius ρ at the bottom), given to granula through the `WallShape` trait.
//!
//! `cargo run --release --example custom_wall` releases a ball on the trough's flank and
//! prints its height as it rolls back and forth; friction makes it roll rather than slide.
//! It exits non-zero if the ball leaves the trough, never crosses its bottom, or comes back
//! higher than it started (energy from nowhere).

use std::sync::Arc;

use granula::kernels::walls::{SurfacePoint, WallShape};
use granula::scene::{CustomShape, Material, WallKind};
use granula::{Scene, World};

/// The trough `z = x²/(2ρ)`, infinite along y; spheres live above it.
struct Trough {
    rho: f64,
}

impl WallShape for Trough {
    fn surface(&self, x: [f64; 3]) -> Option<SurfacePoint> {
        // Closest point (s, s²/(2ρ)) of the parabola to (x, z): minimise (s − x)² + (s²/2ρ − z)²,
        // a cubic in s solved by Newton's method from s = x (a few steps near the surface).
        let (px, pz) = (x[0], x[2]);
        let mut s = px;
        for _ in 0..20 {
            let h = s * s / (2.0 * self.rho);
            let g = (s - px) + (h - pz) * s / self.rho;
            let dg = 1.0 + (s * s / self.rho + (h - pz)) / self.rho;
            s -= g / dg;
        }
        let h = s * s / (2.0 * self.rho);
        // Unit normal of the parabola at s, upwards.
        let len = (1.0 + (s / self.rho).powi(2)).sqrt();
        let normal = [-s / self.rho / len, 0.0, 1.0 / len];
        let distance = (px - s) * normal[0] + (pz - h) * normal[2];
        Some(SurfacePoint { distance, normal, part: 0 })
    }
}

fn main() {
    let steel = Material::new("steel", 200e9, 0.3, 7800.0, 0.5, 0.5);
    let mut scene = Scene::new(2e-7, 0.4, vec![steel]);
    scene.gravity = [0.0, 0.0, -9.81];
    let (r, rho) = (1e-3, 20e-3);
    // Resting on the trough at x = 8 mm: centre along the normal, R above the surface.
    let s: f64 = 8e-3;
    let len = (1.0 + (s / rho).powi(2)).sqrt();
    let start = [s - r * (s / rho) / len, 0.0, s * s / (2.0 * rho) + r / len];
    scene.add_particle(0, r, start, [0.0; 3]);
    scene.add_wall("trough", WallKind::Custom(CustomShape(Arc::new(Trough { rho }))), 0);
    scene.skin = 0.1 * r;
    if let Err(e) = scene.validate() {
        eprintln!("invalid scene: {e}");
        std::process::exit(2);
    }
    let mut world = World::new(&scene);
    let z0 = world.particles.z[0];
    let mut highest_after_first_swing = f64::NEG_INFINITY;
    // A swing lasts about 2π sqrt(1.4 (ρ − R)/g) = 0.33 s (rolling: the 7/5 of a solid ball).
    let mut crossed = false;
    for k in 0..400 {
        world.run_for(1e-3, |_| {});
        let p = world.particles.position(0);
        if k % 40 == 0 {
            println!("t = {:.3} s: x = {:+.3} mm, z = {:.4} mm", world.time(), 1e3 * p[0], 1e3 * p[2]);
        }
        if p[0].abs() > 0.05 || !p[2].is_finite() {
            eprintln!("the ball left the trough at {p:?}");
            std::process::exit(1);
        }
        crossed |= p[0] < 0.0;
        if crossed {
            highest_after_first_swing = highest_after_first_swing.max(p[2]);
        }
    }
    // Rolling without slip loses nothing in Hertz–Mindlin, so the ball may come back close
    // to its start; it must not come back higher.
    if highest_after_first_swing > z0 + 1e-9 {
        eprintln!("the ball rose above its start: {highest_after_first_swing} > {z0}");
        std::process::exit(1);
    }
    if !crossed {
        eprintln!("the ball never reached the other side of the trough");
        std::process::exit(1);
    }
    println!("rolled in the custom trough for {:.3} s; highest point after the first swing {:.4} mm (start {:.4} mm)", world.time(), 1e3 * highest_after_first_swing, 1e3 * z0);
}
