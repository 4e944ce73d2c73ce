//! Machine-checked lemmas of granula (issue 7; `proofs/README.md` says what is proved and
//! what is assumed): every SMT-LIB 2 file under `proofs/` is run through the `z3` solver,
//! which must answer `unsat` for each `(check-sat)` (the negated claim has no model: proved)
//! or, for the lemmas that document a false shortcut, `sat` (refuted, with a counterexample).
//!
//! * [`LEMMAS`] registers every lemma: a hand-written file `proofs/<name>.smt2`, or one
//!   generated here from constants of the code (read through Rust: [`skin`], [`morton`],
//!   [`horizon`], [`newton`]) or from its marked code ([`accumulation`] parses the loop
//!   conditions of `scatter_pairs_range`, [`morton`] the steps of `spread` and `compact`),
//!   committed as `proofs/generated/<name>.smt2`. The committed copy must equal what the code
//!   generates now, so a changed constant shows up as a diff to review;
//!   `GRANULA_BLESS_PROOFS=1` rewrites the copies.
//! * A lemma that models code lists the marked regions it models ([`code`]) and records their
//!   fingerprints in its header: an edit of the code (not its formatting) fails
//!   `tests/code.rs` and names the lemmas to review.
//! * Deliberately false variants ([`false_variants`]) must not be proved: a failing proof is
//!   detected.
//! * z3 is required (Debian package `z3`; `.ci/run` installs it): without it the tests fail.
//!   Each file gets [`Z3_TIMEOUT_S`] seconds; the whole set takes well under a minute.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

pub mod accumulation;
pub mod code;
pub mod horizon;
pub mod morton;
pub mod newton;
pub mod skin;
pub mod smt;

/// Wall-clock limit of z3 per file, s.
pub const Z3_TIMEOUT_S: u32 = 60;

/// What z3 must answer for a lemma.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Status {
    /// `unsat` for every `(check-sat)`: the claim holds.
    Proved,
    /// `sat` for its single `(check-sat)`: the claim is false, as the lemma documents.
    Refuted,
}

impl Status {
    /// The `; Expect:` header line of a lemma file.
    pub fn header(self) -> &'static str {
        match self {
            Status::Proved => "; Expect: unsat (proved)",
            Status::Refuted => "; Expect: sat (refuted as intended)",
        }
    }

    /// The status column of the README table.
    pub fn readme(self) -> &'static str {
        match self {
            Status::Proved => "proved",
            Status::Refuted => "refuted as intended",
        }
    }
}

/// One lemma: a hand-written file `proofs/<name>.smt2`, or text generated from the code and
/// committed as `proofs/generated/<name>.smt2`.
#[derive(Clone, Copy, Debug)]
pub struct Lemma {
    pub name: &'static str,
    pub status: Status,
    pub generate: Option<fn() -> String>,
    /// The marked regions of the source the lemma models ([`code::REGIONS`]).
    pub code: &'static [&'static str],
}

const fn written(name: &'static str, status: Status) -> Lemma {
    Lemma { name, status, generate: None, code: &[] }
}

const fn generated(name: &'static str, status: Status, generate: fn() -> String) -> Lemma {
    Lemma { name, status, generate: Some(generate), code: &[] }
}

impl Lemma {
    /// The lemma, modelling the regions `code`.
    const fn models(self, code: &'static [&'static str]) -> Lemma {
        Lemma { code, ..self }
    }
}

use Status::{Proved, Refuted};

