//! Marked code: the parts of the simulator's source that lemmas model.
//!
//! A *region* is marked in the source by two comment lines of their own,
//! `// lemma <region>: begin` and `// lemma <region>: end`, in any `.rs` file under `src/` or
//! `kernels/src/` (they are looked for in every such file, so code may move between files).
//! Its code is the text between the two lines, compared in a [`normalise`]d form that
//! `cargo fmt` cannot change: comments and whitespace removed (one space kept between two
//! words), a trailing comma or a semicolon before a closing bracket dropped, the braces of a
//! single-expression closure or match-arm body taken off. Each lemma that models a
//! region records its [`fingerprint`] in a header line `; Code: <region> <fingerprint>`;
//! `tests/code.rs` fails, naming the lemmas to review, where the code no longer has that
//! fingerprint (and `GRANULA_BLESS_PROOFS=1` records the new one).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A region of the source that lemmas model (`LEMMAS`' `code` lists name them).
#[derive(Clone, Copy, Debug)]
pub struct Region {
    /// The name in its markers.
    pub name: &'static str,
    /// What the markers enclose (and where it was when it was marked).
    pub marks: &'static str,
}

/// Every marked region, in the order of `proofs/README.md`.
pub const REGIONS: &[Region] = &[
    Region { name: "horizon_storage", marks: "`stored_horizon` and `stored_speed` (kernels/src/horizon.rs)" },
    Region {
        name: "write_back_horizon",
        marks: "the statement of the world's `write_back` that stores a new horizon, \
                `horizons[k as usize - list_start] = horizon::stored_horizon(pair_horizon(p, i, j, reach));` (src/world/horizons.rs)",
    },
    Region {
        name: "set_frame_speeds",
        marks: "the statement of the world's `set_frame_speeds` that stores the frame speeds, \
                `self.frame_speeds.extend(… horizon::stored_speed(horizon::frame_speed(frame(i), frame(j)))));` (src/world/horizons.rs)",
    },
    Region {
        name: "horizon_formulas",
        marks: "`advance_travel`, `frame_speed`, `frame_time`, `reach`, `travel_step`, `advanced_travel` and `horizon` (kernels/src/horizon.rs)",
    },
    Region { name: "wake_test", marks: "`wake_reference_from`, the scalar horizon test and its compaction (kernels/src/horizon.rs)" },
    Region { name: "drifted", marks: "`drifted`, the drift `x + v * dt` (kernels/src/integrate.rs)" },
    Region { name: "morton_codes", marks: "`spread`, `SPREAD_MASKS`, `SPREAD_SHIFTS`, `compact`, `encode` and `decode` (kernels/src/morton.rs)" },
    Region { name: "all_zero", marks: "`all_zero` (kernels/src/simd/kernel.rs)" },
    Region { name: "reject", marks: "`reject`, the rejection pass (kernels/src/simd/kernel.rs)" },
    Region { name: "live_lanes", marks: "the statement of `normal_phase` that sets the live lanes, `let live = touching & k_t.gt(zero);` (kernels/src/simd/kernel.rs)" },
    Region { name: "live_or_zero", marks: "the stores of `cap_phase`, from `let live_or_zero` to its result (kernels/src/simd/kernel.rs)" },
    Region { name: "chunk_lanes", marks: "the chunks of a block of `contacts` and their lane masks `lanes` (kernels/src/simd/kernel.rs)" },
    Region { name: "scatter_pairs_range", marks: "`scatter_pairs_range` of the reference (kernels/src/reference.rs)" },
    Region { name: "sum_lines_loops", marks: "the slot test `line_of` and the two loops of `sum_lines` (kernels/src/simd/accumulate.rs)" },
];

/// The region called `name`; panics if it is not in [`REGIONS`].
pub fn region(name: &str) -> &'static Region {
    REGIONS.iter().find(|r| r.name == name).unwrap_or_else(|| panic!("no region `{name}` in granula_proofs::code::REGIONS"))
}

/// The repository's root (the parent of `proofs/`).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("proofs/ has a parent").to_path_buf()
}

