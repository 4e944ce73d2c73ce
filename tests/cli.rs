//! End-to-end tests of the `granula` command line (issue 2, "Scene file and CLI").
//!
//! * Every scene in `examples/` passes `granula check` with a time-step verdict of "ok" or
//!   "coarse", and `granula run --out DIR` writes `walls.csv`, `energy.csv`, `state.csv` and
//!   `summary.json` with the documented headers (`t` then `NAME.fx,NAME.fy,NAME.fz` per wall
//!   part, a rod giving `NAME.head` and `NAME.shaft`), one row per `wall_every` steps plus the
//!   initial row, one state row per particle in stable-id order, every field a finite number.
//! * Each scene mistake listed in the issue (missing field, unknown material, ν ≥ 0.5, E ≤ 0,
//!   e outside (0, 1], negative radius, NaN, initial overlap above
//!   `granula::scene::MAX_INITIAL_OVERLAP`, coincident centres, unknown keys, unknown wall
//!   type, a key of another wall type, malformed packing CSV) makes both `check` and `run`
//!   exit non-zero without a panic, with ONE stderr line that names the field, the file and
//!   line where the parser knows it, and the valid range or the fix; `run` then leaves no
//!   `summary.json` behind.
//! * A failed run into a directory that holds an earlier `summary.json` does not leave that
//!   file looking like the result of the failed run (see `stale_summary_*`).

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use granula::scene::{WallKind, MAX_INITIAL_OVERLAP};
use granula::Scene;

/// The scenes shipped in `examples/`; each has its own test below.
const EXAMPLES: [&str; 7] = [
    "ball_on_plane.toml",
    "container.toml",
    "mixed_materials.toml",
    "oblique_wall.toml",
    "rod_impact_small.toml",
    "sphere_wall.toml",
    "two_balls.toml",
];

const ENERGY_HEADER: &str =
    "t,kinetic_translational,kinetic_rotational,elastic,gravity_work,dissipated_damping,dissipated_friction";
const STATE_HEADER: &str = "id,x,y,z,vx,vy,vz,wx,wy,wz,radius";

fn granula(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_granula")).args(args).output().expect("the granula binary starts")
}

/// A fresh, empty directory under the system temp dir, unique to this process and `tag`.
fn fresh_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("granula-cli-{}-{tag}", std::process::id()));
    if dir.exists() {
        fs::remove_dir_all(&dir).expect("remove an old temp dir");
    }
    fs::create_dir_all(&dir).expect("create a temp dir");
    dir
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn example_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name)
}

/// The `walls.csv` header expected for a scene, built from its walls' names and kinds.
fn expected_walls_header(scene: &Scene) -> String {
    let mut header = String::from("t");
    for w in &scene.walls {
        let parts = match w.kind {
            WallKind::Rod { .. } => vec![format!("{}.head", w.name), format!("{}.shaft", w.name)],
            _ => vec![w.name.clone()],
        };
        for p in parts {
            header.push_str(&format!(",{p}.fx,{p}.fy,{p}.fz"));
        }
    }
    header
}

/// Reads a CSV, checks its header and that every row has the header's number of fields,
/// each a finite number; returns the rows.
fn read_csv(path: &Path, header: &str) -> Vec<Vec<f64>> {
    let content = fs::read_to_string(path).unwrap_or_else(|e| panic!("{} is readable: {e}", path.display()));
    let mut lines = content.lines();
    assert_eq!(lines.next(), Some(header), "header of {}", path.display());
    let columns = header.split(',').count();
    lines
        .enumerate()
        .map(|(k, line)| {
            let fields: Vec<&str> = line.split(',').collect();
            assert_eq!(fields.len(), columns, "{} row {}: {line}", path.display(), k + 2);
            fields
                .iter()
                .map(|f| {
                    let v: f64 = f.parse().unwrap_or_else(|_| panic!("{} row {}: {f:?} is not a number", path.display(), k + 2));
                    assert!(v.is_finite(), "{} row {}: {f} is not finite", path.display(), k + 2);
                    v
                })
                .collect()
        })
        .collect()
}

