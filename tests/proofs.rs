//! Machine-checked lemmas (issue 7; `proofs/README.md` says what is proved and what is
//! assumed): every SMT-LIB 2 file under `proofs/` is run through the `z3` solver, which must
//! answer `unsat` for each `(check-sat)` (the negated claim has no model: proved) or, for
//! the lemmas that document a false shortcut, `sat` (refuted, with a counterexample).
//!
//! * Lemmas that involve constants of the code are generated here from those constants:
//!   [`REBUILD_FRACTION`], the Morton masks, [`BITS`], [`MAX_COORD`] and the shift sequence
//!   of `spread`/`compact` (parsed from `kernels/src/morton.rs`), the entry order of the
//!   [`Csr`] index that `accumulate_pairs` sums in, [`HORIZON_MARGIN`] and
//!   [`TRAVEL_ROUNDING`] (with the statements of `kernels/src/horizon.rs` that use them), and
//!   the loop conditions of `scatter_pairs_range` (parsed from `kernels/src/reference.rs`).
//!   The committed copy under
//!   `proofs/generated/` must equal what the code generates now, so a changed constant
//!   shows up as a diff to review; `GRANULA_BLESS_PROOFS=1` rewrites the copies.
//! * Deliberately false lemmas (the skin step with fraction 0.6, a Morton mask with a bit
//!   cleared, a horizon without one particle's travel, no horizon margin, a slot range
//!   without its incoming pairs) must not be proved: a failing proof is detected.
//! * z3 is required (Debian package `z3`; `.ci/run` installs it): without it the tests fail.
//!   Each file gets `-T:60` seconds; the whole set takes well under a minute.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use granula::kernels::horizon::{HORIZON_MARGIN, TRAVEL_ROUNDING};
use granula::kernels::morton::{BITS, MAX_COORD, SPREAD_MASKS};
use granula::internals::neighbour::Csr;
use granula::world::{REBUILD_FRACTION, WALL_REBUILD_FRACTION};

/// Wall-clock limit of z3 per file, s.
const Z3_TIMEOUT_S: u32 = 60;

/// The source of `spread`, `compact`, `encode` and `decode`, whose statements the Morton
/// lemmas are generated from.
const MORTON_RS: &str = include_str!("../kernels/src/morton.rs");

/// The sources whose statements the horizon, lane-masking and accumulation lemmas model: each
/// generator (or, for the hand-written lane lemmas, [`lane_masking_lemmas`]) checks that the
/// statements it models are still there, so that an edit of them fails here and points to the
/// lemma to review.
const HORIZON_RS: &str = include_str!("../kernels/src/horizon.rs");
const KERNEL_RS: &str = include_str!("../kernels/src/simd/kernel.rs");
const ACCUMULATE_RS: &str = include_str!("../kernels/src/simd/accumulate.rs");
const REFERENCE_RS: &str = include_str!("../kernels/src/reference.rs");
const INTEGRATE_RS: &str = include_str!("../kernels/src/integrate.rs");
const WORLD_RS: &str = include_str!("../src/world.rs");

/// What z3 must answer for a lemma.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Status {
    /// `unsat` for every `(check-sat)`: the claim holds.
    Proved,
    /// `sat` for its single `(check-sat)`: the claim is false, as the lemma documents.
    Refuted,
}

impl Status {
    /// The `; Expect:` header line of a lemma file.
    fn header(self) -> &'static str {
        match self {
            Status::Proved => "; Expect: unsat (proved)",
            Status::Refuted => "; Expect: sat (refuted as intended)",
        }
    }

    /// The status column of the README table.
    fn readme(self) -> &'static str {
        match self {
            Status::Proved => "proved",
            Status::Refuted => "refuted as intended",
        }
    }
}

/// One lemma: a hand-written file `proofs/<name>.smt2`, or text generated from the code and
/// committed as `proofs/generated/<name>.smt2`.
struct Lemma {
    name: &'static str,
    status: Status,
    generate: Option<fn() -> String>,
}

const fn written(name: &'static str, status: Status) -> Lemma {
    Lemma { name, status, generate: None }
}

const fn generated(name: &'static str, status: Status, generate: fn() -> String) -> Lemma {
    Lemma { name, status, generate: Some(generate) }
}

/// Every lemma, in the order of `proofs/README.md`.
const LEMMAS: &[Lemma] = &[
    written("skin_cauchy_schwarz", Status::Proved),
    written("skin_expansion", Status::Proved),
    written("skin_norm_product", Status::Proved),
    written("skin_displacement_step", Status::Proved),
    generated("skin_relative_displacement", Status::Proved, skin_relative_displacement),
    written("skin_core", Status::Proved),
    generated("skin_safety", Status::Proved, skin_safety),
    written("skin_listed_pair", Status::Proved),
    generated("skin_wall", Status::Proved, skin_wall),
    generated("skin_per_axis_refuted", Status::Refuted, skin_per_axis_refuted),
    written("horizon_frame", Status::Proved),
    written("horizon_frame_rounding", Status::Proved),
    written("horizon_stored", Status::Proved),
    generated("horizon_travel_step", Status::Proved, horizon_travel_step),
    written("horizon_relative_displacement", Status::Proved),
    written("horizon_core", Status::Proved),
    generated("horizon_safety", Status::Proved, horizon_safety),
    written("horizon_distance_rounding", Status::Proved),
    generated("horizon_travel_rounding", Status::Proved, horizon_travel_rounding),
    generated("horizon_rounding", Status::Proved, horizon_rounding),
    written("coulomb_cap_magnitude", Status::Proved),
    written("coulomb_cap_direction", Status::Proved),
    written("coulomb_spring_reset", Status::Proved),
    written("coulomb_cap_rounding_len2", Status::Proved),
    written("coulomb_cap_rounding_scale", Status::Proved),
    written("coulomb_cap_rounding_component", Status::Proved),
    written("coulomb_cap_rounding_constant", Status::Proved),
    written("coulomb_cap_rounding", Status::Proved),
    written("coulomb_cap_float16_scale", Status::Proved),
    written("coulomb_cap_float16_component", Status::Proved),
    written("coulomb_cap_float16_overshoot", Status::Refuted),
    written("damping_beta_range", Status::Proved),
    written("damping_coefficients", Status::Proved),
    written("damping_exact_bisection", Status::Proved),
    written("damping_normal_power", Status::Proved),
    written("damping_tangential_power", Status::Proved),
    generated("morton_spread", Status::Proved, morton_spread),
    generated("morton_compact", Status::Proved, morton_compact),
    generated("morton_bijection", Status::Proved, morton_bijection),
    generated("morton_z_order", Status::Proved, morton_z_order),
    written("lanes_select", Status::Proved),
    written("lanes_spring_keep", Status::Proved),
    written("lanes_all_zero", Status::Proved),
    written("lanes_all_zero_ordered_refuted", Status::Refuted),
    written("lanes_compaction", Status::Proved),
    written("lanes_padding", Status::Proved),
    written("lanes_zero_sum", Status::Proved),
    generated("accumulation_range_order", Status::Proved, accumulation_range_order),
    written("accumulation_slot_test", Status::Proved),
    written("newton_sum_step", Status::Proved),
    written("newton_sum_m4", Status::Proved),
    generated("newton_total_csr", Status::Proved, newton_total_csr),
];

fn proofs_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("proofs")
}

impl Lemma {
    /// Path relative to `proofs/`.
    fn file(&self) -> String {
        match self.generate {
            Some(_) => format!("generated/{}.smt2", self.name),
            None => format!("{}.smt2", self.name),
        }
    }

