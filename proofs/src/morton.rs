//! Generated lemmas of Morton codes, from `SPREAD_MASKS`, `SPREAD_SHIFTS`, `BITS` and
//! `MAX_COORD` (`granula_kernels::morton`) and the steps of `spread` and `compact` as the
//! marked region `morton_codes` writes them (parsed from its normalised code).

use granula_kernels::morton::{BITS, MAX_COORD, SPREAD_MASKS, SPREAD_SHIFTS};

use crate::code;
use crate::smt::bv64;
use crate::Status;

/// The normalised body of `fn <name>(` in the region `morton_codes` (the text between its
/// braces).
fn morton_body(name: &str) -> &'static str {
    let region = code::code("morton_codes");
    let start = region
        .find(&format!("fn {name}("))
        .unwrap_or_else(|| panic!("region morton_codes has no `fn {name}(`: update proofs/src/morton.rs"));
    let open = start + region[start..].find('{').expect("a function body");
    let mut depth = 0;
    for (k, ch) in region[open..].char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => {
                depth -= 1;
                if depth == 0 {
                    return &region[open + 1..open + k];
                }
            }
            _ => {}
        }
    }
    panic!("region morton_codes: the body of `fn {name}(` does not end")
}

/// The statements of `fn <name>(` in `morton_codes` (normalised: no whitespace but between
/// words), the last one the result.
fn morton_statements(name: &str) -> Vec<&'static str> {
    morton_body(name).split(';').collect()
}

/// The value of a mask expression of morton.rs.
fn morton_mask(expr: &str, masks: &[u64; 5]) -> u64 {
    if expr == "MAX_COORD as u64" {
        return MAX_COORD as u64;
    }
    masks[constant_index(expr, "SPREAD_MASKS")]
}

/// `k` of `<array>[k]`; panics unless `expr` is that.
fn constant_index(expr: &str, array: &str) -> usize {
    expr.strip_prefix(array)
        .and_then(|r| r.strip_prefix('['))
        .and_then(|r| r.strip_suffix(']'))
        .and_then(|i| i.parse::<usize>().ok())
        .unwrap_or_else(|| panic!("morton.rs: `{expr}` is not an entry of {array}: update proofs/src/morton.rs"))
}

/// The amount of a shift of morton.rs: an entry of `SPREAD_SHIFTS`.
fn morton_shift(expr: &str) -> u32 {
    SPREAD_SHIFTS[constant_index(expr, "SPREAD_SHIFTS")]
}

/// `spread` or `compact` of morton.rs as an SMT-LIB term, statement by statement: the
/// argument, then `x = (x | (x << SPREAD_SHIFTS[s])) & mask;` steps, then the result.
fn shift_chain(name: &str, masks: &[u64; 5]) -> String {
    let mut term = String::new();
    let mut close = 0;
    for statement in morton_statements(name) {
        let unknown = || -> ! { panic!("morton.rs `{name}`: the statement `{statement}` (normalised) is not understood: update proofs/src/morton.rs") };
        if statement == "let mut x=(v&MAX_COORD)as u64" {
            term += &format!("(let ((x (bvand ((_ zero_extend 32) v) {}))) ", bv64(MAX_COORD as u64));
            close += 1;
        } else if let Some(mask) = statement.strip_prefix("let mut x=x&") {
            term += &format!("(let ((x (bvand x {}))) ", bv64(morton_mask(mask, masks)));
            close += 1;
        } else if let Some(rest) = statement.strip_prefix("x=(x|(x") {
            let (op, rest) = rest.split_at(2);
            let shift = match op {
                "<<" => "bvshl",
                ">>" => "bvlshr",
                _ => unknown(),
            };
            let (by, mask) = rest.split_once("))&").unwrap_or_else(|| unknown());
            term += &format!("(let ((x (bvand (bvor x ({shift} x (_ bv{} 64))) {}))) ", morton_shift(by), bv64(morton_mask(mask, masks)));
            close += 1;
        } else if statement == "x" {
            term += "x";
        } else if statement == "x as u32" {
            term += "((_ extract 31 0) x)";
        } else {
            unknown();
        }
    }
    term + &")".repeat(close)
}

/// The code's Morton functions, plus bit-by-bit specifications that do not use the masks.
fn morton_prelude(masks: &[u64; 5]) -> String {
    assert_eq!(morton_body("encode"), "spread(x)|(spread(y)<<1)|(spread(z)<<2)", "morton.rs encode changed: update proofs/src/morton.rs");
    assert_eq!(morton_body("decode"), "(compact(code),compact(code>>1),compact(code>>2))", "morton.rs decode changed: update proofs/src/morton.rs");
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
; spread and compact as written in kernels/src/morton.rs (region morton_codes), shifts from
; SPREAD_SHIFTS, masks from SPREAD_MASKS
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
; Kind: bit vectors (QF_BV), bit-blasted. Generated by proofs/src/morton.rs from
;   granula_kernels::morton::{{SPREAD_MASKS, SPREAD_SHIFTS, BITS, MAX_COORD}} and the steps
;   of spread/compact/encode/decode in kernels/src/morton.rs (the code it models: its
;   `; Code:` line); do not edit (GRANULA_BLESS_PROOFS=1 regenerates it).
{}
",
        Status::Proved.header()
    )
}

pub fn spread_lemma(masks: &[u64; 5]) -> String {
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

pub fn morton_spread() -> String {
    spread_lemma(&SPREAD_MASKS)
}

pub fn morton_compact() -> String {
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

pub fn morton_bijection() -> String {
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

pub fn morton_z_order() -> String {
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