/// The directories whose `.rs` files are searched for markers, relative to [`root`].
pub const SEARCHED: [&str; 2] = ["src", "kernels/src"];

/// The begin marker of region `name`.
pub fn begin_marker(name: &str) -> String {
    format!("// lemma {name}: begin")
}

/// The end marker of region `name`.
pub fn end_marker(name: &str) -> String {
    format!("// lemma {name}: end")
}

/// A region as found in the source.
#[derive(Clone, Debug)]
pub struct Found {
    /// The file, relative to [`root`].
    pub file: String,
    /// Line number of the begin marker (from 1).
    pub line: usize,
    /// The code between the markers, [`normalise`]d.
    pub code: String,
}

impl Found {
    /// The [`fingerprint`] of the code.
    pub fn fingerprint(&self) -> String {
        fingerprint(&self.code)
    }
}

/// What a search of the sources found: the well-formed regions by name, and every problem
/// with a marker (unpaired, repeated, out of order, not on a line of its own, malformed).
#[derive(Debug, Default)]
pub struct Scan {
    pub regions: BTreeMap<String, Found>,
    pub problems: Vec<String>,
}

/// The markers of every `.rs` file under [`SEARCHED`], read once per process.
pub fn scan() -> &'static Scan {
    static SCAN: OnceLock<Scan> = OnceLock::new();
    SCAN.get_or_init(|| {
        let root = root();
        let mut files = Vec::new();
        for dir in SEARCHED {
            rust_files(&root.join(dir), &mut files);
        }
        files.sort();
        let sources: Vec<(String, String)> = files
            .iter()
            .map(|f| {
                let name = f.strip_prefix(&root).unwrap_or(f).to_string_lossy().replace('\\', "/");
                (name, std::fs::read_to_string(f).unwrap_or_else(|e| panic!("cannot read {}: {e}", f.display())))
            })
            .collect();
        scan_sources(&sources)
    })
}

/// The region `name` as found in the source, or why it was not.
pub fn find(name: &str) -> Result<&'static Found, String> {
    let scan = scan();
    scan.regions.get(name).ok_or_else(|| {
        let related: Vec<&String> = scan.problems.iter().filter(|p| p.contains(&format!("`{name}`"))).collect();
        if related.is_empty() {
            format!(
                "no `{}` … `{}` in any .rs file under src/ or kernels/src/ (region `{name}`: {})",
                begin_marker(name),
                end_marker(name),
                region(name).marks
            )
        } else {
            format!("region `{name}` is not well marked: {}", related.iter().map(|s| s.as_str()).collect::<Vec<_>>().join("; "))
        }
    })
}

