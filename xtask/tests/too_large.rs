//! A model step too large to compute, `simplify((r + ℓ₀ + φ + g)⁶⁰)` (39,711
//! terms expanded), run by `cargo xtask derive --root` in a temporary copy of the
//! tree: the run stops at the work budget with a located "too large" error, exits
//! non-zero and leaves every output as it was, with no temporary file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A scratch directory that is removed however the test ends.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Every file under `dir`, recursively, with its contents, by path relative to `root`.
fn files(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
    for e in std::fs::read_dir(root.join(dir)).unwrap().flatten() {
        let rel = dir.join(e.file_name());
        if e.path().is_dir() {
            files(root, &rel, out);
        } else {
            out.insert(rel, std::fs::read(e.path()).unwrap());
        }
    }
}

/// The whole scratch tree, inputs and outputs.
fn tree(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    files(root, Path::new(""), &mut out);
    out
}

#[test]
fn a_step_too_large_to_simplify_is_a_located_error_and_writes_nothing() {
    let source = xtask::workspace_root();
    let scratch =
        Scratch(std::env::temp_dir().join(format!("tethys-large-{}", std::process::id())));
    let root = scratch.0.join("tree");
    for dir in ["model/models", "docs", "generated", "tests/snapshots"] {
        let mut found = BTreeMap::new();
        files(&source, Path::new(dir), &mut found);
        for rel in found.keys() {
            let dst = root.join(rel);
            std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
            std::fs::copy(source.join(rel), &dst).unwrap();
        }
    }
    let model = root.join("model/models/spring_pendulum.model");
    let src = std::fs::read_to_string(&model).unwrap();
    let anchor = "let H = T + V\n";
    assert_eq!(src.matches(anchor).count(), 1);
    let edited = src.replacen(
        anchor,
        "let H = T + V\nstep P = simplify((r + ℓ₀ + φ + g)^60)\n",
        1,
    );
    let line = edited[..edited.find("step P").unwrap()].lines().count() + 1;
    std::fs::write(&model, edited).unwrap();
    let before = tree(&root);

    let out = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["derive", "--root"])
        .arg(&root)
        .output()
        .expect("the xtask binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "derive succeeded: {stderr}");
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let at = format!("model/models/spring_pendulum.model:{line}:10:");
    assert!(stderr.contains(&at), "no `{at}` in: {stderr}");
    assert!(stderr.contains("too large to simplify"), "{stderr}");
    assert!(stderr.contains("1000000 units of work"), "{stderr}");
    let after = tree(&root);
    let changed: Vec<_> = after
        .keys()
        .chain(before.keys())
        .filter(|k| before.get(*k) != after.get(*k))
        .collect();
    assert!(changed.is_empty(), "the failed run changed {changed:?}");
}
