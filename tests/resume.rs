//! Checkpoint, interruption and resumption through the command line (issue 9).
//!
//! * `granula run` of a frictional dense impact (356 balls of `examples/rod_packing.csv` at
//!   160 m/s onto the rod, μ = 0.3, e = 0.9, with intermediate state files) straight, and
//!   stopped half-way (`--stop-at`, with periodic checkpoints) then `granula resume`d, in
//!   place and into another directory, with 1 and 2 threads in every combination used: every
//!   output file is byte-identical and `summary.json` equal but for its wall-clock figures.
//! * The same for `granula impact` on that packing (force CSVs, snapshots, slice and force
//!   pictures).
//! * SIGINT and SIGTERM delivered to a running child: it exits 130 after writing a checkpoint,
//!   every CSV file holds whole rows, `summary.json` says "interrupted" and how to resume;
//!   `granula resume` then ends with the outputs of the uninterrupted run.
//! * Refusals: a truncated or bit-flipped checkpoint, a file that is not one, and outputs
//!   changed since the checkpoint are refused with a message saying which; a checkpoint that
//!   cannot be written (a directory blocks its temporary file) fails the run with the file
//!   named and leaves the previous checkpoint resumable.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn granula(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_granula")).args(args).output().expect("the granula binary starts")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn fresh_dir(tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("resume-{tag}"));
    if dir.exists() {
        fs::remove_dir_all(&dir).expect("remove an old dir");
    }
    fs::create_dir_all(&dir).expect("create a dir");
    dir
}

fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}

/// `examples/rod_impact_small.toml` run to `t_end` with state files, ParaView snapshots and
/// contact files every `state_every` steps, written into `dir` beside a copy of its packing.
fn scene(dir: &Path, t_end: &str, state_every: u64) -> PathBuf {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples");
    let text = fs::read_to_string(examples.join("rod_impact_small.toml")).expect("the example scene");
    assert_eq!(text.matches("t_end = 6e-5").count(), 1);
    let text = text.replace("t_end = 6e-5", &format!("t_end = {t_end}")).replace("wall_every = 10", &format!("wall_every = 10\nstate_every = {state_every}\nvtk_every = {state_every}\ncontacts_every = {state_every}"));
    fs::copy(examples.join("rod_packing.csv"), dir.join("rod_packing.csv")).expect("copy the packing");
    let path = dir.join("scene.toml");
    fs::write(&path, text).expect("write the scene");
    path
}

/// Keys of `summary.json` that are wall-clock measurements, or choices that change no result:
/// the thread count and the lane width (`--lanes auto`, the default, times both widths when a
/// run starts, so a straight run and a stopped one may pick different widths; their outputs
/// are still compared bit for bit).
const TIMINGS: [&str; 7] = ["wall_seconds", "particle_steps_per_second", "setup_seconds", "output_seconds", "phase_seconds", "threads", "lanes"];

fn summary(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).expect("summary.json")).expect("JSON");
    for k in TIMINGS {
        v.as_object_mut().expect("an object").remove(k);
    }
    v
}

/// Every file of `straight` is in `resumed` with the same bytes (summary.json: the same but
/// for its timings); `resumed` has nothing else but its checkpoint.
fn same_outputs(straight: &Path, resumed: &Path) {
    let names = |d: &Path| {
        let mut v: Vec<String> = fs::read_dir(d).expect("dir").map(|e| e.expect("entry").file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    };
    let expected = names(straight);
    let got: Vec<String> = names(resumed).into_iter().filter(|n| n != "checkpoint.bin").collect();
    assert_eq!(got, expected, "{} and {} hold different files", straight.display(), resumed.display());
    for n in &expected {
        if n == "summary.json" {
            assert_eq!(summary(resumed), summary(straight), "{}: summary.json differs beyond its timings", resumed.display());
            assert_eq!(summary(resumed)["status"], "finished");
        } else {
            let (a, b) = (fs::read(straight.join(n)).expect("read"), fs::read(resumed.join(n)).expect("read"));
            assert!(a == b, "{}/{n} differs from the uninterrupted run's", resumed.display());
        }
    }
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).expect("dir");
    for e in fs::read_dir(from).expect("dir") {
        let e = e.expect("entry");
        fs::copy(e.path(), to.join(e.file_name())).expect("copy");
    }
}

