//! The LIGGGHTS side-by-side tooling (`granula-peers liggghts`, benches/peers/liggghts): deck
//! and data generation, the rod STL meshes, the log parser and the force-curve metrics. None
//! of these need LIGGGHTS; the tests that run it are `#[ignore]`d
//! (`cargo test --release -p granula-peers --test peers -- --ignored`).

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use granula::internals::force_curve::{self, block_average, impulse, metrics};
use granula::kernels::vec3::{cross, dot, norm, sub};
use granula_peers::liggghts::{self, files, Aim, DeckSettings};
use granula::scene::ParticleSpec;
use granula::internals::stl::{self, RodGeometry};

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("granula_peers_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn rod() -> RodGeometry {
    RodGeometry { tip: [0.0, 0.0, 7.35e-3], axis: [0.0, 0.0, 1.0], radius: 0.01, length: 0.05 }
}

fn settings(steps: u64) -> DeckSettings {
    DeckSettings {
        dt: 1e-8,
        steps,
        skin: 1e-4,
        youngs_modulus: 200e9,
        poisson_ratio: 0.3,
        density: 7800.0,
        restitution: 0.9,
        friction: 0.3,
        rod: rod(),
        head_cell: 0.2e-3,
        shaft_cell: 2e-3,
        curvature_deg: None,
        thermo_every: 1000,
        travel: 160.0 * steps as f64 * 1e-8,
        title: "test".into(),
    }
}

/// A few balls with awkward coordinates (no short decimal form) and varied radii.
fn tiny_packing() -> Vec<ParticleSpec> {
    (0..7)
        .map(|k| {
            let k = k as f64;
            ParticleSpec {
                material: 0,
                radius: 1e-3 * (1.0 + 0.01 * k) / 3.0 * 3.0,
                position: [0.1 * k / 3.0 * 1e-2, -0.7e-3 * k.sqrt(), 1e-3 + 2.1e-3 * k / 7.0],
                velocity: [0.0, 1e-3 * k / 9.0, 160.0],
                angular_velocity: [0.0; 3],
            }
        })
        .collect()
}

