//! `cargo xtask derive` killed with SIGKILL at random moments, in a temporary copy of
//! the tree with a model edit that makes six files stale: whenever it dies, every
//! output is wholly old or wholly new, and the next run succeeds, writes the rest and
//! leaves no temporary file. Its reader going away (`cargo xtask derive | head -1`)
//! is no failure either.
//!
//! `TETHYS_KILL_TRIALS` sets the number of trials (default 6, about 15 s here).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// A scratch directory that is removed however the test ends.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The files `derive` reads and writes, by path relative to the root.
fn inputs_and_outputs(root: &Path) -> Vec<PathBuf> {
    let mut rels: Vec<PathBuf> = tethys_model::model_paths(root)
        .unwrap()
        .iter()
        .map(PathBuf::from)
        .collect();
    rels.push("docs/derivation.md".into());
    rels.push("generated/src/emitted.rs".into());
    rels.push("generated/src/registry.rs".into());
    rels.push("generated/src/cases.rs".into());
    rels.push("generated/OPS.md".into());
    for dir in ["generated/src/emitted", "tests/snapshots", "model/cases"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap().flatten() {
            rels.push(Path::new(dir).join(e.file_name()));
        }
    }
    rels
}

/// Every file under the output directories (temporary files included), with contents.
fn outputs(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    for dir in [
        "docs",
        "generated",
        "generated/src",
        "generated/src/emitted",
        "tests/snapshots",
    ] {
        for e in std::fs::read_dir(root.join(dir)).unwrap().flatten() {
            if e.path().is_file() {
                let rel = Path::new(dir).join(e.file_name());
                out.insert(rel, std::fs::read(e.path()).unwrap());
            }
        }
    }
    out
}

/// Runs the xtask binary's `derive` in `root`.
fn derive(root: &Path) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["derive", "--root"])
        .arg(root)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the xtask binary runs")
}

/// A reproducible stream of numbers in [0, 1).
struct SplitMix(u64);

impl SplitMix {
    fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn a_derive_killed_at_any_moment_is_repaired_by_the_next_run() {
    let source = xtask::workspace_root();
    let scratch = Scratch(std::env::temp_dir().join(format!("tethys-kill-{}", std::process::id())));
    let root = scratch.0.join("tree");
    for rel in inputs_and_outputs(&source) {
        let dst = root.join(&rel);
        std::fs::create_dir_all(dst.parent().unwrap()).unwrap();
        std::fs::copy(source.join(&rel), &dst).unwrap();
    }
    // A potential term on R: it changes six files, the registry among them (the
    // system gains the parameter ε), and keeps every proof.
    let model = root.join("model/models/tss.model");
    let src = std::fs::read_to_string(&model).unwrap();
    let (decl, term) = ("μ₂ = 0.17 [1]\n", "(3 cos²θ cos²φ − 1))");
    assert!(src.matches(decl).count() == 1 && src.matches(term).count() == 1);
    let edited = src
        .replacen(decl, "μ₂ = 0.17 [1], ε [m⁴/s²]\n", 1)
        .replacen(term, "(3 cos²θ cos²φ − 1)) − ε m/R²", 1);
    std::fs::write(&model, edited).unwrap();
    let old = outputs(&root);
    let (_, rendered) = xtask::render_all(&root).unwrap_or_else(|e| panic!("{e:#}"));
    let mut new = old.clone();
    for (rel, contents) in rendered.files() {
        new.insert(rel.clone(), contents.clone().into_bytes());
    }
    let stale = new.iter().filter(|(k, v)| old.get(*k) != Some(*v)).count();
    assert_eq!(stale, 6, "the edit makes six files stale");

    // How long one whole run takes here, to spread the kills over it.
    let t = Instant::now();
    let done = derive(&root).wait_with_output().unwrap();
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let whole = t.elapsed();
    let got = outputs(&root);
    let differ: Vec<_> = new.keys().filter(|k| got.get(*k) != new.get(*k)).collect();
    assert!(
        differ.is_empty(),
        "the run left {differ:?} unlike the rendering"
    );

    let trials: usize = std::env::var("TETHYS_KILL_TRIALS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(6);
    let mut rng = SplitMix(0x06b1_11ed);
    let (mut killed, mut torn, mut staged) = (0, 0, 0);
    for trial in 0..trials {
        for (rel, contents) in &old {
            std::fs::write(root.join(rel), contents).unwrap();
        }
        // Half the kills fall anywhere in a run, half in its last fifth, where it writes.
        let u = rng.next_f64();
        let at = if trial % 2 == 0 {
            1.1 * u
        } else {
            0.8 + 0.3 * u
        };
        let mut child = derive(&root);
        std::thread::sleep(whole.mul_f64(at));
        let running = child.try_wait().unwrap().is_none();
        let _ = child.kill();
        let _ = child.wait();
        killed += usize::from(running);
        let now = outputs(&root);
        for (rel, contents) in &now {
            let name = rel.file_name().unwrap().to_string_lossy();
            if name.ends_with(".xtask-tmp") {
                staged += 1;
                continue;
            }
            assert!(
                old.get(rel) == Some(contents) || new.get(rel) == Some(contents),
                "trial {trial}: {} is neither wholly old nor wholly new",
                rel.display()
            );
        }
        let fresh = new
            .keys()
            .filter(|k| now.get(*k) == new.get(*k) && old.get(*k) != new.get(*k))
            .count();
        torn += usize::from(fresh > 0 && fresh < stale);
        let repair = derive(&root).wait_with_output().unwrap();
        assert!(
            repair.status.success(),
            "trial {trial}: the run after the kill failed: {}",
            String::from_utf8_lossy(&repair.stderr)
        );
        assert!(
            outputs(&root) == new,
            "trial {trial}: the tree is not what derive renders"
        );
    }
    eprintln!(
        "{trials} kill -9 trials over {whole:?} runs: {killed} killed while running, {torn} between two renames, {staged} temporary files left; every next run repaired the tree"
    );
}

/// `cargo xtask derive --check` whose standard output is closed before it
/// prints: a closed pipe is not a panic, and the check still runs to its end.
#[test]
fn a_closed_pipe_is_not_a_panic() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["derive", "--check", "--root"])
        .arg(xtask::workspace_root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The derivations take milliseconds before the first line, so the pipe
    // is closed before anything is written to it.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{}: {stderr}", out.status);
}