    /// The SMT-LIB text: generated now from the code, or the hand-written file.
    fn text(&self) -> String {
        match self.generate {
            Some(generate) => generate(),
            None => read(&proofs_dir().join(self.file())),
        }
    }
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// z3's verdicts on one file and how long it took.
struct Answer {
    verdicts: Vec<String>,
    output: String,
    seconds: f64,
}

/// Runs z3 on `text` (written to a temporary file first).
fn z3(name: &str, text: &str) -> Answer {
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
fn answered(status: Status, checks: usize, a: &Answer) -> bool {
    let all = |v: &str| a.verdicts.len() == checks && a.verdicts.iter().all(|x| x == v);
    checks >= 1
        && !a.output.contains("(error")
        && match status {
            Status::Proved => all("unsat"),
            Status::Refuted => checks == 1 && all("sat"),
        }
}

/// Checks every lemma whose name starts with `prefix`; prints each verdict and time.
fn check_group(prefix: &str) {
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

#[test]
fn skin_safety_lemmas() {
    check_group("skin_");
}

#[test]
fn coulomb_cap_lemmas() {
    check_group("coulomb_");
}

#[test]
fn damping_lemmas() {
    check_group("damping_");
}

#[test]
fn morton_lemmas() {
    check_group("morton_");
}

#[test]
fn newton_third_law_lemmas() {
    check_group("newton_");
}

/// `horizon_stored` models the two conversions of `kernels/src/horizon.rs` to the list's
/// f32 columns; `write_back` and the list build store through them.
#[test]
fn contact_horizon_lemmas() {
    for statement in [
        "let below = if bits >> 31 == 0 { bits.wrapping_sub(1) } else { bits + 1 };",
        "f32::from_bits(if f64::from(stored) > h { below } else { bits })",
        "let above = if bits >> 31 == 0 { bits + 1 } else { bits - 1 };",
        "f32::from_bits(if f64::from(stored) < w { above } else { bits })",
    ] {
        code_has(HORIZON_RS, "horizon.rs", statement, "horizon_stored.smt2");
    }
    for statement in ["horizon::stored_horizon(pair_horizon(p, i, j, reach))", "horizon::stored_speed(horizon::frame_speed(frame(i), frame(j)))"] {
        assert!(WORLD_RS.contains(statement), "src/world.rs no longer contains `{statement}`, which proofs/horizon_stored.smt2 assumes");
    }
    check_group("horizon_");
}

/// The hand-written lane lemmas model statements of `kernels/src/simd/kernel.rs` and
/// `kernels/src/horizon.rs`; this checks that the statements are still there (an edit of one
/// fails here and names the lemma to review), then runs the lemmas.
#[test]
fn lane_masking_lemmas() {
    let modelled = [
        (KERNEL_RS, "simd/kernel.rs", "lanes_spring_keep", "let bit = mask >> l & 1;"),
        (KERNEL_RS, "simd/kernel.rs", "lanes_spring_keep", "let keep = 0u64.wrapping_sub(u64::from(bit));"),
        (KERNEL_RS, "simd/kernel.rs", "lanes_spring_keep", "springs.set(kl as usize, s.map(|x| f64::from_bits(x.to_bits() & keep)));"),
        (KERNEL_RS, "simd/kernel.rs", "lanes_compaction", "maybe[count] = k[l];"),
        (KERNEL_RS, "simd/kernel.rs", "lanes_compaction", "count += bit as usize;"),
        (HORIZON_RS, "horizon.rs", "lanes_compaction", "out[count] = k as u32;"),
        (HORIZON_RS, "horizon.rs", "lanes_compaction", "count += usize::from(sum >= f64::from(horizons[k]));"),
        (KERNEL_RS, "simd/kernel.rs", "lanes_all_zero", "let any = x.chunks_exact(4).fold(f64x4::splat(0.0), |a, c| a | f64x4::from(c));"),
        (KERNEL_RS, "simd/kernel.rs", "lanes_all_zero", "any.simd_ne(f64x4::splat(0.0)).to_bitmask() == 0"),
        (KERNEL_RS, "simd/kernel.rs", "lanes_select", "let live_or_zero = |v: V| live.select(v, zero);"),
        (KERNEL_RS, "simd/kernel.rs", "lanes_select", "let live = touching & k_t.gt(zero);"),
        (KERNEL_RS, "simd/kernel.rs", "lanes_padding", "let k: [u32; N] = per_lane(|l| (full + l).min(len - 1) as u32);"),
        (KERNEL_RS, "simd/kernel.rs", "lanes_padding", "let lane = |l: usize| first + l.min(valid - 1);"),
        (KERNEL_RS, "simd/kernel.rs", "lanes_padding", "V::splat(c.valid as f64).gt(lane_index)"),
    ];
    for (source, file, lemma, statement) in modelled {
        code_has(source, file, statement, lemma);
    }
    check_group("lanes_");
}

/// The accumulation lemmas take their loop conditions from the reference's
/// `scatter_pairs_range`. The SIMD path's one-line-per-slot form
/// (`kernels/src/simd/accumulate.rs`) has the same loops, with one comparison in place of
/// each of the reference's slot tests: `proofs/accumulation_slot_test.smt2` proves that it
/// decides as the reference's three conditions (the ones checked here) do.
#[test]
fn accumulation_order_lemmas() {
    let conditions = scatter_conditions().map(|(code, _)| code);
    assert_eq!(
        conditions.each_ref().map(String::as_str),
        ["j < lo || j >= hi", "i >= hi", "j < hi"],
        "reference.rs scatter_pairs_range changed its slot tests: review proofs/accumulation_slot_test.smt2 \
         (which states the reference's tests) against them, then update them here"
    );
    for statement in [
        "let line_of = |x: u32| Some((x as usize).wrapping_sub(lo)).filter(|&s| s < len);",
        "for k in 0..own.min(n) {",
        "let Some(j) = line_of(pair_j[k]) else { continue };",
        "if in_contact[k] {",
        "for k in own..n {",
        "let Some(i) = line_of(pair_i[k]) else { break };",
        "if !in_contact[k] {",
        "if let Some(j) = line_of(pair_j[k]) {",
    ] {
        code_has(ACCUMULATE_RS, "simd/accumulate.rs", statement, "accumulation_*");
    }
    check_group("accumulation_");
}

/// The same generators with a wrong constant: z3 must find the counterexample.
#[test]
fn false_lemmas_are_not_proved() {
    let mut corrupted = SPREAD_MASKS;
    corrupted[2] &= corrupted[2] - 1; // clear the lowest set bit: bit 0 of v is lost
    let cases = [
        ("skin_relative_displacement_fraction_0_6", relative_displacement_lemma(0.6)),
        ("skin_wall_fraction_1_1", wall_lemma(1.1)),
        ("morton_spread_wrong_mask", spread_lemma(&corrupted)),
        // The horizon of a pair counting only particle i's travel: j may have moved.
        ("horizon_safety_without_travel_j", horizon_safety_lemma(false)),
        // No relative margin: the rounding of the gap and of the contact test is uncovered.
        ("horizon_rounding_margin_0", horizon_rounding_lemma(0.0)),
        // A slot range that ignores the pairs whose first slot lies below it.
        ("accumulation_range_without_incoming", accumulation_lemma(false)),
        // A stored horizon stepped the wrong way in its bits (up for a positive f32).
        ("horizon_stored_wrong_step", stored_wrong_step()),
        // The one-comparison slot test of a range whose end `lo + len` wraps.
        ("accumulation_slot_test_wrapping_range", slot_test_wrapping_range()),
    ];
    for (name, text) in cases {
        let a = z3(name, &text);
        println!("{name:<40} {:?} {:6.2} s", a.verdicts, a.seconds);
        assert_eq!(a.verdicts, ["sat"], "{name}: a false lemma must be refuted, z3 said\n{}", a.output);
    }
}

/// The first check of `proofs/horizon_stored.smt2` with the stored horizon's step reversed.
fn stored_wrong_step() -> String {
    let text = std::fs::read_to_string(proofs_dir().join("horizon_stored.smt2")).expect("proofs/horizon_stored.smt2");
    let first = text.split("(reset)").next().expect("a first check");
    let right = "(ite positive (bvsub b #x00000001) (bvadd b #x00000001))";
    assert!(first.contains(right), "proofs/horizon_stored.smt2 no longer steps the horizon by `{right}`");
    first.replace(right, "(ite positive (bvadd b #x00000001) (bvsub b #x00000001))")
}

/// `proofs/accumulation_slot_test.smt2` without its assumption that `lo + len` does not wrap.
fn slot_test_wrapping_range() -> String {
    let text = read(&proofs_dir().join("accumulation_slot_test.smt2"));
    let assumption = "(assert (bvule lo hi))\n";
    assert!(text.contains(assumption), "proofs/accumulation_slot_test.smt2 no longer assumes `{assumption}`");
    text.replace(assumption, "")
}

/// The committed copies of the generated lemmas are what the code generates now.
#[test]
fn generated_lemmas_match_committed_copies() {
    let bless = std::env::var_os("GRANULA_BLESS_PROOFS").is_some();
    let mut stale = Vec::new();
    for lemma in LEMMAS.iter().filter(|l| l.generate.is_some()) {
        let path = proofs_dir().join(lemma.file());
        let now = lemma.text();
        if bless {
            std::fs::write(&path, &now).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
        } else if std::fs::read_to_string(&path).ok().as_deref() != Some(now.as_str()) {
            stale.push(format!("proofs/{}", lemma.file()));
        }
    }
    assert!(
        stale.is_empty(),
        "the code now generates different lemmas than the committed {}: a constant of the code changed; \
         review, then run `GRANULA_BLESS_PROOFS=1 cargo test --release --test proofs` to update them",
        stale.join(", ")
    );
}

/// Every file under `proofs/` is a registered lemma with the header fields, and the README
/// table lists exactly the registered lemmas with their file and status.
#[test]
fn every_lemma_is_registered_and_documented() {
    let mut on_disk = Vec::new();
    for dir in ["", "generated"] {
        for entry in std::fs::read_dir(proofs_dir().join(dir)).expect("proofs/ exists") {
            let name = entry.expect("readable directory").file_name().into_string().expect("UTF-8 file name");
            if name.ends_with(".smt2") {
                on_disk.push(if dir.is_empty() { name } else { format!("{dir}/{name}") });
            }
        }
    }
    let mut registered: Vec<String> = LEMMAS.iter().map(Lemma::file).collect();
    on_disk.sort();
    registered.sort();
    assert_eq!(on_disk, registered, "files under proofs/ and the lemmas of tests/proofs.rs differ");
    for lemma in LEMMAS {
        let text = read(&proofs_dir().join(lemma.file()));
        for field in ["; Lemma: ", "; Justifies: ", "; Assumes: ", "; Kind: ", lemma.status.header()] {
            assert!(text.contains(field), "{}: header lacks `{field}`", lemma.file());
        }
    }
    let readme = read(&proofs_dir().join("README.md"));
    let rows: Vec<Vec<&str>> = readme
        .lines()
        .filter(|l| l.starts_with('|') && l.contains(".smt2`"))
        .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
        .collect();
    let table: Vec<(String, String, String)> = rows
        .iter()
        .map(|r| (r[0].trim_matches('`').to_string(), r[1].trim_matches('`').to_string(), r[r.len() - 1].to_string()))
        .collect();
    let expected: Vec<(String, String, String)> =
        LEMMAS.iter().map(|l| (l.name.to_string(), l.file(), l.status.readme().to_string())).collect();
    assert_eq!(table, expected, "proofs/README.md table (lemma | file | justifies | status) is out of date");
}

// ---------------------------------------------------------------------------------------
// Generated lemmas: skin safety (REBUILD_FRACTION).

/// `x` as an exact SMT-LIB real (every finite f64 is an integer over a power of two).
fn smt_real(x: f64) -> String {
    assert!(x.is_finite() && x >= 0.0, "{x} is not a finite non-negative constant");
    let (mut num, mut den) = (x, 1u128);
    while num.fract() != 0.0 {
        num *= 2.0;
        den *= 2;
    }
    assert!(num < 2f64.powi(100), "{x} is too large for this printer");
    if den == 1 {
        format!("{num:.1}")
    } else {
        format!("(/ {num:.1} {den}.0)")
    }
}

/// `|dx_i|, |dx_j| <= f s` and `dx_i . dx_j >= -|dx_i| |dx_j|` imply `|dx_i - dx_j|^2 <= s^2`.
fn relative_displacement_lemma(fraction: f64) -> String {
    let f = smt_real(fraction);
    format!(
        "; Lemma: skin_relative_displacement -- two particles that have each moved at most
;   f s since the build (f = REBUILD_FRACTION = {fraction}) relative to the list's frame
;   (dx_k = x_k' - x_k - V t, V the frame velocity fixed at the build: the common V t cancels
;   from x_i - x_j, horizon_frame with f_i = f_j = V) have approached each other by at
;   most s: with ni = |dx_i|, nj = |dx_j| <= f s and q = dx_i . dx_j >= -ni nj
;   (skin_cauchy_schwarz + skin_norm_product), |dx_i - dx_j|^2 = Ui - 2q + Uj <= s^2
;   (skin_expansion). Holds for f <= 1/2 only: with f = 0.6 z3 finds a counterexample.
; Justifies: granula::world::REBUILD_FRACTION and the rebuild test of
;   World::update_contacts (`stats.frame_displacement > REBUILD_FRACTION * skin`).
; Assumes: real arithmetic; ni, nj are the norms of the displacements (Ui = ni^2,
;   Uj = nj^2); s >= 0.
; Kind: real arithmetic (QF_NRA), scalar. Generated by tests/proofs.rs from
;   REBUILD_FRACTION; do not edit (GRANULA_BLESS_PROOFS=1 regenerates it).
{expect}
(set-logic QF_NRA)
(declare-const Ui Real)
(declare-const Uj Real)
(declare-const q Real)
(declare-const ni Real)
(declare-const nj Real)
(declare-const s Real)
(define-fun f () Real {f})
(assert (>= s 0.0))
(assert (and (>= ni 0.0) (= (* ni ni) Ui)))
(assert (and (>= nj 0.0) (= (* nj nj) Uj)))
(assert (<= ni (* f s)))
(assert (<= nj (* f s)))
(assert (>= q (- (* ni nj))))
(assert (not (<= (+ Ui (* -2.0 q) Uj) (* s s))))
(check-sat)
",
        expect = Status::Proved.header()
    )
}

fn skin_relative_displacement() -> String {
    relative_displacement_lemma(REBUILD_FRACTION)
}

fn skin_safety() -> String {
    format!(
        "; Lemma: skin_safety -- a pair that was not listed cannot be in contact before the next
;   rebuild: if |x_i - x_j| >= R_i + R_j + s at build time and each particle has since moved
;   at most REBUILD_FRACTION s = {fraction} s relative to the list's frame (V t, V fixed at
;   the build, which cancels from x_i - x_j), then |x_i' - x_j'| >= R_i + R_j (overlap
;   delta <= 0: no contact). Assembled from instances of the step lemmas, over the scalar
;   atoms they relate: with d = x_i - x_j, e = dx_i - dx_j:
;     N = |d + e|^2 = D + 2p + E, E = Ui - 2q + Uj        (skin_expansion)
;     p^2 <= D E, q^2 <= Ui Uj                             (skin_cauchy_schwarz)
;     p >= -a b, q >= -ni nj                               (skin_norm_product)
;     E <= s^2                                             (skin_relative_displacement)
;     a >= R + s, b^2 <= s^2, p >= -a b => N >= R^2        (skin_core)
;   where a = |d|, b = |e|, ni = |dx_i|, nj = |dx_j| (dx_k = x_k' - x_k - V t). The
;   hypothesis ni, nj <= f s is the rebuild rule: no rebuild while Sum max_k |v_k - V| dt
;   <= f s, and each particle has moved at most that relative to V t
;   (skin_displacement_step with v - V for v, by induction over the steps since the build).
; Justifies: granula::world::REBUILD_FRACTION, World::update_contacts (Verlet mode skips the
;   pairs that CellSearch::find did not list with margin = skin).
; Assumes: real arithmetic for positions, displacements, the accumulated sum and the
;   listing test d2 < reach^2 (its rounding could hide an overlap of order u (R + s),
;   physically nil; not proved); CellSearch::find lists every pair closer than
;   R_i + R_j + s (tested against brute force in tests/neighbour.rs, not proved);
;   R_i, R_j >= 0, s >= 0.
; Kind: real arithmetic (QF_NRA), 3-D statement via scalar atoms. Generated by
;   tests/proofs.rs from REBUILD_FRACTION; do not edit (GRANULA_BLESS_PROOFS=1 regenerates it).
{expect}
(set-logic QF_NRA)
(declare-const D Real)
(declare-const E Real)
(declare-const p Real)
(declare-const N Real)
(declare-const Ui Real)
(declare-const Uj Real)
(declare-const q Real)
(declare-const Ri Real)
(declare-const Rj Real)
(declare-const s Real)
(declare-const a Real)
(declare-const b Real)
(declare-const ni Real)
(declare-const nj Real)
(define-fun f () Real {f})
(define-fun R () Real (+ Ri Rj))
(assert (and (>= Ri 0.0) (>= Rj 0.0) (>= s 0.0)))
(assert (and (>= a 0.0) (= (* a a) D)))
(assert (and (>= b 0.0) (= (* b b) E)))
(assert (and (>= ni 0.0) (= (* ni ni) Ui)))
(assert (and (>= nj 0.0) (= (* nj nj) Uj)))
; not listed at build time
(assert (>= a (+ R s)))
; no rebuild yet: each particle has moved at most f s
(assert (<= ni (* f s)))
(assert (<= nj (* f s)))
; skin_expansion
(assert (= N (+ D (* 2.0 p) E)))
(assert (= E (+ Ui (* -2.0 q) Uj)))
; skin_cauchy_schwarz
(assert (<= (* p p) (* D E)))
(assert (<= (* q q) (* Ui Uj)))
; skin_norm_product
(assert (=> (<= (* p p) (* D E)) (>= p (- (* a b)))))
(assert (=> (<= (* q q) (* Ui Uj)) (>= q (- (* ni nj)))))
; skin_relative_displacement
(assert (=> (and (<= ni (* f s)) (<= nj (* f s)) (>= q (- (* ni nj)))) (<= (+ Ui (* -2.0 q) Uj) (* s s))))
; skin_core
(assert (=> (and (>= a (+ R s)) (<= (* b b) (* s s)) (>= p (- (* a b)))) (>= (+ (* a a) (* 2.0 p) (* b b)) (* R R))))
(assert (not (>= N (* R R))))
(check-sat)
",
        fraction = REBUILD_FRACTION,
        f = smt_real(REBUILD_FRACTION),
        expect = Status::Proved.header()
    )
}

fn skin_wall() -> String {
    wall_lemma(WALL_REBUILD_FRACTION)
}

/// A sphere at distance `>= R + s` from a fixed wall that has moved at most `f s` does not
/// touch it (a 1-Lipschitz distance).
fn wall_lemma(fraction: f64) -> String {
    format!(
        "; Lemma: skin_wall -- a sphere that was not listed against a fixed wall cannot touch it
;   before the next rebuild: if its distance to the wall was d0 >= R + s at build time, the
;   distance changes by at most the sphere's displacement n (d0 - d1 <= n: the distance to
;   a fixed set is 1-Lipschitz) and n <= f s (f = WALL_REBUILD_FRACTION = {fraction}), then
;   its overlap R - d1 <= 0: no contact. n <= Sum v_max dt by skin_displacement_step (V = 0:
;   the walls do not move). Holds for f <= 1 only.
; Justifies: granula::world::WALL_REBUILD_FRACTION and the wall part of the rebuild test of
;   World::update_contacts (`stats.displacement > WALL_REBUILD_FRACTION * skin`; the wall
;   candidates are listed with margin = skin by World::rebuild).
; Assumes: real arithmetic; WallShape::surface returns the distance to the wall's surface,
;   1-Lipschitz where spheres can be (true of the built-in shapes; documented for custom
;   ones); R >= 0, s >= 0.
; Kind: real arithmetic (QF_LRA), scalar. Generated by tests/proofs.rs from
;   WALL_REBUILD_FRACTION; do not edit (GRANULA_BLESS_PROOFS=1 regenerates it).
{expect}
(set-logic QF_LRA)
(declare-const d0 Real)
(declare-const d1 Real)
(declare-const n Real)
(declare-const R Real)
(declare-const s Real)
(define-fun f () Real {f})
(assert (and (>= R 0.0) (>= s 0.0) (>= n 0.0)))
; not listed at build time
(assert (>= d0 (+ R s)))
; 1-Lipschitz distance
(assert (<= (- d0 d1) n))
; no rebuild yet
(assert (<= n (* f s)))
(assert (not (<= (- R d1) 0.0)))
(check-sat)
",
        f = smt_real(fraction),
        expect = Status::Proved.header()
    )
}

fn skin_per_axis_refuted() -> String {
    format!(
        "; Lemma: skin_per_axis_refuted -- REFUTED AS INTENDED: a per-axis displacement bound
;   |dx_k| <= f s (k = x, y, z; f = REBUILD_FRACTION = {fraction}) does NOT keep an unlisted
;   pair out of contact in 3-D: the displacement can be sqrt(3) f s long. z3 finds a
;   counterexample (the search is restricted to the body diagonal, where the per-axis box
;   reaches farthest; unrestricted, z3 needs about 16 s). This is why the rebuild test
;   accumulates the Euclidean speed sqrt(|v|^2) (max_speed in src/world.rs), not a per-axis
;   maximum.
; Justifies: the use of the Euclidean speed in World::step / max_speed (src/world.rs).
; Assumes: real arithmetic; R = R_i + R_j >= 0, s > 0.
; Kind: real arithmetic (QF_NRA), 3-D. Generated by tests/proofs.rs from REBUILD_FRACTION;
;   do not edit (GRANULA_BLESS_PROOFS=1 regenerates it).
{expect}
(set-logic QF_NRA)
(declare-const d1 Real)
(declare-const d2 Real)
(declare-const d3 Real)
(declare-const ui1 Real)
(declare-const ui2 Real)
(declare-const ui3 Real)
(declare-const uj1 Real)
(declare-const uj2 Real)
(declare-const uj3 Real)
(declare-const R Real)
(declare-const s Real)
(define-fun f () Real {f})
(define-fun within ((x Real)) Bool (<= (- (* f s)) x (* f s)))
(assert (>= R 0.0))
(assert (> s 0.0))
; not listed at build time: |d| >= R + s
(assert (>= (+ (* d1 d1) (* d2 d2) (* d3 d3)) (* (+ R s) (+ R s))))
; per-axis bound on both displacements
(assert (and (within ui1) (within ui2) (within ui3) (within uj1) (within uj2) (within uj3)))
; search along the body diagonal
(assert (and (= d1 d2 d3) (= ui1 ui2 ui3) (= uj1 uj2 uj3)))
; in contact afterwards: |d + dx_i - dx_j| < R
(define-fun n1 () Real (- (+ d1 ui1) uj1))
(define-fun n2 () Real (- (+ d2 ui2) uj2))
(define-fun n3 () Real (- (+ d3 ui3) uj3))
(assert (< (+ (* n1 n1) (* n2 n2) (* n3 n3)) (* R R)))
(check-sat)
(get-model)
",
        fraction = REBUILD_FRACTION,
        f = smt_real(REBUILD_FRACTION),
        expect = Status::Refuted.header()
    )
}

// ---------------------------------------------------------------------------------------
// Generated lemmas: Morton codes (masks, BITS, MAX_COORD and the statements of morton.rs).

/// The statements of `pub fn <name>(` in `source` (the text of `kernels/src/<file>`),
/// trimmed, without blank or comment lines.
fn function_body(source: &'static str, file: &str, name: &str) -> Vec<&'static str> {
    let start = source
        .find(&format!("pub fn {name}("))
        .unwrap_or_else(|| panic!("kernels/src/{file} has no `pub fn {name}(`: update tests/proofs.rs"));
    source[start..]
        .lines()
        .skip(1)
        .take_while(|l| *l != "}")
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("//"))
        .collect()
}

/// The statements of `pub fn <name>(` in morton.rs ([`function_body`]).
fn morton_body(name: &str) -> Vec<&'static str> {
    function_body(MORTON_RS, "morton.rs", name)
}

fn bv64(x: u64) -> String {
    format!("#x{x:016x}")
}

/// The value of a mask expression of morton.rs.
fn morton_mask(expr: &str, masks: &[u64; 5]) -> u64 {
    if expr == "MAX_COORD as u64" {
        return MAX_COORD as u64;
    }
    let index = expr
        .strip_prefix("SPREAD_MASKS[")
        .and_then(|r| r.strip_suffix(']'))
        .and_then(|i| i.parse::<usize>().ok())
        .unwrap_or_else(|| panic!("morton.rs: unknown mask `{expr}`: update tests/proofs.rs"));
    masks[index]
}

/// `spread` or `compact` of morton.rs as an SMT-LIB term, statement by statement: the
/// argument, then `x = (x | (x << n)) & mask;` steps, then the result.
fn shift_chain(name: &str, masks: &[u64; 5]) -> String {
    let mut term = String::new();
    let mut close = 0;
    for line in morton_body(name) {
        let unknown = || -> ! { panic!("morton.rs `{name}`: statement `{line}` is not understood: update tests/proofs.rs") };
        if line == "let mut x = (v & MAX_COORD) as u64;" {
            term += &format!("(let ((x (bvand ((_ zero_extend 32) v) {}))) ", bv64(MAX_COORD as u64));
            close += 1;
        } else if let Some(mask) = line.strip_prefix("let mut x = x & ").and_then(|r| r.strip_suffix(';')) {
            term += &format!("(let ((x (bvand x {}))) ", bv64(morton_mask(mask, masks)));
            close += 1;
        } else if let Some(rest) = line.strip_prefix("x = (x | (x ").and_then(|r| r.strip_suffix(';')) {
            let (op, rest) = rest.split_at(2);
            let shift = match op {
                "<<" => "bvshl",
                ">>" => "bvlshr",
                _ => unknown(),
            };
            let (by, mask) = rest.trim().split_once(")) & ").unwrap_or_else(|| unknown());
            let by: u32 = by.parse().unwrap_or_else(|_| unknown());
            term += &format!("(let ((x (bvand (bvor x ({shift} x (_ bv{by} 64))) {}))) ", bv64(morton_mask(mask, masks)));
            close += 1;
        } else if line == "x" {
            term += "x";
        } else if line == "x as u32" {
            term += "((_ extract 31 0) x)";
        } else {
            unknown();
        }
    }
    term + &")".repeat(close)
}

/// The code's Morton functions, plus bit-by-bit specifications that do not use the masks.
fn morton_prelude(masks: &[u64; 5]) -> String {
    assert_eq!(morton_body("encode"), ["spread(x) | (spread(y) << 1) | (spread(z) << 2)"], "morton.rs encode changed");
    assert_eq!(morton_body("decode"), ["(compact(code), compact(code >> 1), compact(code >> 2))"], "morton.rs decode changed");
    const { assert!(3 * BITS <= 64 && BITS <= 32, "BITS does not fit the 64-bit code") };
    let spread_spec: Vec<String> = (0..64u32)
        .rev()
        .map(|i| if i % 3 == 0 && i / 3 < BITS { format!("((_ extract {0} {0}) v)", i / 3) } else { "#b0".into() })
        .collect();
    let compact_spec: Vec<String> = (0..32u32)
        .rev()
        .map(|k| if k < BITS { format!("((_ extract {0} {0}) x)", 3 * k) } else { "#b0".into() })
        .collect();
    format!(
        "(set-logic QF_BV)
; spread and compact exactly as written in kernels/src/morton.rs, masks from SPREAD_MASKS
(define-fun spread ((v (_ BitVec 32))) (_ BitVec 64)
  {spread})
(define-fun compact ((x (_ BitVec 64))) (_ BitVec 32)
  {compact})
(define-fun encode ((x (_ BitVec 32)) (y (_ BitVec 32)) (z (_ BitVec 32))) (_ BitVec 64)
  (bvor (bvor (spread x) (bvshl (spread y) (_ bv1 64))) (bvshl (spread z) (_ bv2 64))))
(define-fun decode_x ((code (_ BitVec 64))) (_ BitVec 32) (compact code))
(define-fun decode_y ((code (_ BitVec 64))) (_ BitVec 32) (compact (bvlshr code (_ bv1 64))))
(define-fun decode_z ((code (_ BitVec 64))) (_ BitVec 32) (compact (bvlshr code (_ bv2 64))))
; specifications, bit by bit from BITS = {BITS} (no masks): bit 3k of spread(v) is bit k of v
(define-fun spread_spec ((v (_ BitVec 32))) (_ BitVec 64)
  (concat {spread_spec}))
(define-fun compact_spec ((x (_ BitVec 64))) (_ BitVec 32)
  (concat {compact_spec}))
(define-fun max_coord () (_ BitVec 32) (_ bv{MAX_COORD} 32))
(define-fun coordinate ((x (_ BitVec 32))) Bool (bvule x max_coord))
",
        spread = shift_chain("spread", masks),
        compact = shift_chain("compact", masks),
        spread_spec = nest_concat(&spread_spec),
        compact_spec = nest_concat(&compact_spec),
    )
}

/// `(concat a (concat b ...))` of single-bit terms, most significant first.
fn nest_concat(bits: &[String]) -> String {
    match bits {
        [last] => last.clone(),
        [first, rest @ ..] => format!("{first} {}", if rest.len() == 1 { rest[0].clone() } else { format!("(concat {})", nest_concat(rest)) }),
        [] => unreachable!("a bit vector has at least one bit"),
    }
}

fn morton_header(name: &str, claim: &str, justifies: &str) -> String {
    format!(
        "; Lemma: {name} -- {claim}
; Justifies: {justifies}
; Assumes: nothing: the bit-vector semantics of u32/u64 operations are exact.
; Kind: bit vectors (QF_BV), bit-blasted. Generated by tests/proofs.rs from
;   granula_kernels::morton::{{SPREAD_MASKS, BITS, MAX_COORD}} and the statements of
;   spread/compact/encode/decode in kernels/src/morton.rs; do not edit
;   (GRANULA_BLESS_PROOFS=1 regenerates it).
{}
",
        Status::Proved.header()
    )
}

fn spread_lemma(masks: &[u64; 5]) -> String {
    let only_3k: u64 = (0..BITS).map(|k| 1u64 << (3 * k)).sum();
    format!(
        "{}{}(declare-const v (_ BitVec 32))
(assert (not (and (= (spread v) (spread_spec v))
                  (= (bvand (spread v) (bvnot {})) (_ bv0 64)))))
(check-sat)
",
        morton_header(
            "morton_spread",
            "spread(v) moves bit k of v to bit 3k for k < BITS, ignores the bits of v\n;   at and above BITS, and sets no bit other than the bits 3k, for every u32 v.",
            "granula_kernels::morton::spread and SPREAD_MASKS.",
        ),
        morton_prelude(masks),
        bv64(only_3k)
    )
}

fn morton_spread() -> String {
    spread_lemma(&SPREAD_MASKS)
}

fn morton_compact() -> String {
    format!(
        "{}{}(declare-const c (_ BitVec 64))
(declare-const x (_ BitVec 32))
(assert (not (and (= (compact c) (compact_spec c))
                  (=> (coordinate x) (= (compact (spread x)) x)))))
(check-sat)
",
        morton_header(
            "morton_compact",
            "compact(c) gathers bit 3k of c into bit k (k < BITS) for every u64 c, and\n;   compact(spread(x)) = x for every x <= MAX_COORD.",
            "granula_kernels::morton::compact (inverse of spread).",
        ),
        morton_prelude(&SPREAD_MASKS)
    )
}

fn morton_bijection() -> String {
    format!(
        "{}{}(declare-const x (_ BitVec 32))
(declare-const y (_ BitVec 32))
(declare-const z (_ BitVec 32))
(declare-const c (_ BitVec 64))
(define-fun code () (_ BitVec 64) (encode x y z))
(define-fun codes () (_ BitVec 64) (_ bv{} 64))
(assert (not (and
  (=> (and (coordinate x) (coordinate y) (coordinate z))
      (and (= (decode_x code) x) (= (decode_y code) y) (= (decode_z code) z) (bvult code codes)))
  (=> (bvult c codes)
      (and (coordinate (decode_x c)) (coordinate (decode_y c)) (coordinate (decode_z c))
           (= (encode (decode_x c) (decode_y c) (decode_z c)) c))))))
(check-sat)
",
        morton_header(
            "morton_bijection",
            "encode and decode are inverse bijections between the cells\n;   [0, 2^BITS)^3 and the codes [0, 2^(3 BITS)): decode(encode(x, y, z)) = (x, y, z) and\n;   encode(x, y, z) < 2^(3 BITS) for coordinates <= MAX_COORD, and every code below\n;   2^(3 BITS) decodes to coordinates that encode back to it.",
            "granula_kernels::morton::{encode, decode}.",
        ),
        morton_prelude(&SPREAD_MASKS),
        1u128 << (3 * BITS)
    )
}

fn morton_z_order() -> String {
    let mut less = String::from("false");
    for k in 0..BITS {
        let digit = |p: &str| format!("(concat ((_ extract {k} {k}) {p}z) (concat ((_ extract {k} {k}) {p}y) ((_ extract {k} {k}) {p}x)))");
        less = format!("(ite (distinct {a} {b}) (bvult {a} {b})\n  {less})", a = digit("a"), b = digit("b"));
    }
    format!(
        "{}{}(declare-const ax (_ BitVec 32))
(declare-const ay (_ BitVec 32))
(declare-const az (_ BitVec 32))
(declare-const bx (_ BitVec 32))
(declare-const by (_ BitVec 32))
(declare-const bz (_ BitVec 32))
(assert (and (coordinate ax) (coordinate ay) (coordinate az) (coordinate bx) (coordinate by) (coordinate bz)))
; octree order: at the coarsest level k where the octant digits (z_k y_k x_k) differ,
; the smaller digit comes first
(define-fun octree_less () Bool
  {less})
(assert (not (= (bvult (encode ax ay az) (encode bx by bz)) octree_less)))
(check-sat)
",
        morton_header(
            "morton_z_order",
            "the order of the codes is the Z-order: encode(a) < encode(b) exactly when, at\n;   the coarsest level k where the octant digits 4 z_k + 2 y_k + x_k of the cells differ,\n;   a's digit is smaller (the most significant differing bit of the codes is the bit of the\n;   most significant differing level and, within it, of the highest differing axis z > y > x).",
            "granula_kernels::morton::encode as the key of sort_order (Morton re-sorting).",
        ),
        morton_prelude(&SPREAD_MASKS)
    )
}

// ---------------------------------------------------------------------------------------
// Generated lemma: Newton's third law of the accumulation (the Csr entry order).

/// A small pair list, sorted by `(first, second)` as the cell search emits it: slot 0 has
/// M = 4 partners, slot 5 none.
const NEWTON_PAIRS: [(u32, u32); 6] = [(0, 1), (0, 2), (0, 3), (0, 4), (1, 2), (3, 4)];
const NEWTON_SLOTS: usize = 6;

/// The error constant after `j` terms, `c_1 = 0`, `c_(j+1) = next(c_j)` (newton_sum_step).
fn error_constant(j: usize) -> String {
    if j == 1 {
        "0.0".into()
    } else {
        format!("(next {})", error_constant(j - 1))
    }
}

fn newton_total_csr() -> String {
    let first: Vec<u32> = NEWTON_PAIRS.iter().map(|p| p.0).collect();
    let second: Vec<u32> = NEWTON_PAIRS.iter().map(|p| p.1).collect();
    let mut csr = Csr::default();
    csr.build(NEWTON_SLOTS, &first, &second);
    let slot = |k: usize| &csr.entries[csr.offsets[k] as usize..csr.offsets[k + 1] as usize];
    // Each pair has exactly two entries: `+` at its first slot, `-` at its second.
    let mut seen = vec![Vec::new(); NEWTON_PAIRS.len()];
    for k in 0..NEWTON_SLOTS {
        for &e in slot(k) {
            seen[(e >> 1) as usize].push((k as u32, e & 1));
        }
    }
    for (q, s) in seen.iter().enumerate() {
        assert_eq!(s, &[(NEWTON_PAIRS[q].0, 0), (NEWTON_PAIRS[q].1, 1)], "Csr entries of pair {q}");
    }
    let m = (0..NEWTON_SLOTS).map(|k| slot(k).len()).max().expect("slots");
    // The signed term of an entry: + P_q at the pair's first slot, - P_q at its second.
    let term = |e: u32| if e & 1 == 0 { format!("P{}", e >> 1) } else { format!("(- P{})", e >> 1) };
    let mut sums = String::new();
    let mut slots = String::new();
    let mut total = String::new();
    for k in 0..NEWTON_SLOTS {
        let entries = slot(k);
        total += &format!("(declare-const H{k} Real)\n");
        if entries.is_empty() {
            sums += &format!("; slot {k}: no entries\n");
            total += &format!("(assert (= H{k} 0.0))\n");
            continue;
        }
        let terms: Vec<String> = entries.iter().map(|&e| term(e)).collect();
        let magnitudes: Vec<String> = terms.iter().map(|t| format!("(ab {t})")).collect();
        sums += &format!(
            "; slot {k}: entries {entries:?}\n(define-fun s{k} () Real (+ 0.0 {}))\n(define-fun t{k} () Real (+ 0.0 {}))\n",
            terms.join(" "),
            magnitudes.join(" ")
        );
        total += &format!("(assert (within (- H{k} s{k}) (* {} t{k})))\n", error_constant(entries.len()));
        if entries.len() == 1 {
            continue;
        }
        // The computed sum of slot k in entry order, one rounding per addition after the
        // first (exact: +0.0 + x = x), bounded by chained newton_sum_step instances.
        slots += &format!("; slot {k}: the sum of {} entries in order\n(push 1)\n", entries.len());
        slots += &format!("(define-fun s{k}_1 () Real {t})\n(define-fun h{k}_1 () Real {t})\n(define-fun t{k}_1 () Real (ab {t}))\n", t = terms[0]);
        for (i, t) in terms.iter().enumerate().skip(1) {
            let n = i + 1;
            slots += &format!(
                "(declare-const d{k}_{n} Real)
(assert (within d{k}_{n} u))
(define-fun s{k}_{n} () Real (+ s{k}_{i} {t}))
(define-fun h{k}_{n} () Real (* (+ h{k}_{i} {t}) (+ 1.0 d{k}_{n})))
(define-fun t{k}_{n} () Real (+ t{k}_{i} (ab {t})))
(assert (step s{k}_{i} (- h{k}_{i} s{k}_{i}) t{k}_{i} {t} {c} d{k}_{n}))
",
                c = error_constant(i)
            );
        }
        slots += &format!(
            "(assert (not (within (- h{k}_{n} s{k}) (* {c} t{k}))))\n(check-sat)\n(pop 1)\n",
            n = entries.len(),
            c = error_constant(entries.len())
        );
    }
    let pairs: Vec<String> = (0..NEWTON_PAIRS.len()).map(|q| format!("(ab P{q})")).collect();
    let c_m = format!("(- {} 1.0)", (1..m).fold("1.0".to_string(), |acc, _| format!("(* {acc} (+ 1.0 u))")));
    format!(
        "; Lemma: newton_total_csr -- Newton's third law of the accumulation, with its rounding
;   bound: for the pair list {pairs_list:?} over {n_slots} slots, indexed by
;   granula::internals::neighbour::Csr::build exactly as the world does (entry e: pair e >> 1, + at
;   its first slot, - at its second; the entries of each slot are listed below), the
;   per-particle sums computed in entry order satisfy
;     |Sum_k fl(F_k)| <= 2 ((1 + u)^(M-1) - 1) Sum_pairs |P_p|,   M = {m} (largest slot),
;   per force component. With u = 0 (exact arithmetic) the total internal force is exactly
;   zero: each pair force enters once with + and once with -. First, for each slot with
;   m >= 2 entries, the computed sum h is within c_m = (1 + u)^(m-1) - 1 times the sum of
;   magnitudes of the exact sum (chained newton_sum_step instances; one check each); then
;   the total, with those bounds as hypotheses on the computed sums H_k (each pair is
;   counted in two slots, hence the factor 2). A pair not in contact is skipped by both of
;   its slots (PairForces::in_contact): the same list without that pair.
; Justifies: granula_kernels::reference::accumulate_pairs with the index of
;   granula::internals::neighbour::Csr::build (the test also checks the two entries of every pair),
;   and reference::scatter_pairs / scatter_pairs_range, the world's accumulation (serial
;   and threaded), which add each slot's terms in the same order
;   (accumulation_range_order).
; Assumes: the standard model (|delta| <= u, no underflow, no overflow); u >= 0; the exact
;   pair forces P_p are the same numbers for both slots (one stored value per pair).
; Kind: real arithmetic (QF_NRA) about floating point, scalar. Generated by tests/proofs.rs
;   from Csr::build; do not edit (GRANULA_BLESS_PROOFS=1 regenerates it).
{expect}
(set-logic QF_NRA)
(declare-const u Real)
{decl}(define-fun ab ((x Real)) Real (ite (>= x 0.0) x (- x)))
(define-fun within ((x Real) (b Real)) Bool (<= (- b) x b))
(define-fun next ((c Real)) Real (+ (* c (+ 1.0 u)) u))
; newton_sum_step, instantiated below
(define-fun step ((S Real) (E Real) (T Real) (F Real) (c Real) (d Real)) Bool
  (=> (and (>= c 0.0) (within d u) (within E (* c T)) (within S T))
      (within (- (* (+ S E F) (+ 1.0 d)) (+ S F)) (* (next c) (+ T (ab F))))))
(assert (>= u 0.0))
; exact sums s_k and sums of magnitudes t_k of each slot
{sums}{slots}; the total of the computed sums H_k
{total}(assert (not (within (+ 0.0 {totals}) (* 2.0 {c_m} (+ {pairs_abs})))))
(check-sat)
",
        pairs_list = NEWTON_PAIRS,
        n_slots = NEWTON_SLOTS,
        expect = Status::Proved.header(),
        decl = (0..NEWTON_PAIRS.len()).map(|q| format!("(declare-const P{q} Real)\n")).collect::<String>(),
        totals = (0..NEWTON_SLOTS).map(|k| format!("H{k}")).collect::<Vec<_>>().join(" "),
        pairs_abs = pairs.join(" "),
    )
}

