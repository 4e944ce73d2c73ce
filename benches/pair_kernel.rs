//! Pair-stage benchmarks (issue 4): the contact kernel plus the deterministic accumulation
//! into particles in list order (the reference stage with `reference::scatter_pairs`, the
//! SIMD stages with `simd::scatter_pairs_range`, one line per slot, as `World` does), on the
//! real pair list of a 12 250-ball FCC packing of 2 mm steel balls (skin 0.1 mm, about 5.6
//! candidates per ball), for the scalar reference and each SIMD lane width:
//! * `pair_stage_compressed`: lattice gap −0.01 %, jitter 0.001 % of R: every candidate
//!   touches (overlap ≈ 2·10⁻⁴ R);
//! * `pair_stage_mixed`: gap 0, jitter 0.01 %: about half of the candidates touch;
//! * `pair_stage_separated`: gap 0.5 %, jitter 0.2 %: no candidate touches (the rejection
//!   cost); `horizon_wake` is how the world rejects them: the contact-horizon test
//!   (`granula_kernels::horizon::wake`) of every candidate, none of which wakes.
//!
//! `law_by_size`: the kernel alone (4 lanes, the world's columns and `Candidates::Touching`)
//! on compressed packings of 500, 4 000, 12 250 and 50 000 balls: with 500 every input of the
//! law lies in L1 and L2, so its time per candidate is the law's arithmetic and instructions;
//! the larger sizes add what fetching the spheres from farther caches costs.
//!
//! `variants_*`: the kernel alone on the compressed packing of steel (`steel`), of steel with
//! μ = 0 (`frictionless`), with e = 1 (`elastic`) and with both (`frictionless_elastic`): the
//! reference, and at 4 and 8 lanes the general kernel, the narrowest variant without the
//! single-material hoisting and the narrowest variant (`simd::Variant::for_laws`).
//!
//! Velocities are uniform in ±1 m/s and spins in ±1000 rad/s per axis, and the springs are
//! loaded by 30 reference evaluations before timing; the positions do not move, so the
//! springs keep loading and the contacts slide (the costlier branch of the law).
//!
//! Throughput is in candidate pairs; the set-up prints the candidate and contact counts, so
//! time per contact = time per candidate × candidates / contacts. The `simd_x4` and `simd_x8`
//! timings include loading the particle records (`records_load` alone); the `*_columns`
//! entries read the particle columns instead (`simd::Spheres`), and the `*_touching` entries
//! read them without the rejection pass, as the world does (`simd::Candidates::Touching`),
//! the `*_uniform` entries as the world reads a packing of one size (`simd::UniformSpheres`,
//! its check included; `uniform_check` alone); `*_kernel` entries time the kernel alone,
//! `accumulate` the accumulation alone.
//!
//! Times are CPU time of the benchmarking thread (`CLOCK_THREAD_CPUTIME_ID`), not wall time:
//! the machine is shared (two cores, often several busy processes), and time spent
//! descheduled would otherwise be counted as kernel time. Contention for caches and memory
//! bandwidth still shows: repeat runs and compare ranges.
//!
//! `cargo bench --bench pair_kernel -- --warm-up-time 1 --measurement-time 2`

use std::time::Duration;

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use granula::kernels::particles::Particles;
use granula::kernels::horizon;
use granula::kernels::reference::{self, LawTable, PairForces, StageTally};
use granula::kernels::simd::{self, Candidates, LaneScratch, PairForcesMut, Records, Tally, Variant, Width};
use granula::kernels::vec3::Vec3;
use granula::internals::packing::{fcc_block, rng, uniform};
use granula::scene::Material;
use granula::world::pair_law;
use granula::{Scene, World};

