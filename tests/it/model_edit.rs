//! A model edit run end to end in a temporary copy of the tree: the change
//! shows up as exactly the expected snapshot and generated-code diff.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A scratch directory that is removed however the test ends.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Every file under `dir`, by its path relative to `root`, in sorted order.
fn tree(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
            .flatten()
            .map(|e| e.path())
            .collect();
        entries.sort();
        for p in entries {
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(root, root, &mut out);
    out
}

/// Copies the files `cargo xtask derive` reads and writes into `to`.
fn copy_inputs_and_outputs(from: &Path, to: &Path) {
    let mut rels: Vec<PathBuf> = tethys_model::MODELS.iter().map(PathBuf::from).collect();
    rels.push("docs/derivation.md".into());
    rels.push("generated/src/emitted.rs".into());
    for dir in ["generated/src/emitted", "tests/snapshots"] {
        for e in std::fs::read_dir(from.join(dir)).unwrap().flatten() {
            rels.push(Path::new(dir).join(e.file_name()));
        }
    }
    for rel in rels {
        let dst = to.join(&rel);
        std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
        std::fs::copy(from.join(&rel), &dst).unwrap_or_else(|e| panic!("{}: {e}", rel.display()));
    }
}

/// The indices of the lines that differ; an edit that adds or removes
/// lines would shift everything after it, so that is a failure in itself.
fn changed_lines(old: &str, new: &str) -> Vec<usize> {
    let (a, b): (Vec<_>, Vec<_>) = (old.lines().collect(), new.lines().collect());
    assert_eq!(a.len(), b.len(), "the edit changed the number of lines");
    (0..a.len()).filter(|&i| a[i] != b[i]).collect()
}

/// The emitted file cut into its top-level modules, by name.
fn modules(src: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut current = String::from("(preamble)");
    for line in src.lines() {
        if let Some(rest) = line.strip_prefix("pub mod ") {
            current = rest.trim_end_matches(" {").to_string();
        }
        let body: &mut String = out.entry(current.clone()).or_default();
        body.push_str(line);
        body.push('\n');
    }
    out
}

fn text(files: &BTreeMap<PathBuf, Vec<u8>>, rel: &str) -> String {
    String::from_utf8(files[Path::new(rel)].clone()).unwrap()
}

#[test]
fn a_potential_term_changes_exactly_its_equation_and_its_code() {
    let root = crate::root();
    let scratch = Scratch(std::env::temp_dir().join(format!(
        "tethys-model-edit-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    )));
    let _ = std::fs::remove_dir_all(&scratch.0);
    copy_inputs_and_outputs(&root, &scratch.0);
    let tmp = &scratch.0;

    // The copy starts up to date, so every difference below is the edit's.
    let (_, out) = xtask::render_all(tmp).unwrap();
    out.apply(tmp, xtask::write::Mode::Check)
        .unwrap_or_else(|e| panic!("{e:#}"));
    let before = tree(tmp);

    // A potential term −ε m/R² that depends on R alone, written on existing
    // lines so that no model line number, and hence no provenance comment,
    // moves.
    let model = tmp.join("model/models/tss.model");
    let src = std::fs::read_to_string(&model).unwrap();
    let edited = src
        .replacen(
            "parameters m ρ f h e μ₂\n",
            "parameters m ρ f h e μ₂ ε\n",
            1,
        )
        .replacen("(3 cos²θ cos²φ − 1))", "(3 cos²θ cos²φ − 1)) − ε m/R²", 1);
    assert_eq!(edited.len(), src.len() + " ε".len() + " − ε m/R²".len());
    std::fs::write(&model, &edited).unwrap();

    // Every proof still holds: the term changes E_R, which (1.8) does not use.
    let (_, out) = xtask::render_all(tmp).unwrap_or_else(|e| panic!("{e:#}"));
    out.apply(tmp, xtask::write::Mode::Write).unwrap();
    let after = tree(tmp);

    let changed: Vec<String> = before
        .keys()
        .chain(after.keys())
        .filter(|k| before.get(*k) != after.get(*k))
        .map(|k| k.display().to_string())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    assert_eq!(
        changed,
        [
            "docs/derivation.md",
            "generated/src/emitted/tss.rs",
            "model/models/tss.model",
            "tests/snapshots/tss__energies.snap",
            "tests/snapshots/tss__lagrange_equations.snap",
        ]
    );

    // In the snapshots, exactly the text and LaTeX lines of V and of E_R.
    for (file, name) in [
        ("tests/snapshots/tss__energies.snap", "V (1.4)"),
        ("tests/snapshots/tss__lagrange_equations.snap", "E_R (1.5)"),
    ] {
        let (old, new) = (text(&before, file), text(&after, file));
        let header = old.lines().position(|l| l.starts_with(name)).unwrap();
        assert_eq!(
            changed_lines(&old, &new),
            [header + 1, header + 2],
            "{file}"
        );
        let line = new.lines().nth(header + 1).unwrap();
        assert!(line.contains('ε'), "{file}: {line}");
    }

    // In the code, only the six-coordinate system, which is the only emitted
    // item built from E_R, and it gains the parameter.
    let (old, new) = (
        modules(&text(&before, "generated/src/emitted/tss.rs")),
        modules(&text(&after, "generated/src/emitted/tss.rs")),
    );
    assert_eq!(
        old.keys().collect::<Vec<_>>(),
        new.keys().collect::<Vec<_>>()
    );
    let differing: Vec<&String> = old.keys().filter(|k| old[*k] != new[*k]).collect();
    assert_eq!(differing, ["orbit_libration"]);
    assert!(!old["orbit_libration"].contains("parameter `ε`"));
    assert!(new["orbit_libration"].contains("parameter `ε`"));
}