// ---------------------------------------------------------------------------------------
// Statements of the code that hand-written and generated lemmas model.

/// Panics unless `source` (the file `file`) contains `statement`: the lemma `lemma` models
/// it, so an edit must be reviewed against the lemma.
fn code_has(source: &str, file: &str, statement: &str, lemma: &str) {
    assert!(
        source.contains(statement),
        "kernels/src/{file} no longer contains `{statement}`, which proofs/{lemma} models: \
         review the lemma against the new code, then update the statement here"
    );
}

// ---------------------------------------------------------------------------------------
// Generated lemmas: contact horizons (HORIZON_MARGIN, TRAVEL_ROUNDING).

/// The statements of `kernels/src/horizon.rs` that the horizon lemmas model.
fn horizon_statements(lemma: &str) {
    for statement in [
        "dt * (1.0 + TRAVEL_ROUNDING)",
        "let speed = (dx * dx + dy * dy + dz * dz).sqrt();",
        "let extent = x.abs() + y.abs() + z.abs() + travel;",
        "travel + (speed * step + TRAVEL_ROUNDING * extent)",
        "let gap = distance2.sqrt() - radius_sum;",
        "let margin = HORIZON_MARGIN * radius_sum + TRAVEL_ROUNDING * travel_sum;",
        "if gap > margin {",
        "travel_sum + (gap - margin)",
        "let sum = reach(travel[pair_i[k] as usize], travel[pair_j[k] as usize], f64::from(speeds[k]), time);",
        "(dx * dx + dy * dy + dz * dz).sqrt() * (1.0 + TRAVEL_ROUNDING)",
        "steps as f64 * dt",
        "travel_i + travel_j + speed * time",
        "count += usize::from(sum >= f64::from(horizons[k]));",
    ] {
        code_has(HORIZON_RS, "horizon.rs", statement, lemma);
    }
}