/// CPU time consumed by the calling thread so far.
fn thread_cpu_time() -> Duration {
    #[repr(C)]
    struct Timespec {
        tv_sec: i64,
        tv_nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `clock_gettime` (POSIX, in the C library that std links on Linux) writes one
    // `struct timespec` (two 64-bit fields on x86-64 Linux, as declared) to the valid,
    // exclusively borrowed `t`, and nothing else.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    Duration::new(t.tv_sec as u64, t.tv_nsec as u32)
}

/// Criterion measurement: CPU time of the benchmarking thread, formatted like wall time.
struct ThreadTime(WallTime);

impl Measurement for ThreadTime {
    type Intermediate = Duration;
    type Value = Duration;
    fn start(&self) -> Duration {
        thread_cpu_time()
    }
    fn end(&self, start: Duration) -> Duration {
        thread_cpu_time() - start
    }
    fn add(&self, a: &Duration, b: &Duration) -> Duration {
        *a + *b
    }
    fn zero(&self) -> Duration {
        Duration::ZERO
    }
    fn to_f64(&self, v: &Duration) -> f64 {
        v.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        self.0.formatter()
    }
}

/// Particles, pair list and accumulation index of one packing, with springs loaded.
struct Stage {
    particles: Particles,
    first: Vec<u32>,
    second: Vec<u32>,
    laws: LawTable,
    springs: Vec<Vec3>,
    dt: f64,
}

/// `count` balls of `material` on an FCC lattice with the given gap and jitter (fractions of
/// R), with random velocities and spins; the pair list of the world built from it, and
/// springs loaded by 30 reference evaluations.
fn stage(count: usize, gap: f64, jitter: f64, material: Material) -> Stage {
    let r = 1e-3;
    let mut scene = Scene::new(1e-8, 1e-6, vec![material]);
    scene.skin = 1e-4;
    let mut g = rng(7);
    for c in fcc_block(count, r, gap, jitter, 1) {
        let v = [0.0; 3].map(|_| 2.0 * uniform(&mut g) - 1.0);
        let id = scene.add_particle(0, r, c, v);
        scene.particles[id].angular_velocity = [0.0; 3].map(|_| 2000.0 * uniform(&mut g) - 1000.0);
    }
    let world = World::new(&scene);
    let (first, second) = world.candidate_pairs();
    let (first, second) = (first.to_vec(), second.to_vec());
    let particles = world.particles.clone();
    let laws = LawTable { materials: 1, laws: vec![pair_law(&scene, 0, 0)] };
    let mut springs = vec![[0.0; 3]; first.len()];
    let mut out = PairForces::default();
    let mut contacts = 0;
    for _ in 0..30 {
        contacts = reference::pair_forces(&particles, &first, &second, &laws, &mut springs, scene.dt, &mut out).contacts;
    }
    eprintln!(
        "packing gap {gap}, jitter {jitter}, {}: {} balls, {} candidates ({:.2}/ball), {contacts} contacts ({:.1} %)",
        Variant::for_laws(&laws),
        particles.len(),
        first.len(),
        first.len() as f64 / particles.len() as f64,
        100.0 * contacts as f64 / first.len() as f64
    );
    Stage { particles, first, second, laws, springs, dt: scene.dt }
}

/// The SIMD stage as the world runs it: the records loaded, then the kernel over the list,
/// then the accumulation with one line per slot.
struct Simd {
    records: Records,
    lanes: LaneScratch,
    sums: simd::SumScratch,
}

impl Simd {
    fn run(&mut self, s: &mut Stage, variant: Variant, width: Width, out: &mut PairForces) -> StageTally {
        out.resize(s.first.len());
        self.records.load(&s.particles);
        let out = PairForcesMut::new(out);
        simd::pair_forces_variant(variant, width, Candidates::Listed, Tally::Energies, &self.records, &s.first, &s.second, &s.laws, &mut s.springs, s.dt, &mut self.lanes, out)
    }

    /// [`Self::run`] reading the particle columns (no records loaded), with the candidates
    /// scheduled as `candidates` says.
    fn run_on_columns(&mut self, s: &mut Stage, variant: Variant, width: Width, candidates: Candidates, tally: Tally, out: &mut PairForces) -> StageTally {
        out.resize(s.first.len());
        let out = PairForcesMut::new(out);
        simd::pair_forces_variant(variant, width, candidates, tally, &s.particles, &s.first, &s.second, &s.laws, &mut s.springs, s.dt, &mut self.lanes, out)
    }

    /// [`Self::run_on_columns`] as the `World` runs a packing of one size: found to be one
    /// (`simd::UniformSpheres::of`, a pass over the radii and masses, which the `World` makes
    /// once per step) and read with radii and masses splatted.
    fn run_uniform(&mut self, s: &mut Stage, variant: Variant, width: Width, candidates: Candidates, tally: Tally, out: &mut PairForces) -> StageTally {
        out.resize(s.first.len());
        let out = PairForcesMut::new(out);
        let uniform = simd::UniformSpheres::of(&s.particles).expect("the packing's balls have one size");
        simd::pair_forces_variant(variant, width, candidates, tally, uniform, &s.first, &s.second, &s.laws, &mut s.springs, s.dt, &mut self.lanes, out)
    }

    fn accumulate(&mut self, s: &mut Stage, out: &PairForces) {
        simd::scatter_pairs(&mut s.particles, &s.first, &s.second, out, &mut self.sums);
    }
}

fn pair_stage(c: &mut Criterion<ThreadTime>) {
    let mut simd = Simd { records: Records::default(), lanes: LaneScratch::default(), sums: simd::SumScratch::default() };
    for (name, gap, jitter) in [("compressed", -1e-4, 1e-5), ("mixed", 0.0, 1e-4), ("separated", 0.005, 0.002)] {
        let mut s = stage(12_250, gap, jitter, Material::steel());
        let narrowest = Variant::for_laws(&s.laws);
        let mut group = c.benchmark_group(format!("pair_stage_{name}"));
        group.throughput(Throughput::Elements(s.first.len() as u64));
        let mut out = PairForces::default();
        group.bench_function("reference", |b| {
            b.iter(|| {
                reference::pair_forces(&s.particles, &s.first, &s.second, &s.laws, &mut s.springs, s.dt, &mut out);
                reference::scatter_pairs(&mut s.particles, &s.first, &s.second, &out);
            })
        });
        let widths = [("simd_x4", Width::X4), ("simd_x8", Width::X8)];
        for (kname, width) in widths {
            group.bench_function(kname, |b| {
                b.iter(|| {
                    simd.run(&mut s, narrowest, width, &mut out);
                    simd.accumulate(&mut s, &out);
                })
            });
        }
        group.bench_function("reference_kernel", |b| {
            b.iter(|| reference::pair_forces(&s.particles, &s.first, &s.second, &s.laws, &mut s.springs, s.dt, &mut out))
        });
        for (kname, width) in widths {
            group.bench_function(format!("{kname}_columns"), |b| {
                b.iter(|| {
                    simd.run_on_columns(&mut s, narrowest, width, Candidates::Listed, Tally::Energies, &mut out);
                    simd.accumulate(&mut s, &out);
                })
            });
            group.bench_function(format!("{kname}_touching"), |b| {
                b.iter(|| {
                    simd.run_on_columns(&mut s, narrowest, width, Candidates::Touching, Tally::Energies, &mut out);
                    simd.accumulate(&mut s, &out);
                })
            });
            // The `World`'s configuration without the ledger: contacts counted, energies not summed.
            group.bench_function(format!("{kname}_touching_contacts"), |b| {
                b.iter(|| {
                    simd.run_on_columns(&mut s, narrowest, width, Candidates::Touching, Tally::Contacts, &mut out);
                    simd.accumulate(&mut s, &out);
                })
            });
            // The same on spheres of one size, as the `World` runs this packing.
            group.bench_function(format!("{kname}_touching_contacts_uniform"), |b| {
                b.iter(|| {
                    simd.run_uniform(&mut s, narrowest, width, Candidates::Touching, Tally::Contacts, &mut out);
                    simd.accumulate(&mut s, &out);
                })
            });
        }
        for (kname, width) in widths {
            group.bench_function(format!("{kname}_kernel"), |b| b.iter(|| simd.run(&mut s, narrowest, width, &mut out)));
            group.bench_function(format!("{kname}_columns_kernel"), |b| b.iter(|| simd.run_on_columns(&mut s, narrowest, width, Candidates::Listed, Tally::Energies, &mut out)));
            group.bench_function(format!("{kname}_touching_kernel"), |b| b.iter(|| simd.run_on_columns(&mut s, narrowest, width, Candidates::Touching, Tally::Energies, &mut out)));
            group.bench_function(format!("{kname}_touching_contacts_kernel"), |b| b.iter(|| simd.run_on_columns(&mut s, narrowest, width, Candidates::Touching, Tally::Contacts, &mut out)));
            group.bench_function(format!("{kname}_touching_contacts_uniform_kernel"), |b| b.iter(|| simd.run_uniform(&mut s, narrowest, width, Candidates::Touching, Tally::Contacts, &mut out)));
        }
        // The forces the accumulation entries sum, whichever entries a filter let run before.
        reference::pair_forces(&s.particles, &s.first, &s.second, &s.laws, &mut s.springs, s.dt, &mut out);
        group.bench_function("accumulate", |b| b.iter(|| simd.accumulate(&mut s, &out)));
        group.bench_function("reference_accumulate", |b| {
            b.iter(|| reference::scatter_pairs(&mut s.particles, &s.first, &s.second, &out))
        });
        if name == "compressed" {
            group.bench_function("records_load", |b| b.iter(|| simd.records.load(&s.particles)));
            group.bench_function("uniform_check", |b| b.iter(|| simd::UniformSpheres::of(&s.particles).is_some()));
        }
        if name == "separated" {
            let p = &s.particles;
            let horizons: Vec<f32> = s
                .first
                .iter()
                .zip(&s.second)
                .map(|(&i, &j)| {
                    let (i, j) = (i as usize, j as usize);
                    let r = [p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]];
                    horizon::stored_horizon(horizon::horizon(r[0] * r[0] + r[1] * r[1] + r[2] * r[2], p.radius[i] + p.radius[j], 0.0))
                })
                .collect();
            let (travel, speeds) = (vec![0.0; p.len()], vec![0.0f32; horizons.len()]);
            let mut awake = horizon::WokenLists::default();
            let mut wake_none = |b: &mut criterion::Bencher<'_, ThreadTime>| {
                b.iter(|| assert_eq!(horizon::wake(&travel, &s.first, &s.second, &horizons, &speeds, 1e-6, &mut awake), 0))
            };
            group.bench_function("horizon_wake", &mut wake_none);
            // Each form the test can take on this CPU: AVX-512 (where it has it) or AVX2
            // registers, the travels by hardware gathers (not on AMD's CPUs:
            // `horizon::hardware_gathers`) or one load per lane. The list and the travels are
            // in L2 here; the loads' advantage on AMD shows where they are not (the doc of
            // `horizon::hardware_gathers`).
            let registers: &[bool] = if simd::wide_registers() { &[true, false] } else { &[false] };
            let gathers: &[bool] = if horizon::hardware_gathers() { &[true, false] } else { &[false] };
            for &wide in registers {
                for &gather in gathers {
                    simd::allow_wide_registers(wide);
                    horizon::allow_hardware_gathers(gather);
                    let name = format!("horizon_wake_{}_{}", if wide { "avx512" } else { "avx2" }, if gather { "gathers" } else { "loads" });
                    group.bench_function(name, &mut wake_none);
                }
            }
            simd::allow_wide_registers(true);
            horizon::allow_hardware_gathers(true);
        }
        group.finish();
    }
}