/// Every lemma, in the order of `proofs/README.md`.
pub const LEMMAS: &[Lemma] = &[
    written("skin_cauchy_schwarz", Proved),
    written("skin_expansion", Proved),
    written("skin_norm_product", Proved),
    written("skin_displacement_step", Proved),
    generated("skin_relative_displacement", Proved, skin::skin_relative_displacement),
    written("skin_core", Proved),
    generated("skin_safety", Proved, skin::skin_safety),
    written("skin_listed_pair", Proved),
    generated("skin_wall", Proved, skin::skin_wall),
    generated("skin_per_axis_refuted", Refuted, skin::skin_per_axis_refuted),
    written("horizon_frame", Proved),
    written("horizon_frame_rounding", Proved),
    written("horizon_stored", Proved).models(&["horizon_storage", "write_back_horizon", "set_frame_speeds"]),
    generated("horizon_travel_step", Proved, horizon::horizon_travel_step).models(&["horizon_formulas"]),
    written("horizon_relative_displacement", Proved),
    written("horizon_core", Proved),
    generated("horizon_safety", Proved, horizon::horizon_safety).models(&["horizon_formulas", "wake_test"]),
    written("horizon_distance_rounding", Proved),
    generated("horizon_travel_rounding", Proved, horizon::horizon_travel_rounding).models(&["horizon_formulas", "drifted"]),
    generated("horizon_rounding", Proved, horizon::horizon_rounding).models(&["horizon_formulas", "wake_test"]),
    written("coulomb_cap_magnitude", Proved),
    written("coulomb_cap_direction", Proved),
    written("coulomb_spring_reset", Proved),
    written("coulomb_cap_rounding_len2", Proved),
    written("coulomb_cap_rounding_scale", Proved),
    written("coulomb_cap_rounding_component", Proved),
    written("coulomb_cap_rounding_constant", Proved),
    written("coulomb_cap_rounding", Proved),
    written("coulomb_cap_float16_scale", Proved),
    written("coulomb_cap_float16_component", Proved),
    written("coulomb_cap_float16_overshoot", Refuted),
    written("damping_beta_range", Proved),
    written("damping_coefficients", Proved),
    written("damping_exact_bisection", Proved),
    written("damping_normal_power", Proved),
    written("damping_tangential_power", Proved),
    generated("morton_spread", Proved, morton::morton_spread).models(&["morton_codes"]),
    generated("morton_compact", Proved, morton::morton_compact).models(&["morton_codes"]),
    generated("morton_bijection", Proved, morton::morton_bijection).models(&["morton_codes"]),
    generated("morton_z_order", Proved, morton::morton_z_order).models(&["morton_codes"]),
    written("lanes_select", Proved).models(&["live_lanes", "live_or_zero"]),
    written("lanes_spring_keep", Proved).models(&["reject"]),
    written("lanes_all_zero", Proved).models(&["all_zero"]),
    written("lanes_all_zero_ordered_refuted", Refuted),
    written("lanes_compaction", Proved).models(&["reject", "wake_test"]),
    written("lanes_padding", Proved).models(&["reject", "chunk_lanes"]),
    written("lanes_zero_sum", Proved),
    generated("accumulation_range_order", Proved, accumulation::accumulation_range_order).models(&["scatter_pairs_range", "sum_lines_loops"]),
    written("accumulation_slot_test", Proved).models(&["sum_lines_loops"]),
    written("newton_sum_step", Proved),
    written("newton_sum_m4", Proved),
    generated("newton_total_csr", Proved, newton::newton_total_csr),
];

/// The lemma called `name`; panics if it is not registered.
pub fn lemma(name: &str) -> &'static Lemma {
    LEMMAS.iter().find(|l| l.name == name).unwrap_or_else(|| panic!("no lemma `{name}` in granula_proofs::LEMMAS"))
}

/// The directory `proofs/`.
pub fn proofs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf()
}

impl Lemma {
    /// Path relative to `proofs/`.
    pub fn file(&self) -> String {
        match self.generate {
            Some(_) => format!("generated/{}.smt2", self.name),
            None => format!("{}.smt2", self.name),
        }
    }

    /// The SMT-LIB text: generated now from the code (with the `; Code:` lines of the regions
    /// it models as they are now), or the hand-written file.
    pub fn text(&self) -> String {
        match self.generate {
            Some(generate) => code::with_header_lines(&generate(), &code::header_lines(self.code)),
            None => self.committed(),
        }
    }

    /// The text of the file under `proofs/` (the committed copy, for a generated lemma).
    pub fn committed(&self) -> String {
        read(&proofs_dir().join(self.file()))
    }
}

/// The text of `path`; panics with the path if it cannot be read.
pub fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// z3's verdicts on one file and how long it took.
#[derive(Debug)]
pub struct Answer {
    pub verdicts: Vec<String>,
    pub output: String,
    pub seconds: f64,
}

/// Runs z3 on `text` (written to a temporary file first).
pub fn z3(name: &str, text: &str) -> Answer {
    let path = std::env::temp_dir().join(format!("granula-proof-{}-{name}.smt2", std::process::id()));
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    let start = Instant::now();
    let run = Command::new("z3").arg(format!("-T:{Z3_TIMEOUT_S}")).arg(&path).output();
    let seconds = start.elapsed().as_secs_f64();
    // Best effort: a leftover file in the temp directory is harmless.
    let _ = std::fs::remove_file(&path);
    let out = run.unwrap_or_else(|e| {
        panic!(
            "cannot run z3 ({e}): the proofs need the z3 solver; install it with \
             `apt-get update && apt-get install -y z3` (Debian package z3; .ci/run installs it)"
        )
    });
    let output = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let verdicts = output
        .lines()
        .map(str::trim)
        .filter(|l| matches!(*l, "sat" | "unsat" | "unknown" | "timeout"))
        .map(String::from)
        .collect();
    Answer { verdicts, output, seconds }
}