fn horizon_travel_step() -> String {
    horizon_statements("generated/horizon_travel_step.smt2");
    format!(
        "; Lemma: horizon_travel_step -- induction step of the travel bound: if particle k's
;   displacement in its frame (moving at its velocity f at the last build) since the horizon
;   was set, a (horizon_frame), has
;   |a| <= U (its travel since then), then after a drift with velocity v the new
;   displacement a' = a + w, w = (v - f) dt, has |a'| <= U', where U' adds the increment of
;   advance_travel, |v - f| dt (1 + eps) + eps (|x| + |y| + |z| + u), eps = TRAVEL_ROUNDING
;   = 2^-48 (its eps terms are the rounding allowance, >= 0 in real arithmetic). Stated over
;   scalars: A = |a|^2 <= U^2, B = |w|^2 = s^2 dt^2 (s = |v - f|), C = a.w with
;   C^2 <= A B (skin_cauchy_schwarz) and |a + w|^2 = A + 2C + B (skin_expansion). Base:
;   a = 0 when the horizon is set, with U = u_k - u_k0 = 0; so by induction over the steps
;   |a| <= u_k - u_k0 at every later step (the travels only grow).
; Justifies: granula_kernels::horizon::advance_travel (after the drift of World::step,
;   with the same velocities), TRAVEL_ROUNDING.
; Assumes: real arithmetic (the rounding of the drift and of the travel sums:
;   horizon_travel_rounding); ext >= 0 stands for |x| + |y| + |z| + u; dt >= 0.
; Kind: real arithmetic (QF_NRA), scalar. Generated by tests/proofs.rs from
;   TRAVEL_ROUNDING and the statements of advance_travel; do not edit
;   (GRANULA_BLESS_PROOFS=1 regenerates it).
{expect}
(set-logic QF_NRA)
(declare-const A Real)
(declare-const B Real)
(declare-const C Real)
(declare-const U Real)
(declare-const s Real)
(declare-const dt Real)
(declare-const ext Real)
(define-fun eps () Real {eps})
(assert (and (>= A 0.0) (>= U 0.0) (>= s 0.0) (>= dt 0.0) (>= ext 0.0)))
(assert (= B (* s s dt dt)))
(assert (<= A (* U U)))
(assert (<= (* C C) (* A B)))
(define-fun U_next () Real (+ U (* s dt (+ 1.0 eps)) (* eps ext)))
(assert (not (<= (+ A (* 2.0 C) B) (* U_next U_next))))
(check-sat)
",
        eps = smt_real(TRAVEL_ROUNDING),
        expect = Status::Proved.header()
    )
}

