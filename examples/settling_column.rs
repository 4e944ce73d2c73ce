//! Embedding granula in another program's loop: a column of balls settling in a tube under
//! gravity, built in code, stepped by the host, read back by stable id.
//!
//! `cargo run --release --example settling_column` prints the kinetic energy as the column
//! settles and the final height of its top ball; it exits non-zero if the top ball has not
//! come to rest within 0.1 s or the stability watch fires (what `tests/examples.rs` checks).

use granula::scales::Scales;
use granula::scene::{Material, WallKind};
use granula::watch::Watch;
use granula::{Scene, World};

fn main() {
    // Glass-like balls, damped (e = 0.3) and frictional, in a 3.2 mm tube on a floor.
    let glass = Material::new("glass", 5e9, 0.25, 2500.0, 0.3, 0.5);
    let mut scene = Scene::new(1.0, 0.05, vec![glass]);
    scene.gravity = [0.0, 0.0, -9.81];
    let r = 1e-3;
    let mut id_of_top = 0;
    for k in 0..12 {
        // One ball per layer, alternately offset so that the column zig-zags.
        let z = r + k as f64 * 2.1 * r;
        let x = if k % 2 == 0 { -0.4e-3 } else { 0.4e-3 };
        id_of_top = scene.add_particle(0, r, [x, 0.1e-3 * (k % 3) as f64, z], [0.0; 3]);
    }
    scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 0);
    scene.add_wall("tube", WallKind::Cylinder { point: [0.0; 3], axis: [0.0, 0.0, 1.0], radius: 1.6e-3, inside: true, length: f64::INFINITY }, 0);
    scene.skin = 0.2 * r;
    scene.dt = Scales::of(&scene).recommended_dt;
    if let Err(e) = scene.validate() {
        eprintln!("invalid scene: {e}");
        std::process::exit(2);
    }

    // The host's loop: step, look, decide.
    let mut world = World::new(&scene);
    let watch = Watch::new(&world, &scene);
    let top_height = |w: &World| w.particles.z[w.slot_of(id_of_top as u32).expect("the top ball exists")];
    let mut last_height = top_height(&world);
    let mut settled = false;
    for block in 0..200 {
        for _ in 0..2000 {
            world.step();
        }
        if let Err(e) = watch.check(&world) {
            eprintln!("{e}");
            std::process::exit(1);
        }
        let e = world.energy();
        let kinetic = e.kinetic_translational + e.kinetic_rotational;
        if block % 10 == 0 {
            println!("t = {:.4} s: kinetic energy {kinetic:.3e} J", world.time());
        }
        // Settled: the top ball moved less than 0.1 µm during the block. (Balls may still
        // roll on the floor: Hertz–Mindlin has no rolling resistance.)
        let height = top_height(&world);
        if block > 0 && (height - last_height).abs() < 1e-7 {
            settled = true;
            break;
        }
        last_height = height;
    }
    let top = world.slot_of(id_of_top as u32).expect("the top ball exists");
    println!("top ball (id {id_of_top}) at z = {:.4} mm after {:.4} s", 1e3 * world.particles.z[top], world.time());
    if settled {
        println!("settled");
    } else {
        eprintln!("the column did not come to rest");
        std::process::exit(1);
    }
}
