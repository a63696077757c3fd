//! Writing checked-in outputs, in the style of rust-analyzer's
//! `ensure_file_contents`: every file is rendered in memory first, only
//! changed files are written, each write is atomic, and `--check` writes
//! nothing and says how to fix what is stale.

use anyhow::{Context, Result, bail};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Whether to write or only to check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Write what changed.
    Write,
    /// Write nothing; fail if anything is stale.
    Check,
}

/// The files `derive` owns, with their contents.
#[derive(Debug, Default)]
pub struct Outputs {
    files: BTreeMap<PathBuf, String>,
    /// Directories whose other files are stale leftovers, with an optional
    /// extension filter.
    owned: Vec<(PathBuf, Option<String>)>,
    /// For tests: fail after staging this many files, as an interrupted run
    /// would.
    pub fail_after: Option<usize>,
}

/// What `apply` did.
#[derive(Debug, Default)]
pub struct Report {
    /// Files written.
    pub written: Vec<PathBuf>,
    /// Files removed.
    pub removed: Vec<PathBuf>,
    /// Files already up to date.
    pub unchanged: usize,
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} files up to date", self.unchanged)?;
        for p in &self.written {
            write!(f, "\n  wrote   {}", p.display())?;
        }
        for p in &self.removed {
            write!(f, "\n  removed {}", p.display())?;
        }
        Ok(())
    }
}

/// Holds `<root>/target/xtask-derive.lock` while a run writes, so two runs
/// in one tree cannot interleave their renames.
struct Lock(PathBuf);

impl Lock {
    fn take(root: &Path) -> Result<Lock> {
        let dir = root.join("target");
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join("xtask-derive.lock");
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    let _ = write!(f, "{}", std::process::id());
                    return Ok(Lock(path));
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let pid = std::fs::read_to_string(&path).unwrap_or_default();
                    let alive = pid
                        .trim()
                        .parse::<u32>()
                        .is_ok_and(|p| Path::new(&format!("/proc/{p}")).exists());
                    if alive {
                        bail!(
                            "another `cargo xtask derive` is running (pid {}); wait for it, or remove {} if it is not",
                            pid.trim(),
                            path.display()
                        );
                    }
                    // The holder died without cleaning up: take the lock over.
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => return Err(e).with_context(|| format!("creating {}", path.display())),
            }
        }
        bail!("cannot take the lock {}", path.display())
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

impl Outputs {
    /// Adds a file, relative to the root.
    pub fn add(&mut self, path: impl Into<PathBuf>, contents: String) {
        self.files.insert(path.into(), contents);
    }

    /// Declares that every file in `dir` is produced here, so that a file
    /// no longer produced is stale.
    pub fn own_dir(&mut self, dir: impl Into<PathBuf>) {
        self.owned.push((dir.into(), None));
    }

    /// Like [`Outputs::own_dir`], for files with extension `ext` only.
    pub fn own_dir_with_ext(&mut self, dir: impl Into<PathBuf>, ext: &str) {
        self.owned.push((dir.into(), Some(ext.to_owned())));
    }

    /// The rendered files.
    pub fn files(&self) -> &BTreeMap<PathBuf, String> {
        &self.files
    }

    fn leftovers(&self, root: &Path) -> Vec<PathBuf> {
        let mut out = BTreeSet::new();
        for (dir, ext) in &self.owned {
            let Ok(rd) = std::fs::read_dir(root.join(dir)) else {
                continue;
            };
            for entry in rd.flatten() {
                let p = entry.path();
                if !p.is_file() {
                    continue;
                }
                if let Some(ext) = ext
                    && p.extension().and_then(|e| e.to_str()) != Some(ext)
                {
                    continue;
                }
                let rel = dir.join(entry.file_name());
                if !self.files.contains_key(&rel) {
                    out.insert(rel);
                }
            }
        }
        out.into_iter().collect()
    }