/// Whether z3's answer is the expected one for a lemma with `checks` `(check-sat)`s.
pub fn answered(status: Status, checks: usize, a: &Answer) -> bool {
    let all = |v: &str| a.verdicts.len() == checks && a.verdicts.iter().all(|x| x == v);
    checks >= 1
        && !a.output.contains("(error")
        && match status {
            Status::Proved => all("unsat"),
            Status::Refuted => checks == 1 && all("sat"),
        }
}

/// Checks every lemma whose name starts with `prefix` (generated ones as the code generates
/// them now); prints each verdict and time, and panics if any answer is not the expected one.
pub fn check_group(prefix: &str) {
    let mut failures = Vec::new();
    let mut total = 0.0;
    for lemma in LEMMAS.iter().filter(|l| l.name.starts_with(prefix)) {
        let text = lemma.text();
        assert!(text.contains(lemma.status.header()), "{}: header must say `{}`", lemma.file(), lemma.status.header());
        let a = z3(lemma.name, &text);
        total += a.seconds;
        let ok = answered(lemma.status, text.matches("(check-sat)").count(), &a);
        println!("{:<34} {:<20} {:6.2} s  {}", lemma.name, lemma.status.readme(), a.seconds, if ok { "ok" } else { "FAILED" });
        if !ok {
            failures.push(format!("{} (expected {}): z3 said\n{}", lemma.file(), lemma.status.readme(), a.output));
        }
    }
    println!("{prefix}*: {total:.2} s of z3");
    assert!(failures.is_empty(), "lemmas not checked:\n{}", failures.join("\n"));
}

/// The deliberately false variants, each of which z3 must refute (`sat`): the same
/// generators with a wrong constant, and hand-written lemmas without an assumption.
pub fn false_variants() -> Vec<(&'static str, String)> {
    let mut corrupted = granula_kernels::morton::SPREAD_MASKS;
    corrupted[2] &= corrupted[2] - 1; // clear the lowest set bit: bit 0 of v is lost
    vec![
        ("skin_relative_displacement_fraction_0_6", skin::relative_displacement_lemma(0.6)),
        ("skin_wall_fraction_1_1", skin::wall_lemma(1.1)),
        ("morton_spread_wrong_mask", morton::spread_lemma(&corrupted)),
        // The horizon of a pair counting only particle i's travel: j may have moved.
        ("horizon_safety_without_travel_j", horizon::horizon_safety_lemma(false)),
        // No relative margin: the rounding of the gap and of the contact test is uncovered.
        ("horizon_rounding_margin_0", horizon::horizon_rounding_lemma(0.0)),
        // A slot range that ignores the pairs whose first slot lies below it.
        ("accumulation_range_without_incoming", accumulation::accumulation_lemma(false)),
        // A stored horizon stepped the wrong way in its bits (up for a positive f32).
        ("horizon_stored_wrong_step", stored_wrong_step()),
        // The one-comparison slot test of a range whose end `lo + len` wraps.
        ("accumulation_slot_test_wrapping_range", slot_test_wrapping_range()),
    ]
}

/// The first check of `proofs/horizon_stored.smt2` with the stored horizon's step reversed.
fn stored_wrong_step() -> String {
    let text = lemma("horizon_stored").committed();
    let first = text.split("(reset)").next().expect("a first check");
    let right = "(ite positive (bvsub b #x00000001) (bvadd b #x00000001))";
    assert!(first.contains(right), "proofs/horizon_stored.smt2 no longer steps the horizon by `{right}`");
    first.replace(right, "(ite positive (bvadd b #x00000001) (bvsub b #x00000001))")
}

/// `proofs/accumulation_slot_test.smt2` without its assumption that `lo + len` does not wrap.
fn slot_test_wrapping_range() -> String {
    let text = lemma("accumulation_slot_test").committed();
    let assumption = "(assert (bvule lo hi))\n";
    assert!(text.contains(assumption), "proofs/accumulation_slot_test.smt2 no longer assumes `{assumption}`");
    text.replace(assumption, "")
}

/// Whether `GRANULA_BLESS_PROOFS` is set: the tests then rewrite the generated copies and the
/// recorded fingerprints instead of comparing them.
pub fn blessing() -> bool {
    std::env::var_os("GRANULA_BLESS_PROOFS").is_some()
}