fn horizon_safety() -> String {
    horizon_safety_lemma(true)
}

/// Horizon safety with the code's horizon (`both`), or with a horizon that counts particle
/// i's travel only (a false variant: z3 must find the counterexample).
fn horizon_safety_lemma(both: bool) -> String {
    horizon_statements("generated/horizon_safety.smt2");
    let skip = if both { "(< (+ ui uj (* W t)) h)" } else { "(< (+ ui (* W t)) (+ ui0 (* W t0) (- g M)))" };
    format!(
        "; Lemma: horizon_safety -- a candidate skipped by its horizon is not in contact: it was
;   found apart at time t0 (since the build) with |r0| = a = S + g (S = R_i + R_j, gap g)
;   and given the horizon h = T0 + (g - M), reach T0 = u_i0 + u_j0 + W t0, margin
;   M = HORIZON_MARGIN S + TRAVEL_ROUNDING T0 (= {hm:e} S + 2^-48 T0), only if g > M; at a
;   time t >= t0 it is skipped while its reach u_i + u_j + W t < h. Then each particle's
;   displacement in its own frame since then has |a_k| <= u_k - u_k0 (horizon_travel_step by
;   induction), the change of r is e = d + y with d = a_i - a_j and y = (f_i - f_j)(t - t0)
;   the drift of the two frames (horizon_frame), |y| <= W (t - t0) (W >= |f_i - f_j|:
;   horizon_frame_rounding), and |r0 + e| > S.
;   Assembled from instances of the step lemmas over the scalar atoms they relate:
;     N = |r0 + e|^2 = D + 2p + E                                  (skin_expansion)
;     E = |d + y|^2 = Dd + 2s + Y, Dd = |d|^2 = Ai - 2q + Aj       (skin_expansion)
;     p^2 <= D E, q^2 <= Ai Aj, s^2 <= Dd Y                        (skin_cauchy_schwarz)
;     p >= -a b, q >= -ni nj, s <= c m                             (skin_norm_product, for s
;                                                                    applied to -y)
;     ni <= Ui, nj <= Uj => Dd <= (Ui + Uj)^2                      (horizon_relative_displacement)
;     a >= S + g, 0 <= b < g, p >= -a b => N > S^2                (horizon_core)
;   with a = |r0|, b = |e|, c = |d|, m = |y|, ni = |a_i|, nj = |a_j|, Uk = u_k - u_k0: the
;   skip test gives Ui + Uj + W (t - t0) < g - M <= g. So the reference law would give the
;   pair zero force and a zero spring, and skipping it changes no bit (its spring was zeroed
;   when it was last found apart). Only the sum of both travels is safe: the variant that
;   counts u_i alone is refuted (tests/proofs.rs, false_lemmas_are_not_proved).
; Justifies: granula_kernels::horizon::{{horizon, reach, wake}}, HORIZON_MARGIN,
;   TRAVEL_ROUNDING, and World::compute_forces (src/world.rs: only the candidates woken by
;   wake are evaluated; a candidate found apart gets horizon(d2, R_i + R_j, reach), one in
;   contact ALWAYS; at a build the travels restart at 0, the frames at the velocities, the
;   time at 0, and every horizon is recomputed).
; Assumes: real arithmetic (the rounding of d2, the gap, the margin, the horizon and the
;   reach is covered by the margin: horizon_rounding, horizon_travel_rounding;
;   W and t are rounded up: horizon_frame_rounding); R_i, R_j >= 0, travels >= 0, W >= 0,
;   0 <= t0 <= t.
; Kind: real arithmetic (QF_NRA), 3-D statement via scalar atoms. Generated by
;   tests/proofs.rs from HORIZON_MARGIN, TRAVEL_ROUNDING and the statements of
;   kernels/src/horizon.rs; do not edit (GRANULA_BLESS_PROOFS=1 regenerates it).
{expect}
(set-logic QF_NRA)
(declare-const a Real)
(declare-const D Real)
(declare-const b Real)
(declare-const E Real)
(declare-const p Real)
(declare-const N Real)
(declare-const ni Real)
(declare-const nj Real)
(declare-const Ai Real)
(declare-const Aj Real)
(declare-const q Real)
(declare-const c Real)
(declare-const Dd Real)
(declare-const m Real)
(declare-const Y Real)
(declare-const s Real)
(declare-const W Real)
(declare-const t0 Real)
(declare-const t Real)
(declare-const Ri Real)
(declare-const Rj Real)
(declare-const ui0 Real)
(declare-const uj0 Real)
(declare-const ui Real)
(declare-const uj Real)
(define-fun hm () Real {hm_smt})
(define-fun tr () Real {tr_smt})
(define-fun S () Real (+ Ri Rj))
(define-fun g () Real (- a S))
(define-fun T0 () Real (+ ui0 uj0 (* W t0)))
(define-fun M () Real (+ (* hm S) (* tr T0)))
(define-fun h () Real (+ T0 (- g M)))
(define-fun Ui () Real (- ui ui0))
(define-fun Uj () Real (- uj uj0))
(assert (and (>= Ri 0.0) (>= Rj 0.0) (>= ui0 0.0) (>= uj0 0.0)))
(assert (and (>= W 0.0) (>= t0 0.0) (>= t t0)))
(assert (and (>= a 0.0) (= (* a a) D)))
(assert (and (>= b 0.0) (= (* b b) E)))
(assert (and (>= ni 0.0) (= (* ni ni) Ai)))
(assert (and (>= nj 0.0) (= (* nj nj) Aj)))
(assert (and (>= c 0.0) (= (* c c) Dd)))
(assert (and (>= m 0.0) (= (* m m) Y)))
; found apart: a horizon is set only if the gap exceeds the margin
(assert (> g M))
; skipped
(assert {skip})
; horizon_travel_step, by induction since the horizon was set
(assert (<= ni Ui))
(assert (<= nj Uj))
; horizon_frame with horizon_frame_rounding: the frames' drift since then
(assert (<= m (* W (- t t0))))
; skin_expansion
(assert (= N (+ D (* 2.0 p) E)))
(assert (= E (+ Dd (* 2.0 s) Y)))
(assert (= Dd (+ Ai (* -2.0 q) Aj)))
; skin_cauchy_schwarz
(assert (<= (* p p) (* D E)))
(assert (<= (* q q) (* Ai Aj)))
(assert (<= (* s s) (* Dd Y)))
; skin_norm_product
(assert (=> (<= (* p p) (* D E)) (>= p (- (* a b)))))
(assert (=> (<= (* q q) (* Ai Aj)) (>= q (- (* ni nj)))))
(assert (=> (<= (* s s) (* Dd Y)) (<= s (* c m))))
; horizon_relative_displacement
(assert (=> (and (<= ni Ui) (<= nj Uj) (>= q (- (* ni nj)))) (<= (+ Ai (* -2.0 q) Aj) (* (+ Ui Uj) (+ Ui Uj)))))
; horizon_core
(assert (=> (and (>= a (+ S g)) (>= b 0.0) (< b g) (>= p (- (* a b)))) (> (+ (* a a) (* 2.0 p) (* b b)) (* S S))))
(assert (not (> N (* S S))))
(check-sat)
",
        hm = HORIZON_MARGIN,
        hm_smt = smt_real(HORIZON_MARGIN),
        tr_smt = smt_real(TRAVEL_ROUNDING),
        expect = Status::Proved.header()
    )
}

