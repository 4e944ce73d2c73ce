//! `granula pack` (issue 5, item 1): a shortened pack is deterministic and ends as a static
//! packing at 200 GPa; the committed default packing `assets/packing_400g.csv` meets the
//! limits of the issue (count, mass, overlap, containment, height, fraction), checked with
//! the scene's packing reader and measurements written here independently of
//! `granula::pack`. The full-size regeneration is `#[ignore]`d (minutes of CPU):
//! `cargo test --release --test pack -- --ignored`.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use granula::pack::{pack, write_packing, PackError, PackOptions, Packing};
use granula::scene::ParticleSpec;

/// The committed default packing.
fn committed() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/packing_400g.csv")
}

/// Reads a packing CSV with the reader scenes use.
fn read(path: &Path) -> Vec<ParticleSpec> {
    let mut balls = Vec::new();
    granula::internals::packing::read_csv(path, 0, 0, [0.0; 3], &mut balls).expect("readable packing");
    balls
}

/// Largest ball–ball overlap (m) by a cell grid of cells one diameter wide (every pair that
/// can touch is in the 27 cells around a ball), and the number of touching pairs.
fn largest_pair_overlap(balls: &[ParticleSpec]) -> (f64, usize) {
    let r_max = balls.iter().map(|b| b.radius).fold(0.0, f64::max);
    let h = 2.0 * r_max;
    let lo = [0, 1, 2].map(|d| balls.iter().map(|b| b.position[d]).fold(f64::INFINITY, f64::min));
    let cell = |p: [f64; 3]| [0, 1, 2].map(|d| ((p[d] - lo[d]) / h).floor() as i64);
    let mut grid: std::collections::BTreeMap<[i64; 3], Vec<usize>> = Default::default();
    for (k, b) in balls.iter().enumerate() {
        grid.entry(cell(b.position)).or_default().push(k);
    }
    let (mut worst, mut contacts) = (0.0f64, 0);
    for (i, b) in balls.iter().enumerate() {
        let c = cell(b.position);
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else { continue };
                    for &j in list.iter().filter(|&&j| j > i) {
                        let q = balls[j].position;
                        let d = ((b.position[0] - q[0]).powi(2) + (b.position[1] - q[1]).powi(2) + (b.position[2] - q[2]).powi(2)).sqrt();
                        let overlap = b.radius + balls[j].radius - d;
                        if overlap > 0.0 {
                            contacts += 1;
                            worst = worst.max(overlap);
                        }
                    }
                }
            }
        }
    }
    (worst, contacts)
}