/// The accumulation of every `m`-th candidate of the compressed packing's list (all in
/// contact) over its 12 250 slots, from 5.6 candidates per slot (`m = 1`) to 0.09
/// (`m = 64`): where `simd::scatter_pairs_range` changes from its frontier to its touched
/// bits (`simd::FRONTIER_SLOTS`), and what the late, scattered part of an impact costs.
fn accumulate_by_density(c: &mut Criterion<ThreadTime>) {
    let mut sums = simd::SumScratch::default();
    let mut s = stage(12_250, -1e-4, 1e-5, Material::steel());
    let mut group = c.benchmark_group("accumulate_by_density");
    for m in [1, 4, 16, 24, 32, 64] {
        let first: Vec<u32> = s.first.iter().step_by(m).copied().collect();
        let second: Vec<u32> = s.second.iter().step_by(m).copied().collect();
        let mut springs = vec![[0.0; 3]; first.len()];
        let mut out = PairForces::default();
        reference::pair_forces(&s.particles, &first, &second, &s.laws, &mut springs, s.dt, &mut out);
        group.throughput(Throughput::Elements(first.len() as u64));
        group.bench_function(format!("every_{m}"), |b| b.iter(|| simd::scatter_pairs(&mut s.particles, &first, &second, &out, &mut sums)));
    }
    group.finish();
}