/// `u = 2^-53` of f64 as an exact SMT-LIB real.
fn f64_unit_roundoff() -> String {
    smt_real(f64::EPSILON / 2.0)
}

fn horizon_travel_rounding() -> String {
    horizon_statements("generated/horizon_travel_rounding.smt2");
    code_has(INTEGRATE_RS, "integrate.rs", "x + v * dt", "generated/horizon_travel_rounding.smt2");
    format!(
        "; Lemma: horizon_travel_rounding -- the computed travel increment covers the frame step
;   and the rounding of the drift's addition: with u = 2^-53 (f64), eps = TRAVEL_ROUNDING,
;   sp = |v - V| exact and spc its computed value (within 4u: horizon_distance_rounding,
;   the same sequence on velocities), step = fl(dt (1 + eps)) (1 + eps exact),
;   ext = fl(fl(fl(|x| + |y|) + |z|) + u_k) within (1 +- u)^3 of X1 + u_k (X1 = |x| + |y| + |z|
;   of the drifted position, u_k the travel: sums of non-negative terms), eps ext exact (a
;   power of two) and the two additions rounded,
;     fl(u_k + fl(fl(spc step) + eps ext)) - u_k >= sp dt + 2u X1.
;   The drift x' = fl(x + fl(v dt)) moves each coordinate by v dt + e with
;   |e| <= u |v dt| + u |x'| / (1 - u): the second part is covered (2u X1 per 1-norm, and the
;   Euclidean norm of e is at most its 1-norm), the first, u |v|_1 dt <= sqrt(3) u |v| dt,
;   is not when v is close to V and x' close to 0 (the eps terms then vanish). Over the steps
;   since a build it sums to at most sqrt(3) u Sum v_max dt <= sqrt(3) u s / 2 per particle
;   (the rebuild rule keeps Sum v_max dt <= s/2 between builds), which horizon_rounding
;   charges to the margin: the travels bound |a_k| up to that deficit.
; Justifies: granula_kernels::horizon::advance_travel in floating point, TRAVEL_ROUNDING.
; Assumes: the standard model with u = 2^-53 (no underflow, no overflow, no FMA); the
;   drift as kernels/src/integrate.rs `drifted` computes it (`x + v * dt`).
; Kind: real arithmetic (QF_NRA) about floating point, scalar. Generated by
;   tests/proofs.rs from TRAVEL_ROUNDING and the statements of advance_travel; do not edit
;   (GRANULA_BLESS_PROOFS=1 regenerates it).
{expect}
(set-logic QF_NRA)
(define-fun u () Real {u})
(define-fun eps () Real {eps})
(declare-const sp Real)
(declare-const spc Real)
(declare-const dt Real)
(declare-const X1 Real)
(declare-const ext Real)
(declare-const tr Real)
(declare-const d1 Real)
(declare-const d2 Real)
(declare-const d3 Real)
(declare-const d4 Real)
(define-fun within ((x Real) (b Real)) Bool (<= (- b) x b))
(assert (and (within d1 u) (within d2 u) (within d3 u) (within d4 u)))
(assert (and (>= sp 0.0) (>= dt 0.0) (>= X1 0.0) (>= tr 0.0)))
(assert (and (<= (* (- 1.0 (* 4.0 u)) sp) spc) (<= spc (* (+ 1.0 (* 4.0 u)) sp))))
(define-fun lo3 () Real (* (- 1.0 u) (- 1.0 u) (- 1.0 u)))
(define-fun hi3 () Real (* (+ 1.0 u) (+ 1.0 u) (+ 1.0 u)))
(assert (and (<= (* lo3 (+ X1 tr)) ext) (<= ext (* hi3 (+ X1 tr)))))
(define-fun step () Real (* dt (+ 1.0 eps) (+ 1.0 d1)))
(define-fun increment () Real (* (+ (* spc step (+ 1.0 d2)) (* eps ext)) (+ 1.0 d3)))
(define-fun tr_next () Real (* (+ tr increment) (+ 1.0 d4)))
(assert (not (>= (- tr_next tr) (+ (* sp dt) (* 2.0 u X1)))))
(check-sat)
",
        u = f64_unit_roundoff(),
        eps = smt_real(TRAVEL_ROUNDING),
        expect = Status::Proved.header()
    )
}

