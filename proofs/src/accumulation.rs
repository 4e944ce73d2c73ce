//! Generated lemma of the accumulation order of slot ranges: the loop conditions of the
//! reference's `scatter_pairs_range`, parsed from the normalised code of its marked region.

use crate::code;
use crate::Status;

/// A comparison operator of the code and its SMT-LIB name (two-character ones first).
const COMPARISONS: [(&str, &str); 5] = [("<=", "<="), (">=", ">="), ("==", "="), ("<", "<"), (">", ">")];

/// A condition of the code over the slots `i`, `j`, `lo`, `hi` (comparisons joined by `||`
/// or `&&`, normalised: no whitespace) as it reads with spaces, and as an SMT-LIB term.
pub fn smt_condition(code: &str) -> (String, String) {
    let comparison = |c: &str| -> (String, String) {
        let known = |w: &str| matches!(w, "i" | "j" | "lo" | "hi");
        let found = COMPARISONS.iter().find_map(|&(op, smt)| c.split_once(op).map(|(a, b)| (a, op, smt, b)));
        match found {
            Some((a, op, smt, b)) if known(a) && known(b) => (format!("{a} {op} {b}"), format!("({smt} {a} {b})")),
            _ => panic!("reference.rs: cannot translate the condition `{c}` of scatter_pairs_range: update proofs/src/accumulation.rs"),
        }
    };
    for (join, smt) in [("||", "or"), ("&&", "and")] {
        if code.contains(join) {
            let (text, terms): (Vec<String>, Vec<String>) = code.split(join).map(comparison).unzip();
            return (text.join(&format!(" {join} ")), format!("({smt} {})", terms.join(" ")));
        }
    }
    comparison(code)
}

/// The `if` tests of normalised code, in order: each one's condition and the body of its
/// block (between the braces).
fn if_tests(code: &str) -> Vec<(&str, &str)> {
    let b = code.as_bytes();
    let mut tests = Vec::new();
    let mut at = 0;
    while let Some(k) = code[at..].find("if").map(|k| k + at) {
        at = k + 2;
        let word = |i: usize| b.get(i).is_some_and(|c| c.is_ascii_alphanumeric() || *c == b'_');
        if (k > 0 && word(k - 1)) || word(k + 2) {
            continue;
        }
        // The condition runs to the first `{` outside brackets.
        let start = if b.get(k + 2) == Some(&b' ') { k + 3 } else { k + 2 };
        let mut depth = 0i32;
        let mut open = None;
        for (q, &c) in b.iter().enumerate().skip(start) {
            match c {
                b'(' | b'[' => depth += 1,
                b')' | b']' => depth -= 1,
                b'{' if depth == 0 => {
                    open = Some(q);
                    break;
                }
                _ => {}
            }
        }
        let Some(open) = open else { break };
        let mut depth = 0;
        let close = b[open..]
            .iter()
            .enumerate()
            .find_map(|(q, &c)| {
                match c {
                    b'{' => depth += 1,
                    b'}' => depth -= 1,
                    _ => {}
                }
                (depth == 0).then_some(open + q)
            })
            .expect("a closed block");
        tests.push((&code[start..open], &code[open + 1..close]));
    }
    tests
}

/// The conditions of `scatter_pairs_range` (region `scatter_pairs_range`), as they read and
/// as SMT-LIB terms: skip in the loop over the pairs below `own` (beside `!in_contact[k]`),
/// break of the loop from `own`, and whether that loop adds to the second slot.
pub fn scatter_conditions() -> [(String, String); 3] {
    let body = code::code("scatter_pairs_range");
    let find = |s: &str| body.find(s).unwrap_or_else(|| panic!("reference.rs scatter_pairs_range lacks `{s}` (normalised): update proofs/src/accumulation.rs"));
    let incoming = find("for k in 0..own.min(n){");
    let own_loop = find("for k in own..n{");
    assert!(incoming < own_loop, "reference.rs scatter_pairs_range: the loops changed order");
    let (below, rest) = (&body[incoming..own_loop], &body[own_loop..]);
    for (segment, statements) in [
        (below, &["let j=pair_j[k]as usize", "let j=j-lo", "fx[j]-=f.fx[k]", "tx[j]+=f.cx[k]"][..]),
        (rest, &["let i=pair_i[k]as usize", "let i=i-lo", "fx[i]+=f.fx[k]", "tx[i]+=f.cx[k]", "let j=pair_j[k]as usize", "fx[j]-=f.fx[k]"][..]),
    ] {
        for s in statements {
            assert!(segment.contains(s), "reference.rs scatter_pairs_range lacks `{s}` (normalised) in a loop: update proofs/src/accumulation.rs");
        }
    }
    let skip = if_tests(below)
        .into_iter()
        .find_map(|(c, body)| (body == "continue").then(|| c.strip_prefix("!in_contact[k]||").or_else(|| c.strip_suffix("||!in_contact[k]"))).flatten())
        .expect("reference.rs scatter_pairs_range: the skip test of the incoming loop (`if !in_contact[k] || ... { continue }` or `if ... || !in_contact[k] { continue }`) is missing");
    let tests = if_tests(rest);
    let stop = tests.iter().find_map(|&(c, body)| (body == "break").then_some(c)).expect("reference.rs scatter_pairs_range: the break of the own loop is missing");
    let second = tests
        .iter()
        .find_map(|&(c, _)| (c.contains('j') && !c.contains("in_contact")).then_some(c))
        .expect("reference.rs scatter_pairs_range: the test before adding to the second slot is missing");
    assert!(tests.contains(&("!in_contact[k]", "continue")), "reference.rs scatter_pairs_range: the own loop no longer skips candidates not in contact");
    [skip, stop, second].map(smt_condition)
}

/// The generated lemma `accumulation_range_order`.
pub fn accumulation_range_order() -> String {
    accumulation_lemma(true)
}

/// The slot-range accumulation with (`incoming`) or without its loop over the pairs whose
/// first slot lies below the range (a false variant).
pub fn accumulation_lemma(incoming: bool) -> String {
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
;   by proofs/src/accumulation.rs from the loop conditions of scatter_pairs_range in
;   kernels/src/reference.rs (the code it models: its `; Code:` lines); do not edit
;   (GRANULA_BLESS_PROOFS=1 regenerates it).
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