#[test]
fn deck_has_every_required_command_and_the_balls_exactly() {
    let dir = tmp_dir("deck");
    let balls = tiny_packing();
    let s = settings(20_000);
    let case = liggghts::write_case(&dir, &balls, &s).unwrap();
    assert_eq!(case.atoms, balls.len());
    let deck = std::fs::read_to_string(dir.join(files::DECK)).unwrap();
    let required = [
        "atom_style granular",
        "boundary f f f",
        "newton off",
        "communicate single vel yes",
        "units si",
        "read_data data.balls",
        "neighbor 1e-4 bin",
        "neigh_modify delay 0",
        "hard_particles yes",
        "fix m1 all property/global youngsModulus peratomtype 2e11 2e11",
        "fix m2 all property/global poissonsRatio peratomtype 3e-1 3e-1",
        "fix m3 all property/global coefficientRestitution peratomtypepair 2 9e-1 9e-1 9e-1 9e-1",
        "fix m4 all property/global coefficientFriction peratomtypepair 2 3e-1 3e-1 3e-1 3e-1",
        "pair_style gran model hertz tangential history limitForce on",
        "pair_coeff * *",
        "timestep 1e-8",
        "fix head all mesh/surface/stress file head.stl type 2 scale 0.001",
        "fix shaft all mesh/surface/stress file shaft.stl type 2 scale 0.001",
        "fix walls all wall/gran model hertz tangential history mesh n_meshes 2 meshes head shaft limitForce on",
        "fix integr all nve/sphere",
        "fix ts all check/timestep/gran 1000 0.2 0.2",
        "variable hz equal f_head[3]",
        "variable sz equal f_shaft[3]",
        "fix out all print 1 \"${n} ${hx} ${hy} ${hz} ${sx} ${sy} ${sz}\" file forces.txt",
        "thermo 1000",
        "thermo_modify lost ignore norm no",
        "run 20000",
    ];
    let lines: Vec<&str> = deck.lines().collect();
    let at = |cmd: &str| lines.iter().position(|l| l.starts_with(cmd)).unwrap_or_else(|| panic!("deck lacks `{cmd}`:\n{deck}"));
    for cmd in required {
        at(cmd);
    }
    // Order constraints LIGGGHTS imposes: hard_particles before the material, the meshes
    // before the wall, read_data before the neighbour settings, run last.
    assert!(at("hard_particles yes") < at("fix m1 "));
    assert!(at("fix shaft ") < at("fix walls "));
    assert!(at("read_data") < at("neighbor "));
    assert!(at("run ") == lines.len() - 1);
    // With a curvature it is on both meshes.
    let mut s2 = s.clone();
    s2.curvature_deg = Some(2.0);
    let d2 = liggghts::deck_text(&s2, balls.len());
    assert_eq!(d2.matches("scale 0.001 curvature 2e0").count(), 2);

    // The data file: atom count, and every number reads back to the same bits.
    let data = std::fs::read_to_string(dir.join(files::DATA)).unwrap();
    assert!(data.lines().any(|l| l.trim() == format!("{} atoms", balls.len())));
    assert!(data.lines().any(|l| l.trim() == "2 atom types"));
    let section = |name: &str| -> Vec<Vec<f64>> {
        let mut it = data.lines().skip_while(|l| l.trim() != name).skip(1);
        let _blank = it.next();
        it.take_while(|l| !l.trim().is_empty()).map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect()).collect()
    };
    let atoms = section("Atoms");
    let vels = section("Velocities");
    assert_eq!(atoms.len(), balls.len());
    assert_eq!(vels.len(), balls.len());
    let (lo, hi) = liggghts::simulation_box(&balls, &s);
    for (k, b) in balls.iter().enumerate() {
        let a = &atoms[k];
        assert_eq!(a[0], (k + 1) as f64);
        assert_eq!(a[1], 1.0, "balls are type 1");
        assert_eq!(a[2].to_bits(), (2.0 * b.radius).to_bits());
        assert_eq!(a[3], 7800.0);
        for d in 0..3 {
            assert_eq!(a[4 + d].to_bits(), b.position[d].to_bits());
            assert_eq!(vels[k][1 + d].to_bits(), b.velocity[d].to_bits());
            assert!(lo[d] < b.position[d] - b.radius && b.position[d] + b.radius < hi[d]);
        }
    }
    // The box holds the whole rod (LIGGGHTS refuses mesh elements outside it).
    for t in case.mesh.head.iter().chain(&case.mesh.shaft) {
        for p in t {
            for d in 0..3 {
                assert!(lo[d] < p[d] && p[d] < hi[d]);
            }
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn deck_reproduces_a_granula_impact_run_from_its_summary() {
    // A fake `granula impact` output on the small packing, as the contract describes it.
    let dir = tmp_dir("fake_run");
    let packing = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/rod_packing.csv");
    let options = granula::impact::ImpactOptions {
        packing: packing.clone(),
        dt: Some(1e-8),
        t_end: 2e-7,
        ..Default::default()
    };
    let (scene, rod) = granula::impact::scene(&options).unwrap();
    let summary = serde_json::json!({
        "dt": 1e-8, "t_end": 2e-7, "steps": 20, "particles": scene.particles.len(),
        "velocity": 160.0, "restitution": 0.9, "friction": 0.3, "damping": "paper", "skin": scene.skin,
        "rod": { "tip": rod.tip, "axis": rod.axis, "radius": rod.radius, "length": rod.length },
        "material": { "youngs_modulus": 200e9, "poisson_ratio": 0.3, "density": 7800.0 },
        "packing": packing, "first_contact_time_s": 3e-8, "wall_seconds": 0.5,
        "phase_seconds": { "pair_forces": 0.1, "accumulate": 0.05, "wall_forces": 0.1, "neighbour": 0.1, "integrate": 0.1 },
    });
    std::fs::write(dir.join("summary.json"), serde_json::to_string(&summary).unwrap()).unwrap();
    let mut csv = String::from("time_us,head_force_N,shaft_force_N\n");
    for k in 0..18 {
        csv += &format!("{},{},0\n", k as f64 * 0.01, if k == 0 { 0.0 } else { 10.0 * k as f64 });
    }
    std::fs::write(dir.join("head_force.csv"), csv).unwrap();

    let g = liggghts::read_granula(&dir).unwrap();
    assert_eq!(g.first_contact_step, 3);
    let (s2, rod2) = liggghts::granula_scene(&g, &dir).unwrap();
    assert_eq!(s2.particles.len(), 356);
    assert_eq!(rod2, rod);
    let settings = liggghts::impact_settings(&s2, &rod2, liggghts::HEAD_CELL, liggghts::SHAFT_CELL, None);
    assert_eq!(settings.steps, 20);
    assert_eq!(settings.dt, 1e-8);
    assert_eq!(settings.restitution, 0.9);
    assert_eq!(settings.friction, 0.3);
    assert_eq!(settings.skin, scene.skin);
    let work = dir.join("liggghts");
    let case = liggghts::write_case(&work, &s2.particles, &settings).unwrap();
    assert_eq!(case.atoms, 356);
    let data = std::fs::read_to_string(work.join(files::DATA)).unwrap();
    assert!(data.contains("\n356 atoms\n"));
    // Every ball moves at 160 m/s along the axis.
    assert!(data.lines().filter(|l| l.ends_with(" 0e0 0e0 1.6e2 0e0 0e0 0e0")).count() == 356);

    // A mismatching summary is refused.
    let mut bad = summary.clone();
    bad["particles"] = serde_json::json!(355);
    std::fs::write(dir.join("summary.json"), serde_json::to_string(&bad).unwrap()).unwrap();
    let g = liggghts::read_granula(&dir).unwrap();
    assert!(liggghts::granula_scene(&g, &dir).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Edges keyed by their two vertices' bits (order-free), with their triangle counts.
fn edge_counts(tris: &[stl::Triangle]) -> HashMap<[[u64; 3]; 2], usize> {
    let key = |p: [f64; 3]| [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()];
    let mut m = HashMap::new();
    for t in tris {
        for k in 0..3 {
            let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
            let e = if a < b { [a, b] } else { [b, a] };
            *m.entry(e).or_insert(0) += 1;
        }
    }
    m
}

#[test]
fn head_mesh_is_on_the_sphere_with_0_2_mm_cells_and_closed_with_the_shaft() {
    let r = rod();
    let mesh = stl::rod_mesh(&r, 0.2e-3, 2e-3).unwrap();
    let c = r.head_centre();
    // Facet count: the pole fan plus n_k + n_{k+1} per strip, rings as documented.
    let k_rings = mesh.head_rings;
    assert_eq!(k_rings, ((std::f64::consts::FRAC_PI_2 * 0.01) / (0.2e-3 * 3f64.sqrt() / 2.0)).ceil() as usize);
    let n = |k: usize| -> usize {
        let s = if k == k_rings { 1.0 } else { (k as f64 * std::f64::consts::FRAC_PI_2 / k_rings as f64).sin() };
        ((2.0 * std::f64::consts::PI * 0.01 * s / 0.2e-3).round() as usize).max(6)
    };
    let expected: usize = n(1) + (1..k_rings).map(|k| n(k) + n(k + 1)).sum::<usize>();
    assert_eq!(mesh.head.len(), expected);
    assert_eq!(mesh.rim_points, n(k_rings));
    assert_eq!(mesh.shaft.len(), 2 * mesh.rim_points * 20);
    assert!(mesh.head.len() > 30_000 && mesh.head.len() < 45_000, "{} facets", mesh.head.len());

    // Every head vertex on the sphere, on the head side; edges about 0.2 mm; facing outwards;
    // no sliver (LIGGGHTS refuses a curvature larger than any facet angle).
    let (mut max_edge, mut sum_edge, mut edges, mut min_angle) = (0.0f64, 0.0, 0usize, 180.0f64);
    for t in &mesh.head {
        for p in t {
            let d = norm(sub(*p, c));
            assert!(((d - 0.01) / 0.01).abs() <= 1e-12, "vertex {p:?} at {d}");
            assert!(p[2] <= c[2] + 1e-15);
        }
        for k in 0..3 {
            let (a, b, o) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let l = norm(sub(a, b));
            max_edge = max_edge.max(l);
            sum_edge += l;
            edges += 1;
            let (u, v) = (sub(b, a), sub(o, a));
            min_angle = min_angle.min((dot(u, v) / (norm(u) * norm(v))).clamp(-1.0, 1.0).acos().to_degrees());
        }
        let nrm = cross(sub(t[1], t[0]), sub(t[2], t[0]));
        let centroid = [(t[0][0] + t[1][0] + t[2][0]) / 3.0, (t[0][1] + t[1][1] + t[2][1]) / 3.0, (t[0][2] + t[1][2] + t[2][2]) / 3.0];
        assert!(dot(nrm, sub(centroid, c)) > 0.0, "inward facet");
    }
    let mean_edge = sum_edge / edges as f64;
    // Ring-based: an edge across a strip where the two rings' points are out of phase is
    // up to sqrt(spacing² + h²) = 1.32 h long.
    assert!(max_edge <= 0.27e-3, "max edge {max_edge}");
    assert!((mean_edge - 0.2e-3).abs() < 0.01e-3, "mean edge {mean_edge}");
    assert!(min_angle > 25.0, "smallest facet angle {min_angle}°");
    println!("head: {} facets, {} rings, edges mean {:.4} mm max {:.4} mm, smallest angle {:.1}°", mesh.head.len(), k_rings, mean_edge * 1e3, max_edge * 1e3, min_angle);

    // The head alone: every edge twice except the rim's; head + shaft: every edge twice
    // except the shaft's open far end.
    let head_edges = edge_counts(&mesh.head);
    let open: Vec<_> = head_edges.iter().filter(|(_, &n)| n != 2).collect();
    assert_eq!(open.len(), mesh.rim_points);
    assert!(open.iter().all(|(_, &n)| n == 1));
    let all: Vec<_> = mesh.head.iter().chain(&mesh.shaft).copied().collect();
    let far = mesh.shaft.iter().flatten().map(|p| p[2]).fold(f64::NEG_INFINITY, f64::max);
    assert!((far - (r.tip[2] + r.length)).abs() < 1e-15);
    for (e, n) in edge_counts(&all) {
        let z = [f64::from_bits(e[0][2]), f64::from_bits(e[1][2])];
        if z[0] == far && z[1] == far {
            assert_eq!(n, 1);
        } else {
            assert_eq!(n, 2, "edge at z = {z:?} used {n} times");
        }
    }
    // Shaft vertices on the cylinder.
    for t in &mesh.shaft {
        for p in t {
            let rho = (p[0] * p[0] + p[1] * p[1]).sqrt();
            assert!(((rho - 0.01) / 0.01).abs() <= 1e-12);
            assert!(p[2] >= c[2] && p[2] <= far);
        }
    }

    // Written in mm and read back in m: still on the sphere.
    let dir = tmp_dir("stl");
    let path = dir.join("head.stl");
    stl::write_ascii(&path, "head", &mesh.head, 1e-3).unwrap();
    let back = stl::read_ascii(&path, 1e-3).unwrap();
    assert_eq!(back.len(), mesh.head.len());
    for t in &back {
        for p in t {
            assert!(((norm(sub(*p, c)) - 0.01) / 0.01).abs() <= 1e-12);
        }
    }
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.starts_with("solid head\n") && text.ends_with("endsolid head\n"));
    assert_eq!(text.matches("facet normal").count(), mesh.head.len());
    assert!(!dir.join("head.stl.tmp").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn mesh_along_any_axis_and_bad_input() {
    let r = RodGeometry { tip: [1.0, 2.0, 3.0], axis: [1.0, -2.0, 0.5], radius: 0.01, length: 0.03 };
    let mesh = stl::rod_mesh(&r, 0.5e-3, 5e-3).unwrap();
    let c = r.head_centre();
    let a = r.unit_axis();
    for t in &mesh.head {
        for p in t {
            assert!(((norm(sub(*p, c)) - 0.01) / 0.01).abs() <= 1e-12);
            assert!(dot(sub(*p, c), a) <= 1e-15);
        }
    }
    assert!(stl::rod_mesh(&RodGeometry { axis: [0.0; 3], ..r }, 0.2e-3, 2e-3).is_err());
    assert!(stl::rod_mesh(&RodGeometry { length: 0.005, ..r }, 0.2e-3, 2e-3).is_err());
    assert!(stl::rod_mesh(&r, 0.0, 2e-3).is_err());
    assert!(stl::rod_mesh(&r, f64::NAN, 2e-3).is_err());
    assert!(stl::rod_mesh(&r, 0.2e-3, -1.0).is_err());
}

#[test]
fn log_parser_reads_a_real_liggghts_3_8_timing_table() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/liggghts_3.8_log_tail.txt")).unwrap();
    let t = liggghts::parse_log(&text).unwrap();
    println!("{t:?}");
    assert_eq!(t.procs, 1);
    assert!(t.steps > 0 && t.atoms > 0);
    assert!(t.loop_time > 0.0 && t.pair > 0.0 && t.neigh > 0.0 && t.other > 0.0);
    let sum = t.pair + t.neigh + t.comm + t.output + t.modify + t.other;
    assert!((sum - t.loop_time).abs() < 1e-3 * t.loop_time + 1e-4, "sections {sum} vs loop {}", t.loop_time);

    // The newer table layout of LAMMPS-derived codes.
    let table = "Loop time of 12.5 on 1 procs for 1000 steps with 4000 atoms\n\n\
        MPI task timing breakdown:\nSection |  min time  |  avg time  |  max time  |%varavg| %total\n\
        ---------------------------------------------------------------\n\
        Pair    | 8.1        | 8.2        | 8.3        |   0.0 | 65.60\n\
        Neigh   | 1.0        | 1.0        | 1.0        |   0.0 |  8.00\n\
        Comm    | 0.1        | 0.1        | 0.1        |   0.0 |  0.80\n\
        Output  | 0.01       | 0.01       | 0.01       |   0.0 |  0.08\n\
        Modify  | 3.0        | 3.0        | 3.0        |   0.0 | 24.00\n\
        Other   |            | 0.19       |            |       |  1.52\n";
    let t = liggghts::parse_log(table).unwrap();
    assert_eq!((t.loop_time, t.procs, t.steps, t.atoms), (12.5, 1, 1000, 4000));
    assert_eq!((t.pair, t.neigh, t.comm, t.output, t.modify, t.other), (8.2, 1.0, 0.1, 0.01, 3.0, 0.19));
    // An unfinished run has no table.
    assert!(liggghts::parse_log("Step Atoms\n0 1\n").is_err());
}

#[test]
fn forces_file_and_time_origin() {
    let text = "# step head_fx head_fy head_fz shaft_fx shaft_fy shaft_fz\n1 0 0 0 0 0 0\n2 0 0 0 0 0 0\n3 1 2 3 0 0 0.5\n4 0 0 4.5 0 0 0\n";
    let f = liggghts::parse_forces(text).unwrap();
    assert_eq!(f.len(), 4);
    assert_eq!(f[2], (3, [1.0, 2.0, 3.0], [0.0, 0.0, 0.5]));
    // granula's first contact at step 3: time 0 is step 2 (the step before), as in head_force.csv.
    let c = liggghts::liggghts_curve(&f, 1e-8, 3, [0.0, 0.0, 1.0]);
    assert_eq!(c, vec![(0.0, 0.0), (0.01, 3.0), (0.02, 4.5)]);
    assert!(liggghts::parse_forces("1 2 3\n").is_err());
}

#[test]
fn metrics_of_a_half_sine_pulse() {
    // F = F0 sin(π t / T) on [0, T], T = 60 µs, sampled every 0.01 µs to 200 µs.
    let (f0, tp, h) = (5.0e4, 60.0, 0.01);
    let curve: Vec<(f64, f64)> = (0..=20_000)
        .map(|k| {
            let t = k as f64 * h;
            (t, if t <= tp { f0 * (std::f64::consts::PI * t / tp).sin() } else { 0.0 })
        })
        .collect();
    let m = metrics(&curve);
    let exact = 2.0 * f0 * tp * 1e-6 / std::f64::consts::PI; // N·s
    // Trapezoid error (π h / T)² / 12 = 2.3e-8 relative.
    assert!((m.impulse_105us - exact).abs() / exact < 5e-8, "{} vs {exact}", m.impulse_105us);
    assert!((m.impulse_200us - exact).abs() / exact < 5e-8);
    assert!((m.peak - f0).abs() < 1e-9 * f0);
    assert!((m.peak_time - 30.0).abs() < 1e-9);
    // 100-step blocks of 1 µs start at 0, so the best is centred 0.505 µs off the peak:
    // F0 (1 − (π·0.5/60)²/2 − …) ≈ F0 (1 − 4.5e-4).
    assert!((m.peak_avg100 - f0).abs() / f0 < 6e-4, "{}", m.peak_avg100);
    assert!((m.peak_avg100_time - 30.0).abs() < 0.51, "{}", m.peak_avg100_time);
    assert_eq!(m.end_time, 200.0);
    // A partial impulse: ∫_0^{T/2} = F0 T / π.
    let half = impulse(&curve, 0.0, 30.0);
    assert!((half - exact / 2.0).abs() / exact < 5e-8);
    // The average keeps the integral: the blocks' means × block length.
    let avg = block_average(&curve[..20_000], 100);
    let from_blocks: f64 = avg.iter().map(|b| b.1 * 1.0e-6).sum();
    assert!((from_blocks - exact).abs() / exact < 1e-3);
    // Samples before time 0 are ignored.
    let mut shifted = vec![(-0.02, 1e9), (-0.01, 1e9)];
    shifted.extend_from_slice(&curve);
    assert_eq!(metrics(&shifted), m);
    // A CSV round trip.
    let dir = tmp_dir("curve");
    let p = dir.join("head_force.csv");
    let mut text = String::from("time_us,head_force_N,shaft_force_N\n");
    for (t, f) in &curve {
        text += &format!("{t},{f},0\n");
    }
    std::fs::write(&p, text).unwrap();
    assert_eq!(force_curve::read_force_csv(&p).unwrap(), curve);
    assert!(force_curve::read_force_csv(&dir.join("missing.csv")).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn one_ball_aim_points_lie_on_the_mesh() {
    let rod = liggghts::one_ball_rod();
    let mesh = stl::rod_mesh(&rod, 0.2e-3, 2e-3).unwrap();
    let c = rod.head_centre();
    for aim in [Aim::Face, Aim::Edge, Aim::Vertex] {
        let d = liggghts::aim_direction(&mesh, &rod, aim, 30.0);
        assert!((norm(d) - 1.0).abs() < 1e-12);
        let polar = (-d[2]).acos().to_degrees();
        assert!((polar - 30.0).abs() < 0.5, "{aim:?} at {polar}°");
        let _ = c;
    }
}

/// Runs the one-ball case in LIGGGHTS (needs `liggghts` on the PATH): the mesh artefact
/// (a ball on a facet feels well above the Hertz force, for a shorter time) and granula's
/// analytic head at the flat-wall Hertz values.
#[test]
#[ignore]
fn one_ball_in_liggghts_against_hertz() {
    let dir = tmp_dir("one_ball");
    let s = liggghts::OneBallSettings::default();
    let r = liggghts::one_ball(Path::new("liggghts"), &dir, &s, Aim::Face, true).unwrap();
    println!("{}", liggghts::print_one_ball(std::slice::from_ref(&r), &s));
    let h = r.hertz_flat;
    assert!((r.granula_peak - h.peak_force).abs() / h.peak_force < 0.01);
    assert!((r.granula_duration - h.duration).abs() / h.duration < 0.01);
    assert!(r.liggghts_peak > 1.5 * r.hertz_sphere.peak_force);
    assert!(r.liggghts_duration < 0.75 * r.hertz_sphere.duration);
    std::fs::remove_dir_all(&dir).unwrap();
}


#[test]
fn process_times_from_proc_stat() {
    // A real /proc/PID/stat line of a bash (command name with a space to test the parsing):
    // cutime 1234 and cstime 66 ticks = 13.00 s of children's CPU.
    let stat = "925 (ba sh) S 32636 32636 19581 0 -1 4194304 209 10925 0 0 0 0 1234 66 20 0 1 0 1177430 4464640 783";
    assert_eq!(liggghts::stat_children_cpu_seconds(stat), Some(13.0));
    let p = liggghts::parse_process_stat(&format!("100.5 120.75\n{stat}\n")).unwrap();
    assert_eq!((p.wall, p.cpu), (20.25, 13.0));
    let p = liggghts::parse_process_stat(stat).unwrap();
    assert!(p.wall.is_nan() && p.cpu == 13.0);
    assert!(liggghts::parse_process_stat("garbage").is_none());
    // This process's children so far: a number.
    assert!(liggghts::children_cpu_seconds().is_some_and(|s| s >= 0.0));
}

/// The CPU printed beside the peer timings: model name with vendor, family and model from the
/// first processor's block of a `/proc/cpuinfo`; nothing without a model name.
#[test]
fn cpu_model_from_cpuinfo() {
    let two = "processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 25\nmodel\t\t: 17\nmodel name\t: AMD EPYC\nflags\t\t: fpu avx2\n\n\
               processor\t: 1\nvendor_id\t: GenuineIntel\nmodel name\t: Other\n";
    assert_eq!(granula::internals::cpu::model_from_cpuinfo(two).as_deref(), Some("AMD EPYC (AuthenticAMD, family 25, model 17)"));
    assert_eq!(granula::internals::cpu::model_from_cpuinfo("model name : Some CPU\n").as_deref(), Some("Some CPU"));
    assert_eq!(granula::internals::cpu::model_from_cpuinfo("processor : 0\nvendor_id : X\n\nmodel name : later\n"), None);
    assert!(!granula::internals::cpu::model().is_empty());
}
