//! The dense-packing impact, shortened: steps of the benchmark scene (`granula impact`'s
//! scene from the committed packing) after the first 2 µs, so that the head is in contact.
//! Throughput is in particle-steps. Cases: general vs narrowest kernel variant, 1 vs 2
//! threads, and contact horizons on vs off (what skipping candidates that cannot touch buys).
//! Every iteration runs the same [`STEPS`] steps from the same state (a clone of the world
//! taken after [`WARM_STEPS`], not timed), so every case does the same work; only the steps
//! are timed (`iter_custom`). They are taken in a row (`World::steps_while`), as
//! `granula impact` takes the 100 steps between two of its stability checks. The window is
//! long enough (100 steps) that the first steps after a clone (cold caches; the team's
//! workers parked while the clone was made) weigh little: with 20 steps, 2 threads measured
//! a clearly lower speed-up than in continuous stepping.
//!
//! `cargo bench --bench impact -- --warm-up-time 1 --measurement-time 3`

use std::ops::ControlFlow;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use granula::impact::{scene, ImpactOptions};
use granula::kernels::simd::Variant;
use granula::world::{World, WorldOptions};

/// Steps taken before measuring: the head is 0.3 mm deep, with contacts.
const WARM_STEPS: usize = 100;

/// Steps per timed iteration.
const STEPS: u64 = 100;

fn bench(c: &mut Criterion) {
    let options = ImpactOptions { t_end: 20e-6, ..ImpactOptions::default() };
    let (scene, _) = match scene(&options) {
        Ok(s) => s,
        Err(e) => panic!("the impact bench needs the committed packing: {e}"),
    };
    let n = scene.particles.len() as u64;
    let mut group = c.benchmark_group("impact_step");
    group.throughput(Throughput::Elements(n * STEPS));
    group.sample_size(20);
    let base = WorldOptions { energy_ledger: false, ..WorldOptions::default() };
    let cases = [
        ("narrowest_1_thread", WorldOptions { threads: 1, ..base }),
        ("general_1_thread", WorldOptions { threads: 1, variant: Some(Variant::GENERAL), ..base }),
        ("narrowest_2_threads", WorldOptions { threads: 2, ..base }),
        ("no_horizons_1_thread", WorldOptions { threads: 1, horizons: false, ..base }),
    ];
    for (name, o) in cases {
        let mut world = World::with_options(&scene, o);
        for _ in 0..WARM_STEPS {
            world.step();
        }
        group.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut total = std::time::Duration::ZERO;
                for _ in 0..iters {
                    let mut w = world.clone();
                    let start = std::time::Instant::now();
                    w.steps_while(STEPS, |_| ControlFlow::Continue(()));
                    total += start.elapsed();
                }
                total
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    // No plots: criterion's plotting backend needs a system font, which a fresh machine may lack.
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