/// Largest overlap (m) of a ball with the floor z = 0 or the cylinder of radius `rc`.
fn largest_wall_overlap(balls: &[ParticleSpec], rc: f64) -> f64 {
    balls
        .iter()
        .map(|b| {
            let rho = (b.position[0].powi(2) + b.position[1].powi(2)).sqrt();
            (b.radius - b.position[2]).max(rho + b.radius - rc)
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Fill height by a coarser, independent version of the documented rule: the fraction
/// profile in slabs of R/10 from each ball's exact spherical-segment volume
/// `π (R² u − u³/3)` between the slab faces, averaged over 2.1 R, and the highest height
/// where it is half its mean over the middle half of the column.
fn fill_height(balls: &[ParticleSpec], rc: f64) -> f64 {
    let r = balls[0].radius;
    let top = balls.iter().map(|b| b.position[2] + b.radius).fold(0.0, f64::max);
    let slab = r / 10.0;
    let n = (top / slab).ceil() as usize + 1;
    let mut v = vec![0.0; n];
    let segment = |u: f64| PI * (r * r * u - u * u * u / 3.0);
    for b in balls {
        let c = b.position[2];
        for (s, vs) in v.iter_mut().enumerate() {
            let (a, e) = ((s as f64 * slab).max(c - r), ((s + 1) as f64 * slab).min(c + r));
            if e > a {
                *vs += segment(e - c) - segment(a - c);
            }
        }
    }
    let phi: Vec<f64> = v.iter().map(|x| x / (PI * rc * rc * slab)).collect();
    let smooth: Vec<f64> = (0..n).map(|s| {
        let (a, e) = (s.saturating_sub(10), (s + 10).min(n - 1));
        phi[a..=e].iter().sum::<f64>() / 21.0
    }).collect();
    let z = |s: usize| (s as f64 + 0.5) * slab;
    let middle: Vec<f64> = (0..n).filter(|&s| z(s) >= 0.25 * top && z(s) <= 0.75 * top).map(|s| smooth[s]).collect();
    let half = 0.5 * middle.iter().sum::<f64>() / middle.len() as f64;
    let s = (0..n - 1).rev().find(|&s| smooth[s] >= half).expect("a profile");
    // Linear interpolation to the crossing between the two slab centres.
    z(s) + (smooth[s] - half) / (smooth[s] - smooth[s + 1]) * slab
}

/// A pack small enough for a test: 300 balls in a cylinder of radius 6 mm (a column about
/// 18 mm high), everything else as the benchmark's.
fn small() -> PackOptions {
    PackOptions { count: 300, container_radius: 6e-3, seed: 7, ..PackOptions::default() }
}

fn assert_static(p: &Packing, o: &PackOptions) {
    let r = &p.report;
    let balls: Vec<ParticleSpec> = p
        .positions
        .iter()
        .zip(&p.radii)
        .map(|(&position, &radius)| ParticleSpec { material: 0, radius, position, velocity: [0.0; 3], angular_velocity: [0.0; 3] })
        .collect();
    let (pair, contacts) = largest_pair_overlap(&balls);
    let wall = largest_wall_overlap(&balls, o.container_radius);
    assert!(pair <= 1e-4 * o.radius && wall <= 1e-4 * o.radius, "overlaps {pair:e} m, {wall:e} m");
    assert!(pair > 0.0 && contacts > balls.len(), "a packing under its weight touches: {contacts} contacts");
    assert_eq!(r.max_pair_overlap_over_radius, pair / o.radius);
    assert!(r.kinetic_energy <= r.kinetic_threshold, "{} J > {} J", r.kinetic_energy, r.kinetic_threshold);
    assert_eq!(r.kinetic_threshold, o.kinetic_ratio * o.reference_energy());
    assert!(r.max_unbalanced_force <= o.force_tolerance);
}

#[test]
fn shortened_pack_is_deterministic_and_static() {
    let o = small();
    let a = pack(&o, &mut |_| {}).expect("pack");
    let b = pack(&PackOptions { threads: 2, ..o.clone() }, &mut |_| {}).expect("pack");
    // Bitwise: every coordinate, and every measured value except the wall-clock times.
    let bits = |p: &Packing| p.positions.iter().flat_map(|c| c.map(f64::to_bits)).collect::<Vec<_>>();
    assert_eq!(bits(&a), bits(&b));
    let steps = |p: &Packing| p.report.phases.iter().map(|q| (q.steps, q.residual.to_bits())).collect::<Vec<_>>();
    assert_eq!(steps(&a), steps(&b));
    assert_eq!(a.report.fill_height.to_bits(), b.report.fill_height.to_bits());
    assert_static(&a, &o);

    // The written file: byte-identical for both runs, and read back exactly.
    let dir = std::env::temp_dir().join(format!("granula-pack-test-{}", std::process::id()));
    let (fa, fb) = (dir.join("a.csv"), dir.join("b.csv"));
    write_packing(&fa, &a).expect("write");
    write_packing(&fb, &b).expect("write");
    assert_eq!(std::fs::read(&fa).expect("a"), std::fs::read(&fb).expect("b"));
    let back = read(&fa);
    assert_eq!(back.len(), o.count);
    for (ball, p) in back.iter().zip(&a.positions) {
        assert_eq!(ball.position.map(f64::to_bits), p.map(f64::to_bits));
        assert_eq!(ball.radius, o.radius);
    }
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("a.json")).expect("json")).expect("valid json");
    assert_eq!(json["report"]["count"], 300);
    assert_eq!(json["options"]["seed"], 7);
    assert!(!dir.join("a.csv.tmp").exists());
    std::fs::remove_dir_all(&dir).ok();

    // Another seed gives another packing.
    let c = pack(&PackOptions { seed: 8, ..o.clone() }, &mut |_| {}).expect("pack");
    assert_ne!(bits(&a), bits(&c));
}

#[test]
fn bad_options_name_the_field() {
    let cases: [(PackOptions, &str); 5] = [
        (PackOptions { count: 0, ..PackOptions::default() }, "count"),
        (PackOptions { radius: -1.0, ..PackOptions::default() }, "radius"),
        (PackOptions { container_radius: 1.5e-3, ..PackOptions::default() }, "container_radius"),
        (PackOptions { initial_fraction: 0.5, ..PackOptions::default() }, "initial_fraction"),
        (PackOptions { restitution: f64::NAN, ..PackOptions::default() }, "restitution"),
    ];
    for (o, field) in cases {
        match pack(&o, &mut |_| panic!("no progress before validation")) {
            Err(PackError::Option { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{field}: expected an option error, got {:?}", other.map(|p| p.report)),
        }
    }
}

#[test]
fn committed_packing_meets_the_limits() {
    let o = PackOptions::default();
    let balls = read(&committed());
    assert_eq!(balls.len(), 12_243);
    assert!(balls.iter().all(|b| b.radius == 1e-3));
    let mass: f64 = balls.iter().map(|b| 4.0 / 3.0 * PI * b.radius.powi(3) * 7800.0).sum();
    assert!((mass - 0.4).abs() <= 0.4e-3, "mass {mass} kg");

    let (pair, contacts) = largest_pair_overlap(&balls);
    let wall = largest_wall_overlap(&balls, o.container_radius);
    println!("largest overlap: ball-ball {:.3e} R, ball-wall {:.3e} R; {contacts} contacts", pair / 1e-3, wall / 1e-3);
    assert!(pair <= 1e-4 * 1e-3, "ball-ball overlap {pair:e} m");
    assert!(wall <= 1e-4 * 1e-3, "ball-wall overlap {wall:e} m");
    // All balls inside the container (up to the allowed wall overlap) and touching others.
    assert!(balls.iter().all(|b| b.position[2] > 0.0 && b.position[0].hypot(b.position[1]) < o.container_radius));
    assert!(contacts > 2 * balls.len(), "{contacts} contacts");

    let h = fill_height(&balls, o.container_radius);
    let fraction = mass / (7800.0 * PI * o.container_radius.powi(2) * h);
    println!("fill height {:.3} mm, volume fraction {fraction:.4}", h * 1e3);
    assert!((0.034..=0.036).contains(&h), "fill height {h} m");
    assert!((0.62..=0.64).contains(&fraction), "volume fraction {fraction}");

    // The JSON report next to it says the same and states the rest threshold.
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(committed().with_extension("json")).expect("json report")).expect("valid json");
    let report = &json["report"];
    assert_eq!(report["count"], 12_243);
    // The same rule at a coarser resolution: within a tenth of a millimetre.
    assert!((report["fill_height"].as_f64().expect("h") - h).abs() < 0.1e-3);
    assert!(report["kinetic_energy"].as_f64().expect("ke") <= report["kinetic_threshold"].as_f64().expect("threshold"));
    assert!(report["max_overlap_over_radius"].as_f64().expect("overlap") <= 1e-4);
}

/// Regenerates the default packing and compares it with the committed file byte for byte.
#[test]
#[ignore = "minutes of CPU: cargo test --release --test pack -- --ignored"]
fn pack_regenerates_the_committed_packing() {
    let packing = pack(&PackOptions::default(), &mut |_| {}).expect("pack");
    let dir = std::env::temp_dir().join(format!("granula-pack-full-{}", std::process::id()));
    let path = dir.join("packing_400g.csv");
    write_packing(&path, &packing).expect("write");
    let same = std::fs::read(&path).expect("new") == std::fs::read(committed()).expect("committed");
    std::fs::remove_dir_all(&dir).ok();
    assert!(same, "the regenerated packing differs from assets/packing_400g.csv");
}

/// Issue 9: a pack interrupted in every kind of phase (after the placement, within the pour,
/// within a separation, within both settlings), with periodic checkpoints on the way, and
/// resumed from its checkpoint each time (1 and 2 threads alternately) forms the packing of
/// the uninterrupted pack, bit for bit, with the same phases.
#[test]
fn a_pack_interrupted_in_every_phase_and_resumed_is_bitwise_the_straight_pack() {
    use granula::pack::{pack_with, resume, PackControl, PackPhase, PackProgress};
    use std::sync::atomic::{AtomicBool, Ordering};
    let o = small();
    let straight = pack(&o, &mut |_| {}).expect("pack");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("pack-resume");
    std::fs::create_dir_all(&dir).expect("dir");
    let checkpoint = dir.join("packing.checkpoint.bin");
    let _ = std::fs::remove_file(&checkpoint);
    // Where each piece is interrupted (the flag is raised from the progress report).
    let stops: [fn(&PackProgress) -> bool; 5] = [
        |p| p.phase == PackPhase::Placement && p.finished,
        |p| p.phase == PackPhase::Pour && p.done >= 500,
        |p| p.phase == PackPhase::Separation(1),
        |p| p.phase == PackPhase::Settle(1) && p.done >= 200,
        |p| p.phase == PackPhase::Settle(2) && p.done >= 100,
    ];
    let mut halts = Vec::new();
    let mut piece = 0;
    let packing = loop {
        let flag = AtomicBool::new(false);
        let control = PackControl { checkpoint: Some(&checkpoint), packing: None, checkpoint_every: Some(2e-3), interrupt: Some(&flag) };
        let stop = stops.get(piece).copied();
        let mut progress = |p: PackProgress| {
            if stop.is_some_and(|f| f(&p)) {
                flag.store(true, Ordering::Relaxed);
            }
        };
        let result = if piece == 0 {
            pack_with(&o, &control, &mut progress)
        } else {
            resume(&checkpoint, 1 + piece % 2, &control, &mut progress).map(|(p, _)| p)
        };
        match result {
            Err(PackError::Halted { at, .. }) => halts.push(at),
            other => break other.expect("the last piece finishes"),
        }
        piece += 1;
    };
    assert_eq!(halts.len(), stops.len(), "every piece stops where asked: {halts:?}");
    assert!(halts[0].contains("after the placement") && halts[2].contains("separation") && halts[2].contains("sweep 1"), "{halts:?}");
    let bits = |p: &Packing| p.positions.iter().flat_map(|c| c.map(f64::to_bits)).collect::<Vec<_>>();
    assert_eq!(bits(&packing), bits(&straight), "the resumed pack differs");
    let phases = |p: &Packing| p.report.phases.iter().map(|q| (q.phase, q.steps, q.residual.to_bits(), q.max_speed.to_bits())).collect::<Vec<_>>();
    assert_eq!(phases(&packing), phases(&straight));
    assert_eq!(packing.report.fill_height.to_bits(), straight.report.fill_height.to_bits());
}

/// Random sequential addition written out plainly (every earlier ball tested): the balls and
/// the tries of `granula::pack`'s placement (its module docs, step 1), with the same
/// generator, the same draws and the same distance test.
fn sequential_addition(o: &PackOptions) -> (Vec<[f64; 3]>, u64) {
    let r = o.radius;
    let gap = granula::pack::PLACEMENT_GAP * r;
    let rho_max = o.container_radius - r - gap;
    let (z_lo, z_hi) = (r + gap, (o.initial_height() - r).max(r + gap));
    let d_min2 = (2.0 * r + gap) * (2.0 * r + gap);
    let mut g = granula::internals::packing::rng(o.seed);
    let uniform = granula::internals::packing::uniform;
    let (mut out, mut tries): (Vec<[f64; 3]>, u64) = (Vec::new(), 0);
    while out.len() < o.count {
        tries += 1;
        let x = (2.0 * uniform(&mut g) - 1.0) * rho_max;
        let y = (2.0 * uniform(&mut g) - 1.0) * rho_max;
        let z = z_lo + uniform(&mut g) * (z_hi - z_lo);
        if x * x + y * y > rho_max * rho_max {
            continue;
        }
        if out.iter().any(|q| (x - q[0]).powi(2) + (y - q[1]).powi(2) + (z - q[2]).powi(2) < d_min2) {
            continue;
        }
        out.push([x, y, z]);
    }
    (out, tries)
}

/// Issue 34: the placement, which finds its conflicts with the project's neighbour search in
/// batches of tries, is the sequential addition bit for bit, with as many tries: for the
/// test pack and for a dense cloud (initial fraction 0.3, where most tries fail and the
/// batches grow), read from the checkpoint of a pack stopped after its placement.
#[test]
fn the_placement_is_the_sequential_addition_bit_for_bit() {
    use granula::internals::checkpoint::Decoder;
    use granula::pack::{pack_with, PackControl, PackPhase};
    use std::sync::atomic::{AtomicBool, Ordering};
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("pack-placement");
    std::fs::create_dir_all(&dir).expect("dir");
    let dense = PackOptions { count: 2000, initial_fraction: 0.3, seed: 11, ..PackOptions::default() };
    for (k, o) in [small(), dense].into_iter().enumerate() {
        let checkpoint = dir.join(format!("placement{k}.checkpoint.bin"));
        let flag = AtomicBool::new(false);
        let control = PackControl { checkpoint: Some(&checkpoint), packing: None, checkpoint_every: None, interrupt: Some(&flag) };
        let halted = pack_with(&o, &control, &mut |p| {
            if p.phase == PackPhase::Placement && p.finished {
                flag.store(true, Ordering::Relaxed);
            }
        });
        assert!(matches!(halted, Err(PackError::Halted { .. })), "{:?}", halted.map(|p| p.report));
        // The pack's job section: kind, options, packing file, phases done (each: code, stage,
        // steps and ten numbers), then the positions (the layout of src/pack/job.rs).
        let bytes = std::fs::read(&checkpoint).expect("checkpoint");
        let opened = granula::internals::checkpoint::open(&bytes, &checkpoint).expect("a checkpoint");
        let mut d = Decoder::new(opened.job);
        granula::internals::job::expect_kind(&mut d, granula::internals::job::JobKind::Pack).expect("a pack");
        d.bytes().expect("options");
        d.str().expect("packing file");
        assert_eq!(d.u64().expect("phases done"), 1);
        let (code, _stage, tries) = (d.u64().expect("code"), d.u64().expect("stage"), d.u64().expect("tries"));
        assert_eq!(code, 0, "the placement");
        for _ in 0..10 {
            d.f64().expect("report");
        }
        let placed = d.vec3s().expect("positions");
        let (expected, expected_tries) = sequential_addition(&o);
        assert_eq!(tries, expected_tries, "tries");
        assert_eq!(placed.len(), o.count);
        let bits = |v: &[[f64; 3]]| v.iter().flat_map(|c| c.map(f64::to_bits)).collect::<Vec<_>>();
        assert!(bits(&placed) == bits(&expected), "the placed balls differ from the sequential addition's");
        let _ = std::fs::remove_file(&checkpoint);
    }
}

/// Issue 34: `measure`, which finds its pairs with the project's neighbour search, counts
/// the touching pairs and finds the largest overlaps of every pair tested, here balls of
/// radii from 0.5 to 1.5 mm thrown into a box and overlapping freely (a contact at up to
/// 2 R_max, so the search's reach is the largest radius's).
#[test]
fn measure_finds_every_overlap_of_a_polydisperse_cloud() {
    let mut g = granula::internals::packing::rng(5);
    let mut u = || granula::internals::packing::uniform(&mut g);
    let n = 600;
    let (mut positions, mut radii) = (Vec::new(), Vec::new());
    for _ in 0..n {
        positions.push([(2.0 * u() - 1.0) * 8e-3, (2.0 * u() - 1.0) * 8e-3, u() * 16e-3]);
        radii.push(0.5e-3 + u() * 1e-3);
    }
    let m = granula::pack::measure(&positions, &radii, 10e-3, 7800.0);
    let (mut pair, mut contacts) = (0.0f64, 0);
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (positions[i], positions[j]);
            let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            let overlap = radii[i] + radii[j] - d;
            if overlap > 0.0 {
                contacts += 1;
                pair = pair.max(overlap);
            }
        }
    }
    assert!(contacts > n, "a dense cloud: {contacts} contacts");
    assert_eq!(m.contacts, contacts);
    assert_eq!(m.max_pair_overlap.to_bits(), pair.to_bits());
}

/// Issue 34: a packing file that cannot be put in place (a directory stands at its name)
/// fails naming it, and leaves no temporary file; the next write succeeds.
#[test]
fn a_failed_packing_write_names_the_file_and_leaves_no_temporary() {
    let o = PackOptions { count: 40, container_radius: 4e-3, seed: 3, ..PackOptions::default() };
    let p = pack(&o, &mut |_| {}).expect("pack");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("pack-write-fail");
    let _ = std::fs::remove_dir_all(&dir);
    let path = dir.join("p.csv");
    std::fs::create_dir_all(path.join("in the way")).expect("blocking dir");
    match write_packing(&path, &p) {
        Err(e @ PackError::Io { .. }) => assert!(e.to_string().contains("cannot write") && e.to_string().contains("p.csv"), "{e}"),
        other => panic!("expected an I/O error, got {other:?}"),
    }
    assert!(!dir.join("p.csv.tmp").exists(), "a temporary file is left");
    std::fs::remove_dir_all(&path).expect("unblock");
    write_packing(&path, &p).expect("write");
    assert_eq!(read(&path).len(), o.count);
    assert!(!dir.join("p.csv.tmp").exists() && !dir.join("p.json.tmp").exists());
}