/// The normalised code of region `name`; panics, naming the marker, if it is not marked.
pub fn code(name: &str) -> &'static str {
    match find(name) {
        Ok(found) => &found.code,
        Err(e) => panic!("{e}"),
    }
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = std::fs::read_dir(dir).unwrap_or_else(|e| panic!("cannot read the directory {}: {e}", dir.display()));
    for entry in entries {
        let path = entry.expect("readable directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// A marker line: the region's name and whether it begins it, or `None` for another line;
/// `Err` for a line that looks like a marker but is not one.
fn marker(line: &str) -> Option<Result<(&str, bool), String>> {
    let at = line.find("// lemma ")?;
    let trimmed = line.trim();
    let rest = &line[at + "// lemma ".len()..];
    let (name, begin) = if let Some(name) = rest.trim_end().strip_suffix(": begin") {
        (name, true)
    } else if let Some(name) = rest.trim_end().strip_suffix(": end") {
        (name, false)
    } else {
        // A comment that mentions a lemma (`// lemma x shows …`), not a marker.
        return None;
    };
    if !trimmed.starts_with("// lemma ") {
        return Some(Err(format!("`{trimmed}` is not a comment line of its own")));
    }
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_') {
        return Some(Err(format!("`{trimmed}`: a region's name is lowercase letters, digits and `_`")));
    }
    Some(Ok((name, begin)))
}

/// [`scan`] over `(file, text)` pairs.
pub fn scan_sources(sources: &[(String, String)]) -> Scan {
    // name -> (file, line index, begin)
    let mut marks: BTreeMap<&str, Vec<(&str, usize, bool)>> = BTreeMap::new();
    let mut scan = Scan::default();
    for (file, text) in sources {
        for (n, line) in text.lines().enumerate() {
            match marker(line) {
                None => {}
                Some(Err(e)) => scan.problems.push(format!("{file}:{}: {e}", n + 1)),
                Some(Ok((name, begin))) => marks.entry(name).or_default().push((file, n, begin)),
            }
        }
    }
    for (name, found) in marks {
        let begins: Vec<_> = found.iter().filter(|m| m.2).collect();
        let ends: Vec<_> = found.iter().filter(|m| !m.2).collect();
        let at = |m: &(&str, usize, bool)| format!("{}:{}", m.0, m.1 + 1);
        let list = |ms: &[&(&str, usize, bool)]| ms.iter().map(|m| at(m)).collect::<Vec<_>>().join(", ");
        match (begins.as_slice(), ends.as_slice()) {
            ([b], [e]) if b.0 == e.0 && b.1 < e.1 => {
                let text = &sources.iter().find(|s| s.0 == b.0).expect("the marker's file").1;
                let code: Vec<&str> = text.lines().skip(b.1 + 1).take(e.1 - b.1 - 1).collect();
                scan.regions.insert(name.to_string(), Found { file: b.0.to_string(), line: b.1 + 1, code: normalise(&code.join("\n")) });
            }
            ([b], [e]) => scan.problems.push(format!("region `{name}`: its begin ({}) is not followed by its end ({}) in the same file", at(b), at(e))),
            _ => scan.problems.push(format!("region `{name}` has {} begin markers ({}) and {} end markers ({}): one of each", begins.len(), list(&begins), ends.len(), list(&ends))),
        }
    }
    scan
}

fn is_word(c: char) -> bool {
    c.is_alphanumeric() || c == '_'
}

/// Where the literal (string, raw string, byte string, character) starting at `c[i]` ends,
/// or `None` if none starts there (a lifetime's quote is not a literal).
fn literal_end(c: &[char], i: usize) -> Option<usize> {
    let at = |k: usize| c.get(k).copied();
    let word_before = i > 0 && is_word(c[i - 1]);
    let mut k = i;
    if !word_before && at(k) == Some('b') && matches!(at(k + 1), Some('"' | '\'' | 'r')) {
        k += 1;
    }
    if (!word_before || k > i) && at(k) == Some('r') && matches!(at(k + 1), Some('"' | '#')) {
        // Raw string: r#…#"…"#…#.
        let mut hashes = 0;
        let mut q = k + 1;
        while at(q) == Some('#') {
            hashes += 1;
            q += 1;
        }
        if at(q) != Some('"') {
            return None;
        }
        q += 1;
        while q < c.len() {
            if c[q] == '"' && (1..=hashes).all(|h| at(q + h) == Some('#')) {
                return Some(q + 1 + hashes);
            }
            q += 1;
        }
        return Some(c.len());
    }
    match at(k) {
        Some('"') if k == i || c[i] == 'b' => {
            let mut q = k + 1;
            while q < c.len() {
                match c[q] {
                    '\\' => q += 2,
                    '"' => return Some(q + 1),
                    _ => q += 1,
                }
            }
            Some(c.len())
        }
        Some('\'') if at(k + 1) == Some('\\') => {
            let mut q = k + 2;
            while q < c.len() && c[q] != '\'' {
                q += 1;
            }
            Some((q + 1).min(c.len()))
        }
        Some('\'') if at(k + 2) == Some('\'') => Some(k + 3),
        _ => None,
    }
}

/// `code` in a form that formatting does not change: comments (`//…`, `/*…*/`, doc
/// comments included) and whitespace removed, except one space between two word characters
/// (`let mut x`, `as u64`); literals kept as written; a comma before `)`, `]`, `}`, `>` or `{`
/// (a trailing comma, of a where clause too) and a semicolon before `}` dropped (rustfmt adds
/// both), and the braces of a closure's or a match arm's body that is a single expression
/// taken off (`unbrace`: rustfmt adds them where the body spans lines). Not normalised:
/// nested parentheses (rustfmt's `remove_nested_parens`).
pub fn normalise(code: &str) -> String {
    let c: Vec<char> = code.chars().collect();
    let mut out = String::new();
    // Whitespace or a comment since the last character written.
    let mut space = false;
    // The last character written, if it was code (not the end of a literal).
    let mut last: Option<char> = None;
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        let next = c.get(i + 1).copied();
        if ch == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
            space = true;
            continue;
        }
        if ch == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            space = true;
            continue;
        }
        if ch.is_whitespace() {
            space = true;
            i += 1;
            continue;
        }
        if space && out.chars().last().is_some_and(is_word) && is_word(ch) {
            out.push(' ');
        }
        space = false;
        if let Some(end) = literal_end(&c, i) {
            out.extend(&c[i..end]);
            last = None;
            i = end;
            continue;
        }
        if (matches!(ch, ')' | ']' | '}' | '>' | '{') && last == Some(',')) || (ch == '}' && last == Some(';')) {
            out.pop();
        }
        out.push(ch);
        last = Some(ch);
        i += 1;
    }
    unbrace(&out)
}