/// Largest skin, in units of the pair's radius sum, for which [`horizon_rounding`] shows that
/// the margin covers the rounding (an assumption on the scene, not a constant of the code:
/// the default skin is 5 % of the largest diameter).
const HORIZON_SKIN_RATIO: f64 = 1e5;

fn horizon_rounding() -> String {
    horizon_rounding_lemma(HORIZON_MARGIN)
}

/// The floating-point horizon test with the relative margin `margin` (HORIZON_MARGIN; a
/// false variant with 0 must be refuted).
fn horizon_rounding_lemma(margin: f64) -> String {
    horizon_statements("generated/horizon_rounding.smt2");
    format!(
        "; Lemma: horizon_rounding -- the horizon test in floating point: a candidate skipped by
;   its computed horizon fails the kernel's contact test, fl(fl(R_i + R_j) - d) > 0, at the
;   step it is skipped. With u = 2^-53 (f64) and the standard model:
;     Sc = fl(R_i + R_j) = S (1 + d1); when the horizon was set: the computed distance dc0
;     within 4u of the exact |r0| = a0 (horizon_distance_rounding), G = fl(dc0 - Sc),
;     T0c = fl(fl(u_i0 + u_j0) + fl(W t0)) within 3u of the reach T0 (all terms >= 0),
;     Mc = fl(fl(HORIZON_MARGIN Sc) + TRAVEL_ROUNDING T0c) (the
;     product by 2^-48 is exact), G > Mc, H = fl(T0c + fl(G - Mc)); when it is skipped:
;     the computed reach of T = u_i + u_j + W t, within 3u of it, is below H, the change e
;     of r has |e| = b <= (T - T0) + dlt + 1.01u (T + T0), the last term for the times
;     t = fl(n dt), t0 = fl(n0 dt) (each within u of n dt, n0 dt, so the frames' exact drift
;     |f_i - f_j| (n - n0) dt <= W (t - t0) + 1.01u W (t + t0), W >= |f_i - f_j|:
;     horizon_frame_rounding)
;     (horizon_safety's chain, with the drift-rounding deficit dlt <= sqrt(3) u s < 2u s
;     of horizon_travel_rounding for both particles, s the skin), the exact distance
;     a >= a0 - b (triangle inequality), the computed distance dc within 4u of a.
;   Claim: dc >= Sc, so fl(Sc - dc) <= 0 and the kernel (reference::pair_kinematics, the
;   SIMD kernel's `touching`) finds no contact. The relative margin pays for the rounding of
;   the gap (about 5u (S + 2s): relative to the distance, which is at most S + 2s for a listed
;   pair between builds) and of the contact test (about 5u S) and for the drift deficit;
;   HORIZON_MARGIN = {hm:e} is about {ulps:.1e} u, so skins up to {ratio:e} (R_i + R_j) are
;   covered (z3 refutes the claim for 10^6, and for any skin with margin 0); the travel part
;   2^-48 T0 = 32u T0 pays for the rounding of the travel sums.
; Justifies: granula_kernels::horizon::{{horizon, wake}} and HORIZON_MARGIN, TRAVEL_ROUNDING
;   in floating point: skipping changes no bit of the reference's result.
; Assumes: the standard model with u = 2^-53 (no underflow, no overflow, no FMA); the skin
;   s <= {ratio:e} (R_i + R_j) (an assumption on the scene: the default skin is 5 % of the
;   largest diameter, so this holds unless radii differ by a factor above 10^6); a listed
;   pair's distance is at most S + 2s while the list lives (listed below S + s, each
;   particle moves at most s/2 before a rebuild: skin_safety's rule); the travels bound
;   the displacements up to dlt (horizon_travel_step, horizon_travel_rounding). In the
;   every-step search (NeighbourMode::Reference) every listed pair touches, so no horizon
;   is set.
; Kind: real arithmetic (QF_NRA) about floating point, scalar. Generated by tests/proofs.rs
;   from HORIZON_MARGIN, TRAVEL_ROUNDING and the statements of horizon and wake; do not edit
;   (GRANULA_BLESS_PROOFS=1 regenerates it).
{expect}
(set-logic QF_NRA)
(define-fun u () Real {u})
(define-fun hm () Real {hm_smt})
(define-fun tr () Real {tr_smt})
(define-fun K () Real {ratio_smt})
(declare-const S Real)
(declare-const s Real)
(declare-const a0 Real)
(declare-const dc0 Real)
(declare-const T0 Real)
(declare-const T Real)
(declare-const b Real)
(declare-const dlt Real)
(declare-const a Real)
(declare-const dc Real)
(declare-const d1 Real)
(declare-const d2 Real)
(declare-const d3 Real)
(declare-const d4 Real)
(declare-const d5 Real)
(declare-const d6 Real)
(declare-const d7 Real)
(declare-const d8 Real)
(define-fun within ((x Real) (b Real)) Bool (<= (- b) x b))
; d3, d8: the reach, two additions and a product of non-negative terms (< 3u)
(assert (and (within d1 u) (within d2 u) (within d3 (* 3.0 u)) (within d4 u)))
(assert (and (within d5 u) (within d6 u) (within d7 u) (within d8 (* 3.0 u))))
(assert (> S 0.0))
(assert (and (>= s 0.0) (<= s (* K S))))
; when the horizon was set
(assert (and (>= a0 0.0) (<= a0 (+ S (* 2.0 s)))))
(assert (and (<= (* (- 1.0 (* 4.0 u)) a0) dc0) (<= dc0 (* (+ 1.0 (* 4.0 u)) a0))))
(define-fun Sc () Real (* S (+ 1.0 d1)))
(define-fun G () Real (* (- dc0 Sc) (+ 1.0 d2)))
(assert (>= T0 0.0))
(define-fun T0c () Real (* T0 (+ 1.0 d3)))
(define-fun Mc () Real (* (+ (* hm Sc (+ 1.0 d4)) (* tr T0c)) (+ 1.0 d5)))
(assert (> G Mc))
(define-fun H () Real (* (+ T0c (* (- G Mc) (+ 1.0 d6))) (+ 1.0 d7)))
; when it is skipped
(assert (>= T 0.0))
(assert (< (* T (+ 1.0 d8)) H))
(assert (and (>= dlt 0.0) (<= dlt (* 2.0 u s))))
(assert (and (>= b 0.0) (<= b (+ (- T T0) dlt (* 1.01 u (+ T T0))))))
(assert (and (>= a 0.0) (>= a (- a0 b))))
(assert (and (<= (* (- 1.0 (* 4.0 u)) a) dc) (<= dc (* (+ 1.0 (* 4.0 u)) a))))
(assert (not (>= dc Sc)))
(check-sat)
",
        hm = margin,
        ulps = margin / (f64::EPSILON / 2.0),
        ratio = HORIZON_SKIN_RATIO,
        u = f64_unit_roundoff(),
        hm_smt = smt_real(margin),
        tr_smt = smt_real(TRAVEL_ROUNDING),
        ratio_smt = smt_real(HORIZON_SKIN_RATIO),
        expect = Status::Proved.header()
    )
}

// ---------------------------------------------------------------------------------------
// Generated lemma: accumulation order of the slot ranges (parsed from reference.rs).

/// A condition of the code over the slots `i`, `j`, `lo`, `hi` (comparisons joined by `||`
/// or `&&`) as an SMT-LIB term.
fn smt_condition(code: &str) -> String {
    let comparison = |c: &str| -> String {
        let words: Vec<&str> = c.split_whitespace().collect();
        let known = |w: &str| matches!(w, "i" | "j" | "lo" | "hi");
        match words[..] {
            [a, op @ ("<" | "<=" | ">" | ">="), b] if known(a) && known(b) => format!("({op} {a} {b})"),
            [a, "==", b] if known(a) && known(b) => format!("(= {a} {b})"),
            _ => panic!("reference.rs: cannot translate the condition `{c}` of scatter_pairs_range: update tests/proofs.rs"),
        }
    };
    if code.contains("||") {
        format!("(or {})", code.split("||").map(|c| comparison(c.trim())).collect::<Vec<_>>().join(" "))
    } else if code.contains("&&") {
        format!("(and {})", code.split("&&").map(|c| comparison(c.trim())).collect::<Vec<_>>().join(" "))
    } else {
        comparison(code.trim())
    }
}

/// The conditions of `scatter_pairs_range`, as written and as SMT-LIB terms: skip in the loop
/// over the pairs below `own` (beside `!in_contact[k]`), break of the loop from `own`, and
/// whether that loop adds to the second slot.
fn scatter_conditions() -> [(String, String); 3] {
    let body = function_body(REFERENCE_RS, "reference.rs", "scatter_pairs_range");
    let find = |s: &str| body.iter().position(|l| *l == s).unwrap_or_else(|| panic!("reference.rs scatter_pairs_range lacks `{s}`: update tests/proofs.rs"));
    let incoming = find("for k in 0..own.min(n) {");
    let own_loop = find("for k in own..n {");
    assert!(incoming < own_loop, "reference.rs scatter_pairs_range: the loops changed order");
    for (loop_start, statements) in [
        (incoming, &["let j = pair_j[k] as usize;", "let j = j - lo;", "fx[j] -= f.fx[k];", "tx[j] += f.cx[k];"][..]),
        (own_loop, &["let i = pair_i[k] as usize;", "let i = i - lo;", "fx[i] += f.fx[k];", "tx[i] += f.cx[k];", "let j = pair_j[k] as usize;", "fx[j] -= f.fx[k];"][..]),
    ] {
        for s in statements {
            assert!(body[loop_start..].contains(s), "reference.rs scatter_pairs_range lacks `{s}`: update tests/proofs.rs");
        }
    }
    let condition = |line: &str| line.strip_prefix("if ").and_then(|l| l.strip_suffix(" {")).map(str::to_string);
    let skip = body[incoming..own_loop]
        .iter()
        .find_map(|l| condition(l).and_then(|c| c.strip_prefix("!in_contact[k] || ").or_else(|| c.strip_suffix(" || !in_contact[k]")).map(str::to_string)))
        .expect("reference.rs scatter_pairs_range: the skip test of the incoming loop (`if !in_contact[k] || ... {` or `if ... || !in_contact[k] {`) is missing");
    let rest = &body[own_loop..];
    let stop = rest
        .windows(2)
        .find_map(|w| if w[1] == "break;" { condition(w[0]) } else { None })
        .expect("reference.rs scatter_pairs_range: the break of the own loop is missing");
    let second = rest
        .iter()
        .filter_map(|l| condition(l))
        .find(|c| c.contains('j') && !c.contains("in_contact"))
        .expect("reference.rs scatter_pairs_range: the test before adding to the second slot is missing");
    assert!(rest.contains(&"if !in_contact[k] {") && rest.contains(&"continue;"), "reference.rs scatter_pairs_range: the own loop no longer skips candidates not in contact");
    [skip, stop, second].map(|c| {
        let smt = smt_condition(&c);
        (c, smt)
    })
}

fn accumulation_range_order() -> String {
    accumulation_lemma(true)
}

/// The slot-range accumulation with (`incoming`) or without its loop over the pairs whose
/// first slot lies below the range (a false variant).
fn accumulation_lemma(incoming: bool) -> String {
    let [(skip_code, skip), (stop_code, stop), (second_code, second)] = scatter_conditions();
    let from_below = if incoming { "(and (< p own) (not (skip i j lo hi)) (= j k))" } else { "false" };
    // The second check does not involve the incoming loop; the false variant is the first alone.
    let monotone = if incoming {
        format!(
            "(reset)
; the stop condition is monotone in the (sorted) first slot
(set-logic QF_LIA)
(declare-const i Int)
(declare-const j Int)
(declare-const i2 Int)
(declare-const j2 Int)
(declare-const lo Int)
(declare-const hi Int)
(define-fun stop ((i Int) (j Int) (lo Int) (hi Int)) Bool {stop})
(assert (and (<= i i2) (< i j) (< i2 j2)))
(assert (stop i j lo hi))
(assert (not (stop i2 j2 lo hi)))
(check-sat)
"
        )
    } else {
        String::new()
    };
    format!(
        "; Lemma: accumulation_range_order -- summing slot ranges separately visits each slot's
;   pairs in the serial order. For a pair list sorted by (first, second) with
;   first < second < n, take a pair p = (i, j), a slot range lo <= k < hi (the slots one
;   thread sums) and own, the first pair with first >= lo (p < own iff i < lo: the list is
;   sorted and world.rs accumulate_par passes first.partition_point(|&i| i < lo)). Then the
;   contributions of p to slot k in scatter_pairs_range(lo, .., own) -- from the pairs below
;   own, `-F` to the second slot unless `!in_contact[k] || {skip_code}`; from own on, stopping at
;   `{stop_code}`, `+F` to the first slot and `-F` to the second if `{second_code}`
;   (conditions parsed from the code) -- are exactly those of the serial pass
;   scatter_pairs = scatter_pairs_range(0, .., 0) over all n slots, and exactly the entries of
;   Csr::build (`+` at the first slot, `-` at the second), and p adds to k at most once.
;   Second check: the stop condition holds for every later pair once it holds (it is
;   monotone in the sorted first slot), so the loop from own visits exactly the pairs with
;   own <= p and not stop(i). Both passes visit the pairs in increasing p (the loop over
;   0..own, then the loop from own; the serial loop over 0..n; Csr::build scatters in list
;   order), so every slot receives the same terms in the same order: the same bits, for any
;   split into ranges (accumulate_par's ranges partition 0..n: starts[0] = 0, increasing).
;   Candidates not in contact are skipped alike by every pass (and would add a zero:
;   lanes_zero_sum). So newton_total_csr's bound holds for scatter_pairs and the threaded
;   accumulation too.
; Justifies: granula_kernels::reference::{{scatter_pairs, scatter_pairs_range}} and
;   src/world.rs accumulate_par (threads give the serial bits), and the claim of
;   scatter_pairs that it sums in the order of accumulate_pairs with Csr::build.
; Assumes: the list is sorted by (first, second) with first < second (CellSearch::find
;   and ContactList keep it so; horizon::wake keeps list order); own is the partition point
;   of first < lo; the torque columns follow the force columns (the same loop bodies add
;   +c to both slots).
; Kind: linear integer arithmetic (QF_LIA), one pair and one slot (two checks). Generated
;   by tests/proofs.rs from the loop conditions of scatter_pairs_range in
;   kernels/src/reference.rs; do not edit (GRANULA_BLESS_PROOFS=1 regenerates it).
{expect}
(set-logic QF_LIA)
(declare-const n Int)
(declare-const lo Int)
(declare-const hi Int)
(declare-const own Int)
(declare-const p Int)
(declare-const i Int)
(declare-const j Int)
(declare-const k Int)
; conditions of scatter_pairs_range, as written in reference.rs
(define-fun skip ((i Int) (j Int) (lo Int) (hi Int)) Bool {skip})
(define-fun stop ((i Int) (j Int) (lo Int) (hi Int)) Bool {stop})
(define-fun second ((i Int) (j Int) (lo Int) (hi Int)) Bool {second})
; what slot k receives from pair p in a pass over the slots lo..hi
(define-fun plus ((lo Int) (hi Int) (own Int)) Bool (and (>= p own) (not (stop i j lo hi)) (= i k)))
(define-fun minus ((lo Int) (hi Int) (own Int)) Bool
  (or {from_below}
      (and (>= p own) (not (stop i j lo hi)) (second i j lo hi) (= j k))))
(assert (and (<= 0 i) (< i j) (< j n) (<= 0 p)))
(assert (and (<= 0 lo) (< lo hi) (<= hi n) (<= lo k) (< k hi)))
(assert (= (< p own) (< i lo)))
(assert (not (and (= (plus lo hi own) (plus 0 n 0))
                  (= (minus lo hi own) (minus 0 n 0))
                  (= (plus 0 n 0) (= i k))
                  (= (minus 0 n 0) (= j k))
                  (not (and (plus lo hi own) (minus lo hi own))))))
(check-sat)
{monotone}",
        expect = Status::Proved.header()
    )
}