fn law_by_size(c: &mut Criterion<ThreadTime>) {
    let mut simd = Simd { records: Records::default(), lanes: LaneScratch::default(), sums: simd::SumScratch::default() };
    let mut group = c.benchmark_group("law_by_size");
    for balls in [500, 4_000, 12_250, 50_000] {
        let mut s = stage(balls, -1e-4, 1e-5, Material::steel());
        let narrowest = Variant::for_laws(&s.laws);
        let mut out = PairForces::default();
        group.throughput(Throughput::Elements(s.first.len() as u64));
        group.bench_function(format!("balls_{balls}"), |b| b.iter(|| simd.run_on_columns(&mut s, narrowest, Width::X4, Candidates::Touching, Tally::Energies, &mut out)));
    }
    group.finish();
}

fn variants(c: &mut Criterion<ThreadTime>) {
    let mut simd = Simd { records: Records::default(), lanes: LaneScratch::default(), sums: simd::SumScratch::default() };
    let steel = Material::steel();
    let scenes = [
        ("steel", steel.clone()),
        ("frictionless", Material { friction: 0.0, ..steel.clone() }),
        ("elastic", Material { restitution: 1.0, ..steel.clone() }),
        ("frictionless_elastic", Material { friction: 0.0, restitution: 1.0, ..steel }),
    ];
    for (name, material) in scenes {
        let mut s = stage(12_250, -1e-4, 1e-5, material);
        let narrowest = Variant::for_laws(&s.laws);
        let mut chosen = vec![Variant::GENERAL, Variant { single_material: false, ..narrowest }, narrowest];
        chosen.dedup();
        let mut group = c.benchmark_group(format!("variants_{name}"));
        group.throughput(Throughput::Elements(s.first.len() as u64));
        let mut out = PairForces::default();
        group.bench_function("reference_kernel", |b| {
            b.iter(|| reference::pair_forces(&s.particles, &s.first, &s.second, &s.laws, &mut s.springs, s.dt, &mut out))
        });
        for (wname, width) in [("x4", Width::X4), ("x8", Width::X8)] {
            for &v in &chosen {
                group.bench_function(format!("{v}_{wname}"), |b| b.iter(|| simd.run(&mut s, v, width, &mut out)));
            }
        }
        group.finish();
    }
}

criterion_group! {
    name = benches;
    // No plots: criterion's plotting backend needs a system font, which a fresh machine may lack.
    config = Criterion::default().with_measurement(ThreadTime(WallTime)).without_plots();
    targets = pair_stage, accumulate_by_density, law_by_size, variants
}
criterion_main!(benches);