/// Normalised code with the braces of single-expression blocks that rustfmt adds or removes
/// taken off: a closure's body (`|x|{e}` is `|x|e`) and a match arm's (`=>{e}` is `=>e,`, the
/// comma then dropped before a closing bracket). A block with a statement (a `;` in it) keeps
/// its braces.
fn unbrace(code: &str) -> String {
    let c: Vec<char> = code.chars().collect();
    let mut out = String::new();
    let mut i = 0;
    while i < c.len() {
        if let Some(end) = literal_end(&c, i) {
            out.extend(&c[i..end]);
            i = end;
            continue;
        }
        let arm = c[i] == '=' && c.get(i + 1) == Some(&'>');
        let opens = if arm { i + 2 } else { i + 1 };
        if (c[i] == '|' || arm) && c.get(opens) == Some(&'{') {
            if let Some((close, single)) = block_end(&c, opens) {
                if single && close > opens + 1 {
                    out.extend(&c[i..opens]);
                    out += &unbrace(&c[opens + 1..close].iter().collect::<String>());
                    if arm && !matches!(c.get(close + 1), Some(')' | ']' | '}' | ',')) {
                        out.push(',');
                    }
                    i = close + 1;
                    continue;
                }
            }
        }
        out.push(c[i]);
        i += 1;
    }
    out
}

/// The index of the `}` closing the block opened at `c[open]`, and whether the block is a
/// single expression (no `;` directly in it).
fn block_end(c: &[char], open: usize) -> Option<(usize, bool)> {
    let mut depth = 0;
    let mut single = true;
    let mut i = open;
    while i < c.len() {
        if let Some(end) = literal_end(c, i) {
            i = end;
            continue;
        }
        match c[i] {
            '{' | '(' | '[' => depth += 1,
            '}' | ')' | ']' => {
                depth -= 1;
                if depth == 0 {
                    return Some((i, single));
                }
            }
            ';' if depth == 1 => single = false,
            _ => {}
        }
        i += 1;
    }
    None
}

