//! The code that lemmas model: every registered region is marked in the source
//! (`// lemma <region>: begin` … `// lemma <region>: end`, in any `.rs` file under `src/` or
//! `kernels/src/`), and its normalised code still has the fingerprint that each lemma
//! modelling it recorded (`; Code: <region> <fingerprint>`). Reformatting the code changes
//! no fingerprint; an edit of it fails here and names the lemmas to review.

use granula_proofs::code::{self, REGIONS};
use granula_proofs::{blessing, proofs_dir, Lemma, LEMMAS};

/// The lemmas that model region `name`.
fn modelled_by(name: &str) -> Vec<&'static Lemma> {
    LEMMAS.iter().filter(|l| l.code.contains(&name)).collect()
}

fn files(lemmas: &[&Lemma]) -> String {
    lemmas.iter().map(|l| format!("proofs/{}", l.file())).collect::<Vec<_>>().join(", ")
}

/// Every registered region is marked, once, in the source.
#[test]
fn every_region_is_marked() {
    let missing: Vec<String> = REGIONS
        .iter()
        .filter_map(|r| code::find(r.name).err().map(|e| format!("{e}\n  (modelled by {})", files(&modelled_by(r.name)))))
        .collect();
    assert!(missing.is_empty(), "code that lemmas model is not marked:\n{}", missing.join("\n"));
}

/// Every marker is well formed and marks a registered region that some lemma models, and every
/// lemma names registered regions.
#[test]
fn markers_are_well_formed_and_registered() {
    let scan = code::scan();
    let mut problems = scan.problems.clone();
    for (name, found) in &scan.regions {
        if !REGIONS.iter().any(|r| r.name == name) {
            problems.push(format!("{}:{}: region `{name}` is not in granula_proofs::code::REGIONS (proofs/src/code.rs)", found.file, found.line));
        }
    }
    for r in REGIONS {
        if modelled_by(r.name).is_empty() {
            problems.push(format!("region `{}` is modelled by no lemma of granula_proofs::LEMMAS", r.name));
        }
    }
    for lemma in LEMMAS {
        for name in lemma.code {
            if !REGIONS.iter().any(|r| r.name == *name) {
                problems.push(format!("lemma {} models `{name}`, which is not in granula_proofs::code::REGIONS", lemma.name));
            }
        }
    }
    assert!(problems.is_empty(), "markers of modelled code:\n{}", problems.join("\n"));
}

/// Each lemma's `; Code:` lines name the regions it models, with the fingerprints of their
/// code now (with `GRANULA_BLESS_PROOFS=1`: the hand-written lemmas' lines are rewritten to
/// them; the generated copies are rewritten by `tests/committed.rs`). A region that is not
/// marked is left to [`every_region_is_marked`].
#[test]
fn modelled_code_is_unchanged() {
    let mut changed: Vec<(String, Vec<String>)> = Vec::new();
    let mut problems = Vec::new();
    for lemma in LEMMAS {
        if blessing() && lemma.generate.is_some() {
            // Rewritten whole by tests/committed.rs, which may run after this test.
            continue;
        }
        let text = lemma.committed();
        let recorded = code::recorded(&text);
        let names: Vec<&str> = recorded.iter().map(|(n, _)| n.as_str()).collect();
        if names != lemma.code {
            problems.push(format!("proofs/{}: its `; Code:` lines name {names:?}, the registry (proofs/src/lib.rs) {:?}", lemma.file(), lemma.code));
            continue;
        }
        let mut lines = String::new();
        let mut stale = false;
        for (name, fingerprint) in &recorded {
            match code::find(name) {
                Ok(found) => {
                    let now = found.fingerprint();
                    lines += &format!("; Code: {name} {now}\n");
                    if *fingerprint != now {
                        stale = true;
                        match changed.iter_mut().find(|(r, _)| r == name) {
                            Some((_, lemmas)) => lemmas.push(format!("proofs/{} (recorded {fingerprint})", lemma.file())),
                            None => changed.push((name.clone(), vec![format!("proofs/{} (recorded {fingerprint})", lemma.file())])),
                        }
                    }
                }
                Err(_) => lines += &format!("; Code: {name} {fingerprint}\n"),
            }
        }
        if stale && blessing() {
            let path = proofs_dir().join(lemma.file());
            std::fs::write(&path, code::with_header_lines(&text, &lines)).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    if blessing() {
        return;
    }
    let report: Vec<String> = changed
        .iter()
        .map(|(name, lemmas)| {
            let found = code::find(name).expect("found above");
            format!(
                "region `{name}` ({}:{}) now has the fingerprint {}: review {} against it. Its code, normalised:\n    {}",
                found.file,
                found.line,
                found.fingerprint(),
                lemmas.join(", "),
                found.code
            )
        })
        .collect();
    assert!(
        report.is_empty(),
        "code that lemmas model changed (not only its formatting):\n{}\nOnce the lemmas are reviewed (and updated), record the new \
         fingerprints with `GRANULA_BLESS_PROOFS=1 cargo test --release -p granula-proofs`",
        report.join("\n")
    );
}