    /// Writes (or checks) every file under `root`.
    pub fn apply(&self, root: &Path, mode: Mode) -> Result<Report> {
        let mut stale = Vec::new();
        let mut report = Report::default();
        for (rel, new) in &self.files {
            let old = std::fs::read_to_string(root.join(rel)).ok();
            if old.as_deref() == Some(new.as_str()) {
                report.unchanged += 1;
            } else {
                stale.push((rel.clone(), old, new));
            }
        }
        let leftovers = self.leftovers(root);
        if mode == Mode::Check {
            if stale.is_empty() && leftovers.is_empty() {
                return Ok(report);
            }
            let mut msg = String::new();
            for (rel, old, new) in &stale {
                let old = old.as_deref().unwrap_or("");
                let name = rel.display().to_string();
                let diff = similar::TextDiff::from_lines(old, new.as_str());
                msg.push_str(&format!(
                    "{}\n",
                    diff.unified_diff()
                        .context_radius(2)
                        .header(&format!("a/{name}"), &format!("b/{name}"))
                ));
            }
            for rel in &leftovers {
                msg.push_str(&format!(
                    "{} is no longer produced by any model\n",
                    rel.display()
                ));
            }
            let names: Vec<String> = stale
                .iter()
                .map(|s| s.0.display().to_string())
                .chain(leftovers.iter().map(|p| p.display().to_string()))
                .collect();
            bail!(
                "{msg}\nstale: {}\nrun `cargo xtask derive` and commit the result",
                names.join(", ")
            );
        }
        if stale.is_empty() && leftovers.is_empty() {
            return Ok(report);
        }
        let _lock = Lock::take(root)?;
        // Stage every file first; only when all are on disk are they renamed
        // into place, so an interrupted run leaves the old files whole.
        let mut staged: Vec<(PathBuf, PathBuf)> = Vec::new();
        let result = (|| -> Result<()> {
            for (i, (rel, _, new)) in stale.iter().enumerate() {
                if self.fail_after == Some(i) {
                    bail!("simulated interruption after {i} staged files");
                }
                let target = root.join(rel);
                let dir = target
                    .parent()
                    .map(Path::to_path_buf)
                    .unwrap_or_else(|| root.to_path_buf());
                std::fs::create_dir_all(&dir)
                    .with_context(|| format!("creating {}", dir.display()))?;
                let name = target
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let tmp = dir.join(format!(".{name}.xtask-tmp"));
                let mut f = std::fs::File::create(&tmp)
                    .with_context(|| format!("writing {}", tmp.display()))?;
                staged.push((tmp.clone(), target.clone()));
                f.write_all(new.as_bytes())
                    .with_context(|| format!("writing {}", tmp.display()))?;
                f.sync_all()
                    .with_context(|| format!("syncing {}", tmp.display()))?;
            }
            Ok(())
        })();
        if let Err(e) = result {
            for (tmp, _) in &staged {
                let _ = std::fs::remove_file(tmp);
            }
            return Err(e);
        }
        for (tmp, target) in staged {
            std::fs::rename(&tmp, &target)
                .with_context(|| format!("renaming {} to {}", tmp.display(), target.display()))?;
            report.written.push(
                target
                    .strip_prefix(root)
                    .map(Path::to_path_buf)
                    .unwrap_or(target),
            );
        }
        for rel in leftovers {
            std::fs::remove_file(root.join(&rel))
                .with_context(|| format!("removing {}", rel.display()))?;
            report.removed.push(rel);
        }
        Ok(report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree() -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "tethys-write-{}-{}",
            std::process::id(),
            rand_suffix()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn rand_suffix() -> u64 {
        use std::time::{SystemTime, UNIX_EPOCH};
        SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0)
    }

    #[test]
    fn interrupted_write_leaves_old_files_whole() {
        let root = tree();
        std::fs::write(root.join("a.txt"), "old a").unwrap();
        std::fs::write(root.join("b.txt"), "old b").unwrap();
        let mut out = Outputs::default();
        out.add("a.txt", "new a".into());
        out.add("b.txt", "new b".into());
        out.fail_after = Some(1);
        assert!(out.apply(&root, Mode::Write).is_err());
        assert_eq!(
            std::fs::read_to_string(root.join("a.txt")).unwrap(),
            "old a"
        );
        assert_eq!(
            std::fs::read_to_string(root.join("b.txt")).unwrap(),
            "old b"
        );
        let temps: Vec<_> = std::fs::read_dir(&root)
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().contains("xtask-tmp"))
            .collect();
        assert!(temps.is_empty(), "temporary files were left behind");
        out.fail_after = None;
        out.apply(&root, Mode::Write).unwrap();
        assert_eq!(
            std::fs::read_to_string(root.join("b.txt")).unwrap(),
            "new b"
        );
    }

    #[test]
    fn check_writes_nothing_and_names_the_fix() {
        let root = tree();
        std::fs::write(root.join("a.txt"), "one\n").unwrap();
        let mut out = Outputs::default();
        out.add("a.txt", "two\n".into());
        let err = out.apply(&root, Mode::Check).unwrap_err().to_string();
        assert!(err.contains("-one") && err.contains("+two"), "{err}");
        assert!(err.contains("run `cargo xtask derive` and commit"), "{err}");
        assert_eq!(
            std::fs::read_to_string(root.join("a.txt")).unwrap(),
            "one\n"
        );
    }

    #[test]
    fn unchanged_files_are_not_rewritten() {
        let root = tree();
        std::fs::write(root.join("a.txt"), "same").unwrap();
        let before = std::fs::metadata(root.join("a.txt"))
            .unwrap()
            .modified()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20));
        let mut out = Outputs::default();
        out.add("a.txt", "same".into());
        let r = out.apply(&root, Mode::Write).unwrap();
        assert!(r.written.is_empty());
        let after = std::fs::metadata(root.join("a.txt"))
            .unwrap()
            .modified()
            .unwrap();
        assert_eq!(before, after);
    }

    #[test]
    fn leftovers_are_stale() {
        let root = tree();
        std::fs::create_dir_all(root.join("gen")).unwrap();
        std::fs::write(root.join("gen/old.rs"), "x").unwrap();
        let mut out = Outputs::default();
        out.add("gen/new.rs", "y".into());
        out.own_dir("gen");
        assert!(out.apply(&root, Mode::Check).is_err());
        out.apply(&root, Mode::Write).unwrap();
        assert!(!root.join("gen/old.rs").exists());
    }

    #[test]
    fn a_live_lock_refuses_a_second_run() {
        let root = tree();
        let _held = Lock::take(&root).unwrap();
        let err = Lock::take(&root)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            err.contains("another `cargo xtask derive` is running"),
            "{err}"
        );
    }
}