/// The FNV-1a 64-bit hash of `normalised`, as 16 hexadecimal digits.
pub fn fingerprint(normalised: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in normalised.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The `; Code:` header lines of a lemma that models `regions`, with their fingerprints now.
pub fn header_lines(regions: &[&str]) -> String {
    regions.iter().map(|r| format!("; Code: {r} {}\n", fingerprint(code(r)))).collect()
}

/// The `(region, fingerprint)` pairs of the `; Code:` lines of a lemma's text, in order.
pub fn recorded(text: &str) -> Vec<(String, String)> {
    text.lines()
        .filter_map(|l| l.strip_prefix("; Code: "))
        .map(|rest| {
            let mut words = rest.split_whitespace();
            let name = words.next().unwrap_or("").to_string();
            (name, words.next().unwrap_or("").to_string())
        })
        .collect()
}

/// `text` with its `; Code:` lines replaced by `lines` (placed before the `; Expect:` line
/// if it had none).
pub fn with_header_lines(text: &str, lines: &str) -> String {
    let mut out = String::new();
    let mut placed = false;
    for line in text.split_inclusive('\n') {
        if line.starts_with("; Code: ") {
            if !placed {
                out += lines;
                placed = true;
            }
            continue;
        }
        if line.starts_with("; Expect: ") && !placed {
            out += lines;
            placed = true;
        }
        out += line;
    }
    assert!(placed, "a lemma's header has a `; Expect:` line");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formatting_does_not_change_the_normal_form() {
        let written = "let line_of = |x: u32| Some((x as usize).wrapping_sub(lo)).filter(|&s| s < len); // one test\n\
                       for k in 0..own.min(n) {\n    let Some(j) = line_of(pair_j[k]) else { continue };\n    f(a, b, \"a  b // c\", '/', b'\\'');\n}\n\
                       fn g<'a, T: X + ?Sized>(x: &'a T) -> usize where T: Y { 0 }";
        let formatted = "let line_of =\n    |x: u32| Some((x as usize).wrapping_sub(lo)).filter(|&s| s < len);\n\
                         /* the own loop */ for k in 0..own.min(n) {\n    let Some(j) = line_of(pair_j[k]) else {\n        continue;\n    };\n    f(\n        a,\n        b,\n        \"a  b // c\",\n        '/',\n        b'\\'',\n    );\n}\n\
                         fn g<\n    'a,\n    T: X + ?Sized,\n>(\n    x: &'a T,\n) -> usize\nwhere\n    T: Y,\n{\n    0\n}";
        assert_eq!(normalise(written), normalise(formatted));
        for (a, b) in [
            ("let lanes = |c: &Chunk<N>| if c.valid == N { all } else { V::splat(0.0) };", "let lanes = |c: &Chunk<N>| {\n    if c.valid == N {\n        all\n    } else {\n        V::splat(0.0)\n    }\n};"),
            ("match x { A => f(a, b), B => { g() } }", "match x {\n    A => {\n        f(a, b)\n    }\n    B => g(),\n}"),
            ("v.map(|x| { x + 1 })", "v.map(|x| x + 1)"),
        ] {
            assert_eq!(normalise(a), normalise(b), "{a}");
        }
        assert_ne!(normalise("v.map(|x| { f(x); })"), normalise("v.map(|x| { f(x); g(x) })"));
        assert_eq!(
            normalise(written),
            "let line_of=|x:u32|Some((x as usize).wrapping_sub(lo)).filter(|&s|s<len);for k in 0..own.min(n){let Some(j)=line_of(pair_j[k])else{continue}\
             ;f(a,b,\"a  b // c\",'/',b'\\'')}fn g<'a,T:X+?Sized>(x:&'a T)->usize where T:Y{0}"
        );
    }

    #[test]
    fn an_edit_changes_the_normal_form() {
        for (a, b) in [("j < lo || j >= hi", "j < lo || j > hi"), ("let mut x = 1;", "let mutx = 1;"), ("f(\"a b\")", "f(\"a  b\")"), ("x + v * dt", "x + dt * v")] {
            assert_ne!(normalise(a), normalise(b), "{a} / {b}");
        }
    }

    #[test]
    fn markers_delimit_regions() {
        let sources = [
            ("a.rs".to_string(), "fn f() {\n    // lemma one: begin\n    let x = 1; // the first\n    // lemma one: end\n}\n".to_string()),
            ("b.rs".to_string(), "// lemma two: begin\n// lemma two: begin\nx\n// lemma two: end\nlet y = 2; // lemma three: begin\n// lemma Four: end\n".to_string()),
        ];
        let scan = scan_sources(&sources);
        assert_eq!(scan.regions.keys().collect::<Vec<_>>(), ["one"]);
        assert_eq!((scan.regions["one"].file.as_str(), scan.regions["one"].line, scan.regions["one"].code.as_str()), ("a.rs", 2, "let x=1;"));
        assert_eq!(scan.problems.len(), 3, "{:?}", scan.problems);
    }
}