/// `granula check` and `granula run --out DIR` on one example, with all output checks.
fn check_and_run_example(name: &str) {
    let path = example_path(name);
    let scene = Scene::from_file(&path).unwrap_or_else(|e| panic!("{name} is a valid scene: {e}"));

    let check = granula(&["check".as_ref(), path.as_os_str()]);
    let stdout = text(&check.stdout);
    assert!(check.status.success(), "check {name} failed: {stdout}{}", text(&check.stderr));
    let verdict = stdout
        .lines()
        .find_map(|l| l.trim_start().strip_prefix("verdict"))
        .unwrap_or_else(|| panic!("check {name} prints a verdict: {stdout}"))
        .trim();
    assert!(verdict.starts_with("ok:") || verdict.starts_with("coarse:"), "{name}: verdict {verdict}");

    let out = fresh_dir(&format!("example-{name}"));
    let run = granula(&["run".as_ref(), path.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert!(run.status.success(), "run {name} failed: {}{}", text(&run.stdout), text(&run.stderr));

    // Rows at step 0 and at every multiple of wall_every up to the last step.
    let rows = 1 + scene.steps() / scene.output.wall_every;
    let walls = read_csv(&out.join("walls.csv"), &expected_walls_header(&scene));
    assert_eq!(walls.len() as u64, rows, "{name}: walls.csv rows");
    let energy = read_csv(&out.join("energy.csv"), ENERGY_HEADER);
    assert_eq!(energy.len() as u64, rows, "{name}: energy.csv rows");
    assert_eq!(energy[0][0], 0.0, "{name}: energy.csv starts at t = 0");

    let n = scene.particles.len();
    // The final state, and one intermediate state every `state_every` steps (0: none).
    let every = scene.output.state_every;
    let mut states = vec![out.join("state.csv")];
    if let Some(snapshots) = scene.steps().checked_div(every) {
        states.extend((1..=snapshots).map(|k| out.join(format!("state_{:08}.csv", k * every))));
    }
    for state in &states {
        let rows = read_csv(state, STATE_HEADER);
        let ids: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        let expected: Vec<f64> = (0..n).map(|k| k as f64).collect();
        assert_eq!(ids, expected, "{name}: {} holds every particle once, by id", state.display());
    }

    // ParaView snapshots from step 0 on every `vtk_every` steps (0: none), each with every
    // particle, listed with their times in `particles.pvd`.
    let every = scene.output.vtk_every;
    let snapshot_steps: Vec<u64> = scene.steps().checked_div(every).map_or(Vec::new(), |last| (0..=last).map(|k| k * every).collect());
    for &step in &snapshot_steps {
        let vtp = fs::read_to_string(out.join(format!("particles_{step:08}.vtp"))).unwrap_or_else(|e| panic!("{name}: snapshot of step {step}: {e}"));
        assert!(vtp.contains(&format!("NumberOfPoints=\"{n}\"")), "{name}: the snapshot of step {step} holds {n} points");
    }
    if snapshot_steps.is_empty() {
        assert!(!out.join("particles.pvd").exists(), "{name}: no collection without snapshots");
    } else {
        let pvd = fs::read_to_string(out.join("particles.pvd")).expect("particles.pvd");
        let listed: Vec<(f64, String)> = pvd
            .lines()
            .filter_map(|l| {
                let attr = |key: &str| l.split(&format!("{key}=\"")).nth(1)?.split('"').next().map(str::to_string);
                Some((attr("timestep")?.parse().ok()?, attr("file")?))
            })
            .collect();
        let expected: Vec<(f64, String)> = snapshot_steps.iter().map(|&s| (s as f64 * scene.dt, format!("particles_{s:08}.vtp"))).collect();
        assert_eq!(listed, expected, "{name}: particles.pvd lists every snapshot at step × dt");
    }

    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).expect("summary.json exists"))
            .expect("summary.json is JSON");
    assert_eq!(summary["steps"].as_u64(), Some(scene.steps()), "{name}: summary steps");
    assert_eq!(summary["particles"].as_u64(), Some(n as u64), "{name}: summary particles");
    assert!(summary["wall_seconds"].as_f64().is_some_and(f64::is_finite), "{name}: summary wall_seconds");
    assert!(summary["scales"].is_object(), "{name}: summary scales");
    fs::remove_dir_all(&out).expect("remove the output dir");
}

macro_rules! example_tests {
    ($($test:ident => $file:literal),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                check_and_run_example($file);
            }
        )*
    };
}

example_tests! {
    example_ball_on_plane => "ball_on_plane.toml",
    example_container => "container.toml",
    example_mixed_materials => "mixed_materials.toml",
    example_oblique_wall => "oblique_wall.toml",
    example_rod_impact_small => "rod_impact_small.toml",
    example_sphere_wall => "sphere_wall.toml",
    example_two_balls => "two_balls.toml",
}

/// Every `examples/*.toml` is one of the scenes tested above.
#[test]
fn examples_directory_holds_exactly_the_tested_scenes() {
    let mut on_disk: Vec<String> = fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples"))
        .expect("examples/ exists")
        .map(|e| e.expect("directory entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    on_disk.sort();
    assert_eq!(on_disk, EXAMPLES, "add a test for each new example");
}

// ---- Scene mistakes -------------------------------------------------------------------

/// A small valid scene; each error case changes one thing in it.
const BASE: &str = r#"[simulation]
dt = 1e-8
t_end = 1e-7

[[material]]
name = "steel"
youngs_modulus = 200e9
poisson_ratio = 0.3
density = 7800.0
restitution = 0.9
friction = 0.3

[[particle]]
material = "steel"
radius = 1.0e-3
position = [0.0, 0.0, 0.0]

[[particle]]
material = "steel"
radius = 1e-3
position = [0.0, 0.0, 3e-3]

[[wall]]
name = "floor"
type = "plane"
point = [0.0, 0.0, -2e-3]
normal = [0.0, 0.0, 1.0]
material = "steel"
"#;

/// The base scene with the text `old`, which occurs exactly once in it, replaced by `new`.
fn edit(old: &str, new: &str) -> String {
    assert_eq!(BASE.matches(old).count(), 1, "the base scene contains {old:?} exactly once");
    BASE.replacen(old, new, 1)
}

/// The base scene with the line `new` inserted after the text `after` (which ends a line).
fn insert_after(after: &str, new: &str) -> String {
    edit(after, &format!("{after}\n{new}"))
}

/// 1-based number of the only line of `scene` that contains `needle`.
fn line_of(scene: &str, needle: &str) -> usize {
    let found: Vec<usize> = scene.lines().enumerate().filter(|(_, l)| l.contains(needle)).map(|(k, _)| k + 1).collect();
    assert_eq!(found.len(), 1, "the scene has exactly one line containing {needle:?}");
    found[0]
}

/// What the one-line error must contain.
struct Expected<'a> {
    /// File name and line, e.g. `scene.toml:7:`, or the file name alone.
    location: String,
    /// The field, e.g. `material[0].poisson_ratio`.
    field: &'a str,
    /// The valid range or the fix.
    wording: &'a [&'a str],
}

