//! The committed files under `proofs/`: the generated copies are what the code generates now,
//! every file is a registered lemma with its header, and `proofs/README.md` lists the lemmas
//! and the marked regions as registered.

use granula_proofs::code::REGIONS;
use granula_proofs::{blessing, proofs_dir, read, Lemma, LEMMAS};

/// The committed copies of the generated lemmas are what the code generates now (with
/// `GRANULA_BLESS_PROOFS=1`: rewritten to it).
#[test]
fn generated_lemmas_match_committed_copies() {
    let mut stale = Vec::new();
    for lemma in LEMMAS.iter().filter(|l| l.generate.is_some()) {
        let path = proofs_dir().join(lemma.file());
        let now = lemma.text();
        if blessing() {
            std::fs::write(&path, &now).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
        } else if std::fs::read_to_string(&path).ok().as_deref() != Some(now.as_str()) {
            stale.push(format!("proofs/{}", lemma.file()));
        }
    }
    assert!(
        stale.is_empty(),
        "the code now generates different lemmas than the committed {}: a constant of the code, or the code \
         they model (their `; Code:` lines), changed; review, then run \
         `GRANULA_BLESS_PROOFS=1 cargo test --release -p granula-proofs` to update them",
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
    assert_eq!(on_disk, registered, "files under proofs/ and the lemmas of granula_proofs::LEMMAS (proofs/src/lib.rs) differ");
    for lemma in LEMMAS {
        let text = lemma.committed();
        for field in ["; Lemma: ", "; Justifies: ", "; Assumes: ", "; Kind: ", lemma.status.header()] {
            assert!(text.contains(field), "{}: header lacks `{field}`", lemma.file());
        }
    }
    let readme = read(&proofs_dir().join("README.md"));
    let rows = |l: &&str| l.starts_with("| `");
    let cells = |l: &str| l.trim_matches('|').split('|').map(|c| c.trim().to_string()).collect::<Vec<_>>();
    let table: Vec<(String, String, String)> = readme
        .lines()
        .filter(rows)
        .filter(|l| l.contains(".smt2`"))
        .map(cells)
        .map(|r| (r[0].trim_matches('`').to_string(), r[1].trim_matches('`').to_string(), r[r.len() - 1].clone()))
        .collect();
    let expected: Vec<(String, String, String)> =
        LEMMAS.iter().map(|l| (l.name.to_string(), l.file(), l.status.readme().to_string())).collect();
    assert_eq!(table, expected, "proofs/README.md table (lemma | file | justifies | status) is out of date");
    // The table of marked code: region | what it marks | the lemmas that model it.
    let regions: Vec<(String, String)> =
        readme.lines().filter(rows).filter(|l| !l.contains(".smt2`")).map(cells).map(|r| (r[0].trim_matches('`').to_string(), r[r.len() - 1].clone())).collect();
    let expected: Vec<(String, String)> = REGIONS
        .iter()
        .map(|r| {
            let lemmas: Vec<String> = LEMMAS.iter().filter(|l| l.code.contains(&r.name)).map(|l| format!("`{}`", l.name)).collect();
            (r.name.to_string(), lemmas.join(", "))
        })
        .collect();
    assert_eq!(regions, expected, "proofs/README.md table of marked code (region | marks | modelled by) is out of date");
}
