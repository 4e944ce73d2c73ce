//! Neighbour-list benchmarks (issue 3): a full rebuild (Morton order kept, cell binning,
//! pair search, spring transfer, accumulation index, wall candidates) against particle count
//! in a dense packing, and a full step with and without Morton sorting of a shuffled packing.
//!
//! `cargo bench --bench neighbour -- --warm-up-time 1 --measurement-time 3`

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use granula::internals::packing::fcc_block;
use granula::scene::Material;
use granula::world::{Resort, WorldOptions};
use granula::{Scene, World};

/// A dense FCC packing of `count` 2 mm steel balls (0.5 % gap, jittered, shuffled order),
/// every ball moving at up to 1 m/s so that contacts form, skin 0.1 mm.
fn dense_packing(count: usize) -> Scene {
    let r = 1e-3;
    let mut scene = Scene::new(1e-8, 1e-6, vec![Material::steel()]);
    scene.skin = 1e-4;
    let mut g = granula::internals::packing::rng(3);
    for c in fcc_block(count, r, 0.005, 0.002, 1) {
        let v = [0.0, 1.0, 2.0].map(|_| 2.0 * granula::internals::packing::uniform(&mut g) - 1.0);
        scene.add_particle(0, r, c, v);
    }
    scene
}

fn rebuild(c: &mut Criterion) {
    let mut group = c.benchmark_group("rebuild");
    group.sample_size(20);
    for count in [1_000usize, 12_250, 100_000] {
        let scene = dense_packing(count);
        let mut world = World::new(&scene);
        // Let contacts form and springs load, so the transfer has work to do.
        for _ in 0..20 {
            world.step();
        }
        group.throughput(Throughput::Elements(count as u64));
        group.bench_with_input(BenchmarkId::from_parameter(count), &count, |b, _| b.iter(|| world.rebuild_contacts()));
    }
    group.finish();
}

/// The parts of one rebuild of the 12 250-ball packing: the cell search and the
/// accumulation index.
fn rebuild_parts(c: &mut Criterion) {
    use granula::internals::neighbour::{CellSearch, Csr, Spheres};
    let mut group = c.benchmark_group("rebuild_parts_12250");
    group.sample_size(20);
    let world = World::new(&dense_packing(12_250));
    let p = &world.particles;
    let mut search = CellSearch::default();
    let (mut first, mut second, mut keys) = (Vec::new(), Vec::new(), Vec::new());
    group.bench_function("cell_search", |b| {
        b.iter(|| search.find(Spheres::of(p), 1e-4, &mut first, &mut second, &mut keys))
    });
    let mut csr = Csr::default();
    group.bench_function("accumulation_index", |b| b.iter(|| csr.build(p.len(), &first, &second)));
    group.finish();
}

fn step_morton(c: &mut Criterion) {
    let mut group = c.benchmark_group("step_12250");
    group.sample_size(10);
    let scene = dense_packing(12_250);
    for (name, resort) in [("morton", Resort::AfterCells(granula::world::RESORT_CELLS)), ("shuffled", Resort::Never)] {
        let mut world = World::with_options(&scene, WorldOptions { resort, ..WorldOptions::default() });
        group.throughput(Throughput::Elements(12_250));
        group.bench_function(name, |b| b.iter(|| world.step()));
    }
    group.finish();
}

criterion_group!(benches, rebuild, rebuild_parts, step_morton);
criterion_main!(benches);