fn assert_interrupted_summary(dir: &Path, reason: &str) {
    let v: serde_json::Value = serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).expect("summary.json")).expect("JSON");
    assert_eq!(v["status"], "interrupted");
    assert_eq!(v["reason"], reason);
    assert!(v["resume"].as_str().is_some_and(|r| r.starts_with("granula resume ") && r.ends_with("checkpoint.bin")), "{v}");
}

#[test]
fn a_run_stopped_half_way_and_resumed_is_bitwise_the_straight_run() {
    let dir = fresh_dir("run");
    let scene = scene(&dir, "4e-5", 1000);
    for (straight_threads, first, second) in [("1", "1", "2"), ("2", "2", "1")] {
        let straight = dir.join(format!("straight-{straight_threads}"));
        let o = granula(&["run", s(&scene), "--out", s(&straight), "--threads", straight_threads]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let resumed = dir.join(format!("resumed-{first}-{second}"));
        // 4000 steps, stopped after 1500; checkpoints every 300 steps on the way.
        let o = granula(&["run", s(&scene), "--out", s(&resumed), "--threads", first, "--stop-at", "1.5e-5", "--checkpoint-every", "3e-6"]);
        assert!(o.status.success(), "a requested stop is a success: {}", text(&o.stderr));
        let message = text(&o.stderr);
        assert!(message.contains("at step 1500 of 4000") && message.contains("granula resume"), "{message}");
        assert_interrupted_summary(&resumed, "stop-at");
        assert!(!resumed.join("state.csv").exists(), "the final state must not be written before the end");
        let elsewhere = dir.join(format!("elsewhere-{first}-{second}"));
        let stopped_copy = dir.join(format!("stopped-{first}-{second}"));
        copy_dir(&resumed, &stopped_copy);
        let o = granula(&["resume", s(&resumed.join("checkpoint.bin")), "--threads", second]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        same_outputs(&straight, &resumed);
        let o = granula(&["resume", s(&stopped_copy.join("checkpoint.bin")), "--out", s(&elsewhere), "--threads", second]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        same_outputs(&straight, &elsewhere);
    }
}

#[test]
fn an_impact_stopped_half_way_and_resumed_is_bitwise_the_straight_impact() {
    let dir = fresh_dir("impact");
    let packing = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/rod_packing.csv");
    // 1804 steps; the snapshot at 35 µs falls after the stop.
    let impact = |out: &Path, threads: &str, extra: &[&str]| {
        let mut args = vec!["impact", "--packing", s(&packing), "--t-end", "4e-5", "--out", s(out), "--threads", threads];
        args.extend_from_slice(extra);
        granula(&args)
    };
    let straight = dir.join("straight");
    let o = impact(&straight, "1", &[]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(straight.join("snapshot_0001578.vtp").exists(), "the 35 µs snapshot should be written");
    for (first, second, stop) in [("2", "1", "2e-5"), ("1", "2", "3.6e-5")] {
        let resumed = dir.join(format!("resumed-{first}-{second}"));
        let o = impact(&resumed, first, &["--stop-at", stop, "--checkpoint-every", "5e-6"]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        assert_interrupted_summary(&resumed, "stop-at");
        let o = granula(&["resume", s(&resumed.join("checkpoint.bin")), "--threads", second]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        same_outputs(&straight, &resumed);
    }
}

/// Runs the scene in a child, delivers `signal` once its first checkpoint exists, and
/// returns the child's output.
fn interrupted(scene: &Path, out: &Path, threads: &str, signal: &str) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_granula"))
        .args(["run", s(scene), "--out", s(out), "--threads", threads, "--checkpoint-every", "2e-6"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the granula binary starts");
    let started = std::time::Instant::now();
    while !out.join("checkpoint.bin").exists() {
        assert!(started.elapsed().as_secs() < 120, "no checkpoint after 2 minutes");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let killed = Command::new("kill").args([signal, &child.id().to_string()]).status().expect("kill runs");
    assert!(killed.success());
    child.wait_with_output().expect("the child ends")
}

#[test]
fn sigint_and_sigterm_stop_with_a_checkpoint_and_the_resumed_run_is_bitwise_the_straight_run() {
    let dir = fresh_dir("signal");
    // 60 000 steps (about a second on one core): the signal arrives long before the end.
    let scene = scene(&dir, "6e-4", 20_000);
    let straight = dir.join("straight");
    let o = granula(&["run", s(&scene), "--out", s(&straight), "--threads", "1"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for (signal, threads, resume_threads) in [("-INT", "1", "2"), ("-TERM", "2", "1")] {
        let out = dir.join(format!("interrupted{signal}"));
        let o = interrupted(&scene, &out, threads, signal);
        let message = text(&o.stderr);
        assert_eq!(o.status.code(), Some(130), "{signal}: {message}");
        assert!(message.contains("interrupted at step") && message.contains("granula resume"), "{message}");
        assert_interrupted_summary(&out, "signal");
        for csv in ["walls.csv", "energy.csv"] {
            let bytes = fs::read(out.join(csv)).expect("csv");
            assert_eq!(bytes.last(), Some(&b'\n'), "{csv} must end with a whole row");
        }
        let o = granula(&["resume", s(&out.join("checkpoint.bin")), "--threads", resume_threads]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        same_outputs(&straight, &out);
    }
}

#[test]
fn damaged_checkpoints_and_changed_outputs_are_refused_and_a_failed_checkpoint_keeps_the_previous() {
    let dir = fresh_dir("refusals");
    let scene = scene(&dir, "1e-5", 0);
    let straight = dir.join("straight");
    assert!(granula(&["run", s(&scene), "--out", s(&straight), "--threads", "1"]).status.success());
    let stopped = dir.join("stopped");
    assert!(granula(&["run", s(&scene), "--out", s(&stopped), "--threads", "1", "--stop-at", "4e-6"]).status.success());
    let checkpoint = fs::read(stopped.join("checkpoint.bin")).expect("checkpoint");
    let refused = |name: &str, bytes: &[u8], expected: &str| {
        let path = dir.join(name);
        fs::write(&path, bytes).expect("write");
        let o = granula(&["resume", s(&path), "--out", s(&dir.join(format!("{name}-out")))]);
        let message = text(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {message}");
        assert!(message.contains(expected) && message.contains(name), "{name}: expected `{expected}` in: {message}");
    };
    refused("truncated.bin", &checkpoint[..checkpoint.len() - 100], "truncated");
    let mut flipped = checkpoint.clone();
    flipped[checkpoint.len() / 2] ^= 0x04;
    refused("flipped.bin", &flipped, "corrupted");
    refused("not.bin", b"x,y,z,radius\n", "not a granula checkpoint");

    // Outputs edited after the checkpoint: refused, nothing resumed.
    let edited = dir.join("edited");
    copy_dir(&stopped, &edited);
    let walls = fs::read_to_string(edited.join("walls.csv")).expect("walls.csv");
    fs::write(edited.join("walls.csv"), walls.replacen("0.0", "1.0", 1)).expect("edit");
    let o = granula(&["resume", s(&edited.join("checkpoint.bin"))]);
    let message = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{message}");
    assert!(message.contains("walls.csv") && message.contains("changed since its checkpoint"), "{message}");
    assert!(!edited.join("state.csv").exists());

    // A checkpoint write that fails (its temporary file is blocked by a directory): the run
    // fails naming the file, and the previous checkpoint still resumes to the right end.
    let blocked = dir.join("blocked");
    copy_dir(&stopped, &blocked);
    fs::create_dir(blocked.join("checkpoint.tmp")).expect("blocking dir");
    let o = granula(&["resume", s(&blocked.join("checkpoint.bin")), "--checkpoint-every", "1e-6"]);
    let message = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{message}");
    assert!(message.contains("checkpoint.bin"), "{message}");
    fs::remove_dir(blocked.join("checkpoint.tmp")).expect("unblock");
    let o = granula(&["resume", s(&blocked.join("checkpoint.bin"))]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    same_outputs(&straight, &blocked);
}
