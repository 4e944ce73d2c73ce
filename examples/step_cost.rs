//! Cost of a step of the impact benchmark at one moment of the run, robust to a shared
//! machine's noise: the benchmark scene (`granula impact`'s, Δt = 1e-8 s unless given) is
//! stepped `warm` steps, then ten windows of `steps` steps are timed back to back; the best
//! and the mean window are printed per step, with the candidates evaluated and the contacts
//! (sampled every 100 steps). The steps are taken as `granula impact` takes them: in a row
//! (`World::steps_while`) between the stability watch's steps.
//! Compare two builds by running them alternately and comparing the best windows.
//!
//! `cargo run --release --example step_cost -- [threads] [steps per window] [warm steps] [dt] [lanes] [registers]`
//! (defaults 1, 200, 100, 1e-8, 4, auto; lanes of 8 are AVX-512 vectors in an x86-64-v4 build;
//! registers `avx2` keeps the contact stage and the horizon test off their AVX-512 copies on a
//! CPU that has AVX-512, `granula_kernels::simd::allow_wide_registers`: the same results).
//! Each window also shows its µs per step in the phases pair forces, accumulation,
//! integration and list (`World::phase_seconds`). `-- 1 2000 0` covers the whole 200 µs run
//! (20 000 steps); `-- 1 200 100` is the dense start, `-- 1 200 12000` the late, scattered
//! part.

use granula::impact::{scene, ImpactOptions};
use granula::watch::WATCH_EVERY;
use granula::world::{World, WorldOptions};
use std::ops::ControlFlow;
use granula_kernels::simd::Width;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arg = |n: usize| std::env::args().nth(n);
    let threads: usize = arg(1).map_or(Ok(1), |s| s.parse())?;
    let steps: u64 = arg(2).map_or(Ok(200), |s| s.parse())?;
    let warm: u64 = arg(3).map_or(Ok(100), |s| s.parse())?;
    let dt: f64 = arg(4).map_or(Ok(1e-8), |s| s.parse())?;
    let lanes = match arg(5).as_deref() {
        None | Some("4") => Width::X4,
        Some("8") => Width::X8,
        Some(other) => return Err(format!("lanes must be 4 or 8, not {other}").into()),
    };
    match arg(6).as_deref() {
        None | Some("auto") => {}
        Some("avx2") => granula_kernels::simd::allow_wide_registers(false),
        Some(other) => return Err(format!("registers must be auto or avx2, not {other}").into()),
    }
    let (scene, _) = scene(&ImpactOptions { dt: Some(dt), ..ImpactOptions::default() })?;
    let mut world = World::with_options(&scene, WorldOptions { threads, lanes, energy_ledger: false, ..WorldOptions::default() });
    for _ in 0..warm {
        world.step();
    }
    let (mut best, mut total) = (f64::INFINITY, 0.0);
    println!("window from step | µs/step | evaluated/step | contacts/step | µs/step in pair forces, accumulation, integration, list");
    for _ in 0..10 {
        let (start, evaluated, phases) = (world.steps(), world.list_stats().evaluated, world.phase_seconds());
        let (mut contacts, mut samples) = (0, 0);
        let clock = std::time::Instant::now();
        // As `granula impact` steps: in a row between the watch's steps (every 100).
        let end = start + steps;
        while world.steps() < end {
            world.steps_while(end - world.steps(), |s| if s.step.is_multiple_of(WATCH_EVERY) { ControlFlow::Break(()) } else { ControlFlow::Continue(()) });
            (contacts, samples) = (contacts + world.contacts().0, samples + 1);
        }
        let per_step = clock.elapsed().as_secs_f64() / steps as f64;
        (best, total) = (best.min(per_step), total + per_step);
        let evaluated = (world.list_stats().evaluated - evaluated) as f64 / steps as f64;
        let now = world.phase_seconds();
        let phase = |f: fn(&granula::world::PhaseSeconds) -> f64| (f(&now) - f(&phases)) / steps as f64 * 1e6;
        println!(
            "{start:>16} | {:>7.1} | {evaluated:>14.0} | {:>13.0} | {:.1}, {:.1}, {:.1}, {:.1}",
            per_step * 1e6,
            contacts as f64 / samples as f64,
            phase(|p| p.pair_forces),
            phase(|p| p.accumulate),
            phase(|p| p.integrate),
            phase(|p| p.neighbour),
        );
    }
    println!("threads {threads}, steps {warm}..{}: best window {:.1} µs/step, mean {:.1} µs/step", world.steps(), best * 1e6, total / 10.0 * 1e6);
    Ok(())
}
