//! Builds a scene in code (three frictional balls dropped onto a plane, one spinning), runs
//! it with granula's library and writes the run's outputs into the directory given as the
//! first argument. `tests/embed.rs` has the equivalent TOML scene.

use granula::scene::{Material, WallKind};
use granula::world::WorldOptions;
use granula::Scene;

fn main() {
    let out = std::env::args().nth(1).expect("usage: granula-embed-check OUT_DIR");
    let steel = Material::new("steel", 200e9, 0.3, 7800.0, 0.7, 0.4);
    let mut scene = Scene::new(2e-8, 4e-5, vec![steel]);
    scene.gravity = [0.0, 0.0, -9.81];
    scene.skin = 1e-4;
    scene.add_particle(0, 1e-3, [0.0, 0.0, 1.05e-3], [0.3, 0.0, -2.0]);
    scene.add_particle(0, 0.8e-3, [2.5e-3, 0.0, 0.9e-3], [-0.5, 0.2, -1.5]);
    let spinning = scene.add_particle(0, 1.2e-3, [-2.7e-3, 0.5e-3, 1.3e-3], [0.0, 0.0, -3.0]);
    scene.particles[spinning].angular_velocity = [0.0, 800.0, 0.0];
    scene.add_wall("floor", WallKind::Plane { point: [0.0; 3], normal: [0.0, 0.0, 1.0] }, 0);
    scene.output.wall_every = 10;
    if let Err(e) = scene.validate() {
        eprintln!("invalid scene: {e}");
        std::process::exit(2);
    }
    match granula::run::run(&scene, std::path::Path::new(&out), WorldOptions { threads: 1, ..WorldOptions::default() }) {
        Ok(summary) => println!("{} steps, contacts {:?}", summary.steps, summary.contacts),
        Err(e) => {
            eprintln!("run failed: {e}");
            std::process::exit(1);
        }
    }
}
