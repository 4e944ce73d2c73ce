//! Cost of a step of the impact benchmark at one moment of the run, robust to a shared
//! machine's noise: the benchmark scene (`granula impact`'s, Δt = 1e-8 s unless given) is
//! stepped `warm` steps, then ten windows of `steps` steps are timed back to back; the best
//! and the mean window are printed per step, with the candidates evaluated and the contacts.
//! Compare two builds by running them alternately and comparing the best windows.
//!
//! `cargo run --release --example step_cost -- [threads] [steps per window] [warm steps] [dt]`
//! (defaults 1, 200, 100, 1e-8). `-- 1 2000 0` covers the whole 200 µs run (20 000 steps);
//! `-- 1 200 100` is the dense start, `-- 1 200 12000` the late, scattered part.

use granula::impact::{scene, ImpactOptions};
use granula::world::{World, WorldOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arg = |n: usize| std::env::args().nth(n);
    let threads: usize = arg(1).map_or(Ok(1), |s| s.parse())?;
    let steps: u64 = arg(2).map_or(Ok(200), |s| s.parse())?;
    let warm: u64 = arg(3).map_or(Ok(100), |s| s.parse())?;
    let dt: f64 = arg(4).map_or(Ok(1e-8), |s| s.parse())?;
    let (scene, _) = scene(&ImpactOptions { dt: Some(dt), ..ImpactOptions::default() })?;
    let mut world = World::with_options(&scene, WorldOptions { threads, energy_ledger: false, ..WorldOptions::default() });
    for _ in 0..warm {
        world.step();
    }
    let (mut best, mut total) = (f64::INFINITY, 0.0);
    println!("window from step | µs/step | evaluated/step | contacts/step");
    for _ in 0..10 {
        let (start, evaluated) = (world.steps(), world.list_stats().evaluated);
        let mut contacts = 0;
        let clock = std::time::Instant::now();
        for _ in 0..steps {
            world.step();
            contacts += world.contacts().0;
        }
        let per_step = clock.elapsed().as_secs_f64() / steps as f64;
        (best, total) = (best.min(per_step), total + per_step);
        let evaluated = (world.list_stats().evaluated - evaluated) as f64 / steps as f64;
        println!("{start:>16} | {:>7.1} | {evaluated:>14.0} | {:>13.0}", per_step * 1e6, contacts as f64 / steps as f64);
    }
    println!("threads {threads}, steps {warm}..{}: best window {:.1} µs/step, mean {:.1} µs/step", world.steps(), best * 1e6, total / 10.0 * 1e6);
    Ok(())
}