/// Writes `scene` (and `files`) to a fresh dir, runs `check` and `run`, and checks the error.
fn assert_rejected(tag: &str, scene: &str, files: &[(&str, &str)], expected: Expected) {
    let dir = fresh_dir(&format!("error-{tag}"));
    let path = dir.join("scene.toml");
    fs::write(&path, scene).expect("write the scene");
    for (name, content) in files {
        fs::write(dir.join(name), content).expect("write a packing file");
    }
    let out = dir.join("out");
    for args in [vec!["check".as_ref(), path.as_os_str()], vec!["run".as_ref(), path.as_os_str(), "--out".as_ref(), out.as_os_str()]]
    {
        let command = args[0].to_string_lossy().into_owned();
        let result = granula(&args);
        let stderr = text(&result.stderr);
        assert!(
            result.status.code().is_some_and(|c| c != 0),
            "{tag}: `{command}` must exit non-zero (got {:?}); stderr: {stderr}",
            result.status
        );
        assert!(!stderr.contains("panicked"), "{tag}: `{command}` panicked: {stderr}");
        assert!(
            stderr.ends_with('\n') && stderr.matches('\n').count() == 1,
            "{tag}: `{command}` stderr must be one line: {stderr:?}"
        );
        for needle in [expected.location.as_str(), expected.field].iter().chain(expected.wording) {
            assert!(stderr.contains(needle), "{tag}: `{command}` stderr lacks {needle:?}: {stderr}");
        }
    }
    assert!(!out.join("summary.json").exists(), "{tag}: a failed run left {}/summary.json", out.display());
    fs::remove_dir_all(&dir).expect("remove the temp dir");
}

/// `scene.toml:LINE:` for the only line of `scene` that contains `needle`.
fn at(scene: &str, needle: &str) -> String {
    format!("scene.toml:{}:", line_of(scene, needle))
}

