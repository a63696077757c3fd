//! A model edit run end to end in a temporary copy of the tree: the change
//! shows up as exactly the expected snapshot and generated-code diff, and an
//! interrupted `derive` of it leaves the tree as it was.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A scratch directory that is removed however the test ends.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Every file under `dir`, by its path relative to `root`, in sorted order,
/// except `target/`, where `derive` keeps its lock file as builds keep
/// their artefacts.
fn tree(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        if dir == root.join("target") {
            return;
        }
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
    let models = tethys_model::model_paths(from).unwrap_or_else(|e| panic!("{e}"));
    let mut rels: Vec<PathBuf> = models.iter().map(PathBuf::from).collect();
    rels.push("docs/derivation.md".into());
    rels.push("generated/src/emitted.rs".into());
    rels.push("generated/src/registry.rs".into());
    rels.push("generated/src/cases.rs".into());
    rels.push("generated/OPS.md".into());
    for dir in ["generated/src/emitted", "tests/snapshots", "model/cases"] {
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

/// The lines that differ, as `(start, old end, new end)`: everything
/// before `start` and after the ends is the same in both.
fn changed_region(old: &str, new: &str) -> (usize, usize, usize) {
    let (a, b): (Vec<_>, Vec<_>) = (old.lines().collect(), new.lines().collect());
    let start = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let tail = a[start..]
        .iter()
        .rev()
        .zip(b[start..].iter().rev())
        .take_while(|(x, y)| x == y)
        .count();
    (start, a.len() - tail, b.len() - tail)
}

/// The lines of the snapshot entry that starts with `name`: its header
/// and the indented lines under it, as a half-open range.
fn entry(text: &str, name: &str) -> (usize, usize) {
    let lines: Vec<&str> = text.lines().collect();
    let lo = lines.iter().position(|l| l.starts_with(name)).unwrap();
    let len = lines[lo + 1..]
        .iter()
        .take_while(|l| l.starts_with(' '))
        .count();
    (lo, lo + 1 + len)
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

/// A temporary copy of the tree in which `tss.model` has gained a potential
/// term −ε m/R², with the tree as it was before and what `derive` would
/// write for the edited model.
fn edited_copy(tag: &str) -> (Scratch, BTreeMap<PathBuf, Vec<u8>>, xtask::write::Outputs) {
    let root = crate::root();
    let scratch = Scratch(
        std::env::temp_dir().join(format!("tethys-model-edit-{tag}-{}", std::process::id())),
    );
    let _ = std::fs::remove_dir_all(&scratch.0);
    copy_inputs_and_outputs(&root, &scratch.0);
    let tmp = &scratch.0;

    // The copy starts up to date, so every difference below is the edit's.
    let (_, out) = xtask::render_all(tmp).unwrap();
    out.apply(tmp, xtask::write::Mode::Check)
        .unwrap_or_else(|e| panic!("{e:#}"));

    // The term depends on R alone and is written on existing lines, so that
    // no model line number, and hence no provenance comment, moves.
    let model = tmp.join("model/models/tss.model");
    let src = std::fs::read_to_string(&model).unwrap();
    let edited = src
        .replacen("μ₂ = 0.17 [1]\n", "μ₂ = 0.17 [1], ε [m⁴/s²]\n", 1)
        .replacen("(3 cos²θ cos²φ − 1))", "(3 cos²θ cos²φ − 1)) − ε m/R²", 1);
    assert_eq!(
        edited.len(),
        src.len() + ", ε [m⁴/s²]".len() + " − ε m/R²".len()
    );
    std::fs::write(&model, &edited).unwrap();
    let before = tree(tmp);

    // Every proof still holds: the term changes E_R, which (1.8) does not use.
    let (_, out) = xtask::render_all(tmp).unwrap_or_else(|e| panic!("{e:#}"));
    (scratch, before, out)
}

#[test]
fn an_interrupted_derive_leaves_every_file_wholly_old() {
    let (scratch, before, mut out) = edited_copy("interrupted");
    let tmp = &scratch.0;
    // The edit makes six files stale; an interruption before any of them
    // is staged, or between any two, must leave the whole tree as it was,
    // with no temporary file behind.
    for k in 0..6 {
        out.fail_after = Some(k);
        let e = out.apply(tmp, xtask::write::Mode::Write).unwrap_err();
        assert!(format!("{e:#}").contains("simulated interruption"), "{e:#}");
        assert!(
            tree(tmp) == before,
            "interrupted after {k} files, the tree changed"
        );
    }
    out.fail_after = None;
    out.apply(tmp, xtask::write::Mode::Write).unwrap();
    let after = tree(tmp);
    assert_eq!(
        before.keys().filter(|k| before[*k] != after[*k]).count(),
        6,
        "the uninterrupted run writes the six files"
    );
    assert_eq!(before.len(), after.len());
}

#[test]
fn a_potential_term_changes_exactly_its_equation_and_its_code() {
    let (scratch, original, out) = edited_copy("diff");
    let tmp = &scratch.0;
    out.apply(tmp, xtask::write::Mode::Write).unwrap();
    let after = tree(tmp);
    // The model edit itself is the one change not written by `derive`.
    let mut before = original;
    let model = PathBuf::from("model/models/tss.model");
    let unedited = std::fs::read(crate::root().join(&model)).unwrap();
    before.insert(model, unedited);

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
            "generated/OPS.md",
            "generated/src/emitted/tss.rs",
            "generated/src/registry.rs",
            "model/models/tss.model",
            "tests/snapshots/tss__energies.snap",
            "tests/snapshots/tss__lagrange_equations.snap",
        ]
    );

    // In the snapshots, only lines inside the entries of V and of E_R
    // change, and the new text mentions ε.
    for (file, name) in [
        ("tests/snapshots/tss__energies.snap", "V (1.4)"),
        ("tests/snapshots/tss__lagrange_equations.snap", "E_R (1.5)"),
    ] {
        let (old, new) = (text(&before, file), text(&after, file));
        let (start, old_end, new_end) = changed_region(&old, &new);
        let (lo, hi) = entry(&old, name);
        assert!(
            lo < start && old_end <= hi,
            "{file}: lines {start}..{old_end} changed, outside the entry {name} at {lo}..{hi}"
        );
        let (lo, hi) = entry(&new, name);
        assert!(lo < start && new_end <= hi, "{file}");
        let changed: Vec<&str> = new.lines().skip(start).take(new_end - start).collect();
        assert!(
            changed.iter().any(|l| l.contains('ε')),
            "{file}: {changed:?}"
        );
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

    // In the registry, the same system gains the parameter, and only it.
    let (old, new) = (
        text(&before, "generated/src/registry.rs"),
        text(&after, "generated/src/registry.rs"),
    );
    let added: Vec<&str> = new.lines().filter(|l| !old.contains(l)).collect();
    assert!(
        added.iter().any(|l| l.contains("Var::new(\"ε\"")),
        "{added:?}"
    );
    assert!(added.iter().all(|l| !l.contains("system:")), "{added:?}");
}

/// A temporary copy of the tree, up to date, for edits of its own.
fn fresh_copy(tag: &str) -> Scratch {
    let scratch = Scratch(
        std::env::temp_dir().join(format!("tethys-model-edit-{tag}-{}", std::process::id())),
    );
    let _ = std::fs::remove_dir_all(&scratch.0);
    copy_inputs_and_outputs(&crate::root(), &scratch.0);
    scratch
}

#[test]
fn two_models_of_one_name_are_a_located_error_and_write_nothing() {
    let scratch = fresh_copy("same-name");
    let tmp = &scratch.0;
    let j2 = tmp.join("model/models/tss_j2.model");
    let src = std::fs::read_to_string(&j2).unwrap();
    std::fs::write(&j2, src.replacen("model tss_j2\n", "model tss\n", 1)).unwrap();
    let before = tree(tmp);
    let e = xtask::render_all(tmp).map(|_| ()).unwrap_err();
    assert_eq!(
        e.to_string(),
        "model/models/tss_j2.model:18:7: found the model name `tss`, which model/models/tss.model:10:7 uses already, expected a name of its own, since it names the emitted module and the output files"
    );
    assert!(tree(tmp) == before);
}