#[test]
fn base_scene_is_valid() {
    let dir = fresh_dir("base");
    let path = dir.join("scene.toml");
    fs::write(&path, BASE).expect("write the scene");
    let check = granula(&["check".as_ref(), path.as_os_str()]);
    assert!(check.status.success(), "the base scene of the error cases must pass: {}", text(&check.stderr));
    let out = dir.join("out");
    let run = granula(&["run".as_ref(), path.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert!(run.status.success(), "the base scene of the error cases must run: {}", text(&run.stderr));
    assert!(out.join("summary.json").exists(), "the base scene's run writes summary.json");
    fs::remove_dir_all(&dir).expect("remove the temp dir");
}

#[test]
fn error_missing_field() {
    let scene = edit("density = 7800.0", "");
    // The parser reports a missing key at the table that lacks it.
    let location = at(&scene, "[[material]]");
    assert_rejected("missing", &scene, &[], Expected { location, field: "material[0].density", wording: &["missing field"] });
}

#[test]
fn error_unknown_material() {
    // The first particle's material (the only line followed by `radius = 1.0e-3`).
    let scene = edit("material = \"steel\"\nradius = 1.0e-3", "material = \"stel\"\nradius = 1.0e-3");
    let location = at(&scene, "\"stel\"");
    assert_rejected(
        "unknown-material",
        &scene,
        &[],
        Expected { location, field: "particle[0].material", wording: &["unknown material \"stel\"", "defined: \"steel\""] },
    );
}

#[test]
fn error_poisson_ratio_at_or_above_half() {
    for nu in ["0.5", "0.7"] {
        let line = format!("poisson_ratio = {nu}");
        let scene = edit("poisson_ratio = 0.3", &line);
        let location = at(&scene, &line);
        assert_rejected(
            &format!("poisson-{nu}"),
            &scene,
            &[],
            Expected { location, field: "material[0].poisson_ratio", wording: &["−1 < ν < 0.5"] },
        );
    }
}

#[test]
fn error_youngs_modulus_not_positive() {
    for e in ["0.0", "-200e9"] {
        let line = format!("youngs_modulus = {e}");
        let scene = edit("youngs_modulus = 200e9", &line);
        let location = at(&scene, &line);
        assert_rejected(
            &format!("youngs-{e}"),
            &scene,
            &[],
            Expected { location, field: "material[0].youngs_modulus", wording: &["> 0"] },
        );
    }
}

#[test]
fn error_restitution_outside_unit_interval() {
    for e in ["0.0", "1.5"] {
        let line = format!("restitution = {e}");
        let scene = edit("restitution = 0.9", &line);
        let location = at(&scene, &line);
        assert_rejected(
            &format!("restitution-{e}"),
            &scene,
            &[],
            Expected { location, field: "material[0].restitution", wording: &["0 < e ≤ 1"] },
        );
    }
}

#[test]
fn error_negative_radius() {
    let scene = edit("radius = 1.0e-3", "radius = -1.0e-3");
    let location = at(&scene, "radius = -1.0e-3");
    assert_rejected("radius", &scene, &[], Expected { location, field: "particle[0].radius", wording: &["> 0"] });
}

#[test]
fn error_nan_position() {
    let scene = edit("position = [0.0, 0.0, 0.0]", "position = [nan, 0.0, 0.0]");
    let location = at(&scene, "position = [nan, 0.0, 0.0]");
    assert_rejected("nan", &scene, &[], Expected { location, field: "particle[0].position", wording: &["finite"] });
}

/// Two balls of radius 1 mm whose centres are `d` metres apart.
fn two_balls_apart(d: f64) -> String {
    edit("position = [0.0, 0.0, 3e-3]", &format!("position = [0.0, 0.0, {d:e}]"))
}

#[test]
fn error_initial_overlap_above_allowed_fraction() {
    // Overlap 2 × MAX_INITIAL_OVERLAP of R = 1 mm: twice the allowed fraction.
    let d = 2e-3 - 2.0 * MAX_INITIAL_OVERLAP * 1e-3;
    let scene = two_balls_apart(d);
    let location = at(&scene, &format!("position = [0.0, 0.0, {d:e}]"));
    let allowed = format!("at most {} % allowed", 100.0 * MAX_INITIAL_OVERLAP);
    assert_rejected(
        "overlap",
        &scene,
        &[],
        Expected { location, field: "particle[1].position", wording: &["overlaps particle[0]", &allowed] },
    );
}

#[test]
fn initial_overlap_below_allowed_fraction_is_accepted() {
    // Half the allowed overlap: the limit is the stated fraction, not zero.
    let d = 2e-3 - 0.5 * MAX_INITIAL_OVERLAP * 1e-3;
    let dir = fresh_dir("overlap-ok");
    let path = dir.join("scene.toml");
    fs::write(&path, two_balls_apart(d)).expect("write the scene");
    let check = granula(&["check".as_ref(), path.as_os_str()]);
    assert!(check.status.success(), "an overlap of half the allowed fraction is accepted: {}", text(&check.stderr));
    fs::remove_dir_all(&dir).expect("remove the temp dir");
}

#[test]
fn error_coincident_centres() {
    let scene = two_balls_apart(0.0);
    let location = at(&scene, "position = [0.0, 0.0, 0e0]");
    assert_rejected(
        "coincident",
        &scene,
        &[],
        Expected { location, field: "particle[1].position", wording: &["same centre as particle[0]"] },
    );
}

#[test]
fn error_unknown_key_in_simulation() {
    let scene = insert_after("t_end = 1e-7", "time_step = 1e-8");
    let location = at(&scene, "time_step = 1e-8");
    assert_rejected("key-simulation", &scene, &[], Expected { location, field: "simulation.time_step", wording: &["unknown field", "`dt`"] });
}

#[test]
fn error_unknown_key_in_material() {
    let scene = insert_after("friction = 0.3", "colour = \"grey\"");
    let location = at(&scene, "colour = \"grey\"");
    assert_rejected(
        "key-material",
        &scene,
        &[],
        Expected { location, field: "material[0].colour", wording: &["unknown field", "`youngs_modulus`"] },
    );
}

#[test]
fn error_unknown_key_in_wall() {
    let scene = insert_after("normal = [0.0, 0.0, 1.0]", "velocity = [0.0, 0.0, 1.0]");
    let location = at(&scene, "velocity = [0.0, 0.0, 1.0]");
    assert_rejected("key-wall", &scene, &[], Expected { location, field: "wall[0].velocity", wording: &["unknown field", "`normal`"] });
}

#[test]
fn error_unknown_wall_type() {
    let scene = edit("type = \"plane\"", "type = \"box\"");
    let location = at(&scene, "type = \"box\"");
    assert_rejected(
        "wall-type",
        &scene,
        &[],
        Expected { location, field: "wall[0].type", wording: &["\"plane\", \"cylinder\", \"sphere\" or \"rod\""] },
    );
}

#[test]
fn error_wall_key_of_another_type() {
    let scene = insert_after("normal = [0.0, 0.0, 1.0]", "radius = 0.01");
    let location = at(&scene, "radius = 0.01");
    assert_rejected(
        "wall-key",
        &scene,
        &[],
        Expected { location, field: "wall[0].radius", wording: &["a plane wall has no `radius`", "point, normal"] },
    );
}

/// The base scene's material with its particles taken from `packing.csv`.
fn packing_scene() -> String {
    let materials_end = line_of(BASE, "friction = 0.3");
    let mut scene: String = BASE.lines().take(materials_end).map(|l| format!("{l}\n")).collect();
    scene.push_str("\n[[particles]]\nfile = \"packing.csv\"\nmaterial = \"steel\"\n");
    scene
}

#[test]
fn packing_scene_is_valid() {
    let dir = fresh_dir("packing-ok");
    let path = dir.join("scene.toml");
    fs::write(&path, packing_scene()).expect("write the scene");
    fs::write(dir.join("packing.csv"), "x,y,z,radius\n0.0,0.0,0.0,1e-3\n0.0,0.0,3e-3,1e-3\n").expect("write the packing");
    let check = granula(&["check".as_ref(), path.as_os_str()]);
    assert!(check.status.success(), "the packing control scene must pass: {}", text(&check.stderr));
    fs::remove_dir_all(&dir).expect("remove the temp dir");
}

#[test]
fn error_packing_bad_number() {
    let csv = "x,y,z,radius\n0.0,0.0,0.0,1e-3\n0.0,0.0,3e-e,1e-3\n";
    assert_rejected(
        "csv-number",
        &packing_scene(),
        &[("packing.csv", csv)],
        Expected {
            location: "packing.csv:3:".into(),
            field: "particles[0].file",
            wording: &["column 3 (z)", "\"3e-e\" is not a number"],
        },
    );
}

#[test]
fn error_packing_wrong_column_count() {
    for (tag, row, count) in [("csv-short", "0.0,0.0,3e-3", "3 columns"), ("csv-long", "0.0,0.0,3e-3,1e-3,1.0", "5 columns")] {
        let csv = format!("x,y,z,radius\n0.0,0.0,0.0,1e-3\n{row}\n");
        assert_rejected(
            tag,
            &packing_scene(),
            &[("packing.csv", &csv)],
            Expected {
                location: "packing.csv:3:".into(),
                field: "particles[0].file",
                wording: &[count, "expected 4 (x,y,z,radius) or 7 (x,y,z,radius,vx,vy,vz)"],
            },
        );
    }
}

// ---- Stale outputs --------------------------------------------------------------------

const STALE: &str = "{\"stale\": true}\n";

/// A scene that fails validation is rejected before the output directory is touched: an
/// earlier run's files stay exactly as they were (including its `summary.json`, which is
/// from that earlier, finished run), and nothing of the failed run is added.
#[test]
fn stale_summary_after_validation_error_is_untouched() {
    let dir = fresh_dir("stale-validation");
    let path = dir.join("scene.toml");
    fs::write(&path, edit("poisson_ratio = 0.3", "poisson_ratio = 0.5")).expect("write the scene");
    let out = dir.join("out");
    fs::create_dir_all(&out).expect("create the old output dir");
    fs::write(out.join("summary.json"), STALE).expect("write an old summary");
    let run = granula(&["run".as_ref(), path.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert!(!run.status.success(), "the invalid scene is rejected");
    assert_eq!(fs::read_to_string(out.join("summary.json")).expect("old summary kept"), STALE);
    let entries: Vec<_> = fs::read_dir(&out).expect("out exists").map(|e| e.expect("entry").file_name()).collect();
    assert_eq!(entries, ["summary.json"], "the failed run wrote nothing into {}", out.display());
    fs::remove_dir_all(&dir).expect("remove the temp dir");
}

/// A run that fails after it has opened the output directory (here `walls.csv` cannot be
/// created because a directory of that name is in the way) removes the earlier
/// `summary.json` first, so the directory does not look complete; a later successful run
/// writes a fresh one.
#[test]
fn stale_summary_removed_when_run_fails_midway() {
    let dir = fresh_dir("stale-run");
    let path = dir.join("scene.toml");
    fs::write(&path, BASE).expect("write the scene");
    let out = dir.join("out");
    fs::create_dir_all(out.join("walls.csv")).expect("block walls.csv with a directory");
    fs::write(out.join("summary.json"), STALE).expect("write an old summary");
    let run = granula(&["run".as_ref(), path.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    let stderr = text(&run.stderr);
    assert!(run.status.code().is_some_and(|c| c != 0), "the blocked run fails: {stderr}");
    assert!(!stderr.contains("panicked") && stderr.matches('\n').count() == 1, "one-line error: {stderr:?}");
    assert!(stderr.contains("walls.csv"), "the error names the file: {stderr}");
    assert!(!out.join("summary.json").exists(), "the stale summary.json was removed");

    fs::remove_dir_all(out.join("walls.csv")).expect("unblock walls.csv");
    fs::write(out.join("summary.json"), STALE).expect("write an old summary again");
    let run = granula(&["run".as_ref(), path.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert!(run.status.success(), "the unblocked run succeeds: {}", text(&run.stderr));
    let summary = fs::read_to_string(out.join("summary.json")).expect("a new summary.json");
    assert_ne!(summary, STALE, "summary.json is the new run's");
    fs::remove_dir_all(&dir).expect("remove the temp dir");
}

#[test]
fn error_wrong_value_type_names_the_field() {
    let scene = edit("dt = 1e-8", "dt = \"1e-8\"");
    let location = at(&scene, "dt = \"1e-8\"");
    assert_rejected("value-type", &scene, &[], Expected { location, field: "simulation.dt", wording: &["invalid type", "expected f64"] });
}

#[test]
fn error_overlap_in_packing_points_at_the_csv_line() {
    // Balls 1 and 2 (file lines 3 and 4) overlap by 10 % of R.
    let csv = "x,y,z,radius\n0.0,0.0,0.0,1e-3\n0.0,0.0,5e-3,1e-3\n0.0,0.0,6.9e-3,1e-3\n";
    assert_rejected(
        "csv-overlap",
        &packing_scene(),
        &[("packing.csv", csv)],
        Expected {
            location: "packing.csv:4:".into(),
            field: "particle[2].position",
            wording: &["overlaps particle[1]", "move them apart"],
        },
    );
}

/// `granula convergence` on a shortened impact (5 µs, Δt at 2, 1 and ½ of the recommended
/// step, one wider skin): the table has every run, the run at the smallest step has zero
/// errors and the others small positive ones, the wider skin gives the head force of the
/// default skin at the same step (the list never changes a force), and `convergence.csv`,
/// `.png` and `.svg` are written.
#[test]
fn convergence_sweep_on_a_short_impact() {
    let out = fresh_dir("convergence");
    let o = granula(&["convergence", "--t-end", "5e-6", "--dt-factors", "2,1,0.5", "--skin-factors", "2", "--out"].map(std::ffi::OsStr::new).iter().copied().chain([out.as_os_str()]).collect::<Vec<_>>());
    assert!(o.status.success(), "convergence failed: {}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(stdout.contains("observed order in dt"), "no order fit in:\n{stdout}");
    let csv = fs::read_to_string(out.join("convergence.csv")).expect("convergence.csv");
    let rows: Vec<Vec<f64>> = csv.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().expect("a number")).collect()).collect();
    assert_eq!(rows.len(), 4, "{csv}");
    assert!(csv.starts_with("dt_s,skin_m,steps,builds,wall_seconds,impulse_105us_Ns,peak_mean_N,peak_mean_time_us,error_impulse,error_peak_mean,error_curve_l2,pareto"));
    let (coarse, recommended, reference, wide_skin) = (&rows[0], &rows[1], &rows[2], &rows[3]);
    assert!(coarse[0] > recommended[0] && recommended[0] > reference[0], "runs not in descending dt: {csv}");
    assert_eq!(&reference[8..11], &[0.0, 0.0, 0.0], "the reference has nonzero errors: {csv}");
    assert!(coarse[8..11].iter().all(|&e| e > 0.0 && e < 0.05), "coarse-step errors should be small and positive: {csv}");
    assert_eq!(wide_skin[0], recommended[0]);
    assert!(wide_skin[1] > recommended[1]);
    // Equal up to the order of the force sums: the skin moves the Morton re-sort times (the
    // cell width is 2 R_max + s), which reorder the particles and so the sums.
    for k in 5..8 {
        assert!((wide_skin[k] - recommended[k]).abs() <= 1e-9 * recommended[k].abs(), "the skin changed the head force: {csv}");
    }
    for f in ["convergence.png", "convergence.svg"] {
        assert!(fs::metadata(out.join(f)).map(|m| m.len() > 1000).unwrap_or(false), "{f} missing or empty");
    }
}

#[test]
fn convergence_refuses_a_single_time_step() {
    let out = fresh_dir("convergence-bad");
    let o = granula(&["convergence", "--t-end", "1e-6", "--dt-factors", "1", "--out"].map(std::ffi::OsStr::new).iter().copied().chain([out.as_os_str()]).collect::<Vec<_>>());
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(err.contains("dt_factors") && err.contains("at least two"), "unclear message: {err}");
    assert!(!out.join("convergence.csv").exists());
}

/// Two balls closing at 400 m/s with a time step of 1 µs (over 100× the recommended step).
fn exploding_scene(dir: &Path) -> PathBuf {
    let scene = r#"
[simulation]
dt = 1e-6
t_end = 1e-3
skin = 1e-4

[[material]]
name = "steel"
youngs_modulus = 200e9
poisson_ratio = 0.3
density = 7800.0
restitution = 0.9
friction = 0.3

[[particle]]
material = "steel"
radius = 1e-3
position = [0.0, 0.0, -1.001e-3]
velocity = [0.0, 0.0, 200.0]

[[particle]]
material = "steel"
radius = 1e-3
position = [0.0, 0.0, 1.001e-3]
velocity = [0.0, 0.0, -200.0]

[output]
wall_every = 1
"#;
    let path = dir.join("exploding.toml");
    fs::write(&path, scene).expect("write the scene");
    path
}

/// The start-up guard refuses a time step above 4× the recommended one, naming the scales
/// and the recommended step, and writes nothing.
#[test]
fn guard_refuses_a_too_large_time_step() {
    let dir = fresh_dir("guard");
    let scene = exploding_scene(&dir);
    let out = dir.join("out");
    let o = granula(&[std::ffi::OsStr::new("run"), scene.as_os_str(), std::ffi::OsStr::new("--out"), out.as_os_str()]);
    assert!(!o.status.success());
    let err = text(&o.stderr);
    for needle in ["exploding.toml", "time step 1.0000e-6 s", "too large", "Rayleigh time", "recommended dt", "--force-dt"] {
        assert!(err.contains(needle), "`{needle}` missing from: {err}");
    }
    assert!(!out.exists(), "the refused run wrote {}", out.display());
}

/// Forced past the guard, the run blows up; the watch stops it with a message naming the
/// step, what was violated and the fix, exits non-zero, leaves complete CSV files (every row
/// whole, every value a number), the last good state, and no summary.json.
#[test]
fn watch_stops_a_run_that_blows_up() {
    let dir = fresh_dir("watch");
    let scene = exploding_scene(&dir);
    let out = dir.join("out");
    let o = granula(&[std::ffi::OsStr::new("run"), scene.as_os_str(), std::ffi::OsStr::new("--force-dt"), std::ffi::OsStr::new("--out"), out.as_os_str()]);
    assert!(!o.status.success(), "the exploding run succeeded: {}", text(&o.stdout));
    let err = text(&o.stderr);
    assert_eq!(err.lines().count(), 1, "expected one error line: {err}");
    assert!(err.contains("step ") && err.contains("use a smaller dt (recommended"), "unclear message: {err}");
    assert!(err.contains("overlap") || err.contains("energy rose") || err.contains("non-finite"), "which check fired? {err}");
    assert!(err.contains("state_last_good.csv"), "no pointer to the last good state: {err}");
    assert!(!out.join("summary.json").exists());
    for (file, columns) in [("walls.csv", 1), ("energy.csv", 7)] {
        let t = fs::read_to_string(out.join(file)).expect(file);
        assert!(t.ends_with('\n'), "{file} ends mid-line");
        let rows: Vec<&str> = t.lines().skip(1).collect();
        // A row per step from step 0 to the check that fired (the first, at WATCH_EVERY),
        // of the 1000 steps the scene asks for.
        assert_eq!(rows.len() as u64, granula::watch::WATCH_EVERY + 1, "{file}: rows of a run stopped at the first check");
        for r in rows {
            let values: Vec<&str> = r.split(',').collect();
            assert!(values.len() >= columns && values.iter().all(|v| v.parse::<f64>().is_ok()), "{file}: bad row `{r}`");
        }
    }
    let state = fs::read_to_string(out.join("state_last_good.csv")).expect("state_last_good.csv");
    assert_eq!(state.lines().next(), Some(STATE_HEADER));
    assert_eq!(state.lines().count(), 3, "{state}");
    assert!(state.lines().skip(1).all(|l| l.split(',').all(|v| v.parse::<f64>().is_ok_and(f64::is_finite))), "{state}");
}

/// `granula convergence --scene` on the elastic two-ball example: errors against Hertz (exact
/// duration and peak force) and e = 1 fall with Δt, and the fitted order of the contact
/// duration is second order (velocity Verlet), within the noise of a six-point fit.
#[test]
fn convergence_of_two_balls_against_hertz() {
    let out = fresh_dir("convergence-two-balls");
    let scene = example_path("two_balls.toml");
    let o = granula(&[std::ffi::OsStr::new("convergence"), std::ffi::OsStr::new("--scene"), scene.as_os_str(), std::ffi::OsStr::new("--out"), out.as_os_str()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let stdout = text(&o.stdout);
    assert!(stdout.contains("(Hertz)") && stdout.contains("(prescribed e)"), "{stdout}");
    let order_line = stdout.lines().find(|l| l.starts_with("observed order")).expect("order line");
    let duration_order: f64 = order_line.split("duration ").nth(1).and_then(|s| s.split(',').next()).and_then(|s| s.trim().parse().ok()).expect("duration order");
    assert!((1.5..2.5).contains(&duration_order), "duration order {duration_order}: {order_line}");
    let csv = fs::read_to_string(out.join("convergence.csv")).expect("convergence.csv");
    let rows: Vec<Vec<f64>> = csv.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().expect("number")).collect()).collect();
    assert_eq!(rows.len(), 6);
    let (coarse, fine) = (&rows[0], &rows[5]);
    for k in 6..9 {
        assert!(fine[k] < coarse[k] && coarse[k] < 1e-2, "error column {k}: {} at the coarsest, {} at the finest", coarse[k], fine[k]);
    }
    assert!(out.join("convergence.png").exists());
}

/// The head-on elastic, frictionless collisions of the contact-file tests: 1 mm steel balls
/// (the benchmark's steel with e = 1, μ = 0), Δt = 1e-8 s, a contact file every
/// [`HEAD_ON_EVERY`] steps.
const HEAD_ON_E: f64 = 200e9;
const HEAD_ON_NU: f64 = 0.3;
const HEAD_ON_RADIUS: f64 = 1e-3;
const HEAD_ON_DENSITY: f64 = 7800.0;
const HEAD_ON_SPEED: f64 = 10.0;
const HEAD_ON_EVERY: u64 = 20;

/// `granula run` on a head-on scene lasting `t_end` whose particles and walls are `bodies`
/// (TOML), in a fresh directory named by `tag`; returns the directory and its output
/// directory.
fn run_head_on(tag: &str, t_end: &str, bodies: &str) -> (PathBuf, PathBuf) {
    let scene = format!(
        r#"[simulation]
dt = 1e-8
t_end = {t_end}

[[material]]
name = "steel"
youngs_modulus = {HEAD_ON_E:e}
poisson_ratio = {HEAD_ON_NU}
density = {HEAD_ON_DENSITY:?}
restitution = 1.0
friction = 0.0
{bodies}
[output]
contacts_every = {HEAD_ON_EVERY}
"#
    );
    let dir = fresh_dir(tag);
    let path = dir.join("scene.toml");
    fs::write(&path, &scene).expect("write the scene");
    let out = dir.join("out");
    let run = granula(&["run".as_ref(), path.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert!(run.status.success(), "run failed: {}", text(&run.stderr));
    (dir, out)
}

/// The analytic Hertz contact of the head-on scenes (docs/model.md): `(F_n(δ), δ_max)` for
/// effective radius `r_star` and mass `m_star` at [`HEAD_ON_SPEED`], with `Y*` of steel on steel.
fn head_on_hertz(r_star: f64, m_star: f64) -> (impl Fn(f64) -> f64, f64) {
    let y_star = HEAD_ON_E / (2.0 * (1.0 - HEAD_ON_NU * HEAD_ON_NU));
    let peak_overlap = (15.0 * m_star * HEAD_ON_SPEED * HEAD_ON_SPEED / (16.0 * y_star * r_star.sqrt())).powf(0.4);
    (move |overlap: f64| 4.0 / 3.0 * y_star * r_star.sqrt() * overlap.powf(1.5), peak_overlap)
}

/// Mass of a head-on ball, kg.
fn head_on_mass() -> f64 {
    HEAD_ON_DENSITY * 4.0 / 3.0 * std::f64::consts::PI * HEAD_ON_RADIUS.powi(3)
}

/// Checks a listed contact's normal force against Hertz's for its overlap (to 1e-12), and
/// that it has no tangential part; returns the overlap.
fn assert_hertz_row(step: u64, overlap: f64, normal: f64, tangential: f64, hertz: &impl Fn(f64) -> f64) -> f64 {
    assert!(overlap > 0.0, "step {step}: a listed contact overlaps, δ = {overlap}");
    let expected = hertz(overlap);
    assert!((normal - expected).abs() <= 1e-12 * expected, "step {step}: F·n = {normal} N, Hertz {expected} N for δ = {overlap:e} m");
    assert_eq!(tangential, 0.0, "step {step}: a head-on frictionless contact has no tangential force");
    overlap
}

/// The deepest listed overlap reaches most of Hertz's peak and not beyond it.
fn assert_reaches_peak(deepest: f64, peak_overlap: f64) {
    assert!(deepest > 0.95 * peak_overlap && deepest <= peak_overlap * (1.0 + 1e-6), "deepest listed overlap {deepest:e} m against Hertz's peak {peak_overlap:e} m");
}

/// `[output] contacts_every`: a head-on elastic, frictionless collision of two 1 mm steel
/// balls at 10 m/s. Every file from step 0 on lists the one contact while it lasts, with the
/// force of Hertz's law for the overlap it gives (`F_n = 4/3 Y* √R* δ^(3/2)`, docs/model.md) and no
/// tangential part, and the collision reaches most of Hertz's peak overlap.
#[test]
fn contact_files_hold_each_contacts_overlap_and_hertz_force() {
    let bodies = format!(
        r#"
[[particle]]
material = "steel"
radius = {HEAD_ON_RADIUS:e}
position = [0.0, 0.0, 0.0]

[[particle]]
material = "steel"
radius = {HEAD_ON_RADIUS:e}
position = [0.0, 0.0, 2.001e-3]
velocity = [0.0, 0.0, -{HEAD_ON_SPEED:e}]
"#
    );
    let (dir, out) = run_head_on("contacts", "6e-6", &bodies);
    let (hertz, peak_overlap) = head_on_hertz(HEAD_ON_RADIUS / 2.0, head_on_mass() / 2.0);
    let mut deepest = 0.0_f64;
    let mut files = 0;
    for step in (0..=600).step_by(HEAD_ON_EVERY as usize) {
        let rows = read_csv(&out.join(format!("contacts_{step:08}.csv")), granula::internals::output::CONTACTS_HEADER);
        files += 1;
        assert!(rows.len() <= 1, "step {step}: one pair, at most one contact: {rows:?}");
        for r in rows {
            assert_eq!((r[0], r[1]), (0.0, 1.0), "step {step}: the pair by stable ids, smaller first");
            deepest = deepest.max(assert_hertz_row(step, r[2], r[3], r[4], &hertz));
            assert_eq!((r[5], r[6], r[7]), (0.0, 0.0, -r[3]), "step {step}: the force on ball 0 (below) points down");
        }
    }
    assert_eq!(files, 31, "a file every {HEAD_ON_EVERY} steps from step 0 to 600");
    assert_reaches_peak(deepest, peak_overlap);
    fs::remove_dir_all(&dir).expect("remove the temp dir");
}

/// `[output] contacts_every` in a scene with a wall: a 1 mm steel ball hits a steel plane
/// head-on at 10 m/s (elastic, frictionless). Every `wall_contacts_NNNNNNNN.csv` lists the
/// contact while it lasts under the wall's name, with Hertz's force for a sphere on a plane
/// of the same material (`R* = R`, the wall limit of docs/model.md, "Walls") for the listed
/// overlap, no tangential part and the force along the plane's normal; the collision reaches
/// most of Hertz's peak overlap; `contacts_*.csv` stay empty (one ball).
#[test]
fn wall_contact_files_hold_each_contacts_overlap_and_hertz_force() {
    let bodies = format!(
        r#"
[[particle]]
material = "steel"
radius = {HEAD_ON_RADIUS:e}
position = [0.0, 0.0, 0.0]
velocity = [0.0, 0.0, -{HEAD_ON_SPEED:e}]

[[wall]]
name = "floor"
type = "plane"
point = [0.0, 0.0, -1.001e-3]
normal = [0.0, 0.0, 1.0]
material = "steel"
"#
    );
    let (dir, out) = run_head_on("wall-contacts", "5e-6", &bodies);
    let (hertz, peak_overlap) = head_on_hertz(HEAD_ON_RADIUS, head_on_mass());
    // walls.csv: a row every step (the default wall_every), the force the ball exerts.
    let walls = read_csv(&out.join("walls.csv"), "t,floor.fx,floor.fy,floor.fz");
    let mut deepest = 0.0_f64;
    for step in (0..=500).step_by(HEAD_ON_EVERY as usize) {
        let pairs = fs::read_to_string(out.join(format!("contacts_{step:08}.csv"))).expect("contacts file");
        assert_eq!(pairs.trim_end(), granula::internals::output::CONTACTS_HEADER, "step {step}: one ball, no pair contact");
        let file = out.join(format!("wall_contacts_{step:08}.csv"));
        let content = fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        let mut lines = content.lines();
        assert_eq!(lines.next(), Some(granula::internals::output::WALL_CONTACTS_HEADER), "step {step}: header");
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert!(rows.len() <= 1, "step {step}: one ball and one wall, at most one contact: {rows:?}");
        for r in rows {
            assert_eq!((r[0], r[1]), ("0", "floor"), "step {step}: the ball's id and the wall's name");
            let v: Vec<f64> = r[2..].iter().map(|x| x.parse().expect("a number")).collect();
            let (normal, f) = (v[1], [v[3], v[4], v[5]]);
            deepest = deepest.max(assert_hertz_row(step, v[0], normal, v[2], &hertz));
            assert_eq!(f, [0.0, 0.0, normal], "step {step}: the plane pushes the ball up");
            let on_wall = &walls[step as usize][1..];
            assert_eq!(f.map(|c| -c), [on_wall[0], on_wall[1], on_wall[2]], "step {step}: the ball pushes the plane with the opposite force (walls.csv)");
        }
    }
    assert_reaches_peak(deepest, peak_overlap);
    fs::remove_dir_all(&dir).expect("remove the temp dir");
}
