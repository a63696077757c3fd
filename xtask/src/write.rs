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
    /// For tests: stop after this many renames and leave the rest staged,
    /// as a run killed between two renames would.
    pub kill_after_renames: Option<usize>,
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

/// The suffix of the temporary sibling each changed file is staged in.
const TEMP_SUFFIX: &str = ".xtask-tmp";

/// Whether `name` is one of our temporary files: `.NAME.xtask-tmp`.
fn is_temp(name: &str) -> bool {
    name.starts_with('.') && name.ends_with(TEMP_SUFFIX)
}

/// An OS lock (`flock`) on `<root>/target/xtask-derive.lock`, held while a
/// run writes, so that two runs in one tree cannot interleave their
/// renames. The kernel releases it when the process exits, however it
/// exits, so a killed run never leaves a stale lock behind, and no pid that
/// a later process may reuse is involved.
#[derive(Debug)]
struct Lock(#[allow(dead_code)] std::fs::File);

impl Lock {
    fn take(root: &Path) -> Result<Lock> {
        let dir = root.join("target");
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        let path = dir.join("xtask-derive.lock");
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .with_context(|| format!("opening the lock file {}", path.display()))?;
        match file.try_lock() {
            Ok(()) => Ok(Lock(file)),
            Err(std::fs::TryLockError::WouldBlock) => bail!(
                "another `cargo xtask derive` is writing in this tree (it holds the lock on {}); wait for it to finish",
                path.display()
            ),
            Err(std::fs::TryLockError::Error(e)) => {
                Err(e).with_context(|| format!("locking {}", path.display()))
            }
        }
    }
}

/// Checks that `rel` is a plain relative path, every component a name:
/// no root, no `..`, no `.`, so that `root.join(rel)` lies under `root`.
fn plain_relative(rel: &Path) -> Result<()> {
    let plain = rel.components().count() > 0
        && rel
            .components()
            .all(|c| matches!(c, std::path::Component::Normal(_)));
    if !plain {
        bail!(
            "the output path {} is not a plain relative path, expected one under the workspace root",
            rel.display()
        );
    }
    Ok(())
}

/// Checks that the file name `name` names a file in its directory, and
/// nothing else: one component, not hidden (where the temporary files
/// live), and short enough for every file system.
fn plain_file_name(name: &str) -> Result<()> {
    let one = Path::new(name).components().count() == 1
        && !name.contains(['/', '\\'])
        && matches!(
            Path::new(name).components().next(),
            Some(std::path::Component::Normal(_))
        );
    if !one || name.starts_with('.') {
        bail!(
            "the output file name `{name}` is not a plain file name, expected one without `/`, `..` or a leading `.`"
        );
    }
    if name.len() > 255 {
        bail!(
            "the output file name `{}…` is {} bytes long, expected at most 255",
            name.chars().take(40).collect::<String>(),
            name.len()
        );
    }
    Ok(())
}

/// Checks that `root.join(rel)` resolves, through any symbolic link on the
/// way, to a place under `root`, before anything is written there.
fn resolves_inside(root: &Path, rel: &Path) -> Result<()> {
    let root = root
        .canonicalize()
        .with_context(|| format!("resolving the workspace root {}", root.display()))?;
    let mut existing = root.join(rel);
    while !existing.exists() {
        if !existing.pop() {
            break;
        }
    }
    let real = existing
        .canonicalize()
        .with_context(|| format!("resolving {}", existing.display()))?;
    if !real.starts_with(&root) {
        bail!(
            "the output {} would be written to {}, outside the workspace root {}",
            rel.display(),
            real.display(),
            root.display()
        );
    }
    Ok(())
}

impl Outputs {
    /// Adds a file at `path`, relative to the root; the path must be plain
    /// (no `..`, no root) and not already taken by another output.
    pub fn add(&mut self, path: impl Into<PathBuf>, contents: String) -> Result<()> {
        let path = path.into();
        plain_relative(&path)?;
        if let Some(name) = path.file_name().and_then(|n| n.to_str()) {
            plain_file_name(name)?;
        }
        if self.files.contains_key(&path) {
            bail!(
                "two outputs would be written to {}, expected each file from one source",
                path.display()
            );
        }
        self.files.insert(path, contents);
        Ok(())
    }

    /// Adds the file `name` in `dir`: `name` must be one plain file name, so
    /// that the file lies directly in `dir`.
    pub fn add_in(&mut self, dir: &str, name: &str, contents: String) -> Result<()> {
        plain_file_name(name)?;
        self.add(Path::new(dir).join(name), contents)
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

    /// Every directory an output or a staged temporary file may be in.
    fn dirs(&self) -> BTreeSet<PathBuf> {
        let mut dirs: BTreeSet<PathBuf> = self
            .files
            .keys()
            .map(|rel| rel.parent().map(Path::to_path_buf).unwrap_or_default())
            .collect();
        dirs.extend(self.owned.iter().map(|(d, _)| d.clone()));
        dirs
    }

    /// Temporary files that an interrupted run left in the output
    /// directories.
    fn temps(&self, root: &Path) -> Vec<PathBuf> {
        let mut out = BTreeSet::new();
        for dir in self.dirs() {
            let Ok(rd) = std::fs::read_dir(root.join(&dir)) else {
                continue;
            };
            for entry in rd.flatten() {
                if is_temp(&entry.file_name().to_string_lossy()) {
                    out.insert(dir.join(entry.file_name()));
                }
            }
        }
        out.into_iter().collect()
    }

    fn leftovers(&self, root: &Path) -> Vec<PathBuf> {
        let mut out = BTreeSet::new();
        for (dir, ext) in &self.owned {
            let Ok(rd) = std::fs::read_dir(root.join(dir)) else {
                continue;
            };
            for entry in rd.flatten() {
                let p = entry.path();
                if !p.is_file() || is_temp(&entry.file_name().to_string_lossy()) {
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

    /// The files whose contents on disk differ from what is rendered.
    fn stale<'a>(&'a self, root: &Path, report: &mut Report) -> Vec<Stale<'a>> {
        let mut stale = Vec::new();
        for (rel, new) in &self.files {
            let old = std::fs::read_to_string(root.join(rel)).ok();
            if old.as_deref() == Some(new.as_str()) {
                report.unchanged += 1;
            } else {
                stale.push((rel.clone(), old, new.as_str()));
            }
        }
        stale
    }

    /// Writes (or checks) every file under `root`.
    pub fn apply(&self, root: &Path, mode: Mode) -> Result<Report> {
        for rel in self.files.keys().chain(self.owned.iter().map(|(d, _)| d)) {
            plain_relative(rel)?;
            resolves_inside(root, rel)?;
        }
        match mode {
            Mode::Check => self.check(root),
            Mode::Write => {
                // Under the lock from here on: the comparison with the disk
                // and the writes see one tree that no other run changes.
                let _lock = Lock::take(root)?;
                let mut report = Report::default();
                for rel in self.temps(root) {
                    std::fs::remove_file(root.join(&rel))
                        .with_context(|| format!("removing the leftover {}", rel.display()))?;
                    report.removed.push(rel);
                }
                let stale = self.stale(root, &mut report);
                self.write(root, stale, report)
            }
        }
    }

    /// `--check`: the diff of every stale file, leftover and temporary file.
    fn check(&self, root: &Path) -> Result<Report> {
        let mut report = Report::default();
        let stale = self.stale(root, &mut report);
        let leftovers = self.leftovers(root);
        let temps = self.temps(root);
        if stale.is_empty() && leftovers.is_empty() && temps.is_empty() {
            return Ok(report);
        }
        let mut msg = String::new();
        for (rel, old, new) in &stale {
            let old = old.as_deref().unwrap_or("");
            let name = rel.display().to_string();
            let diff = similar::TextDiff::from_lines(old, *new);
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
        for rel in &temps {
            msg.push_str(&format!(
                "{} is a temporary file left by an interrupted derive\n",
                rel.display()
            ));
        }
        let names: Vec<String> = stale
            .iter()
            .map(|s| &s.0)
            .chain(&leftovers)
            .chain(&temps)
            .map(|p| p.display().to_string())
            .collect();
        bail!(
            "{msg}\nstale: {}\nrun `cargo xtask derive` and commit the result",
            names.join(", ")
        );
    }

    /// Stages every stale file, renames them all into place, then removes
    /// the leftovers.
    fn write(&self, root: &Path, stale: Vec<Stale<'_>>, mut report: Report) -> Result<Report> {
        let leftovers = self.leftovers(root);
        // Stage every file first; only when all are on disk are they renamed
        // into place, so an interrupted run leaves the old files whole.
        let mut staged: Vec<(PathBuf, PathBuf)> = Vec::new();
        let result = self.stage(root, &stale, &mut staged);
        if let Err(e) = result {
            for (tmp, _) in &staged {
                let _ = std::fs::remove_file(tmp);
            }
            return Err(e);
        }
        for (i, (tmp, target)) in staged.iter().enumerate() {
            if self.kill_after_renames == Some(i) {
                // As a kill would: the rest stay staged for the next run to sweep.
                bail!("simulated kill after {i} renames");
            }
            if let Err(e) = std::fs::rename(tmp, target) {
                for (rest, _) in &staged[i..] {
                    let _ = std::fs::remove_file(rest);
                }
                let done: Vec<String> = report
                    .written
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect();
                return Err(e).with_context(|| {
                    format!(
                        "renaming {} to {}; already replaced: {}; every file is whole, old or new: run `cargo xtask derive` again to write the rest",
                        tmp.display(),
                        target.display(),
                        if done.is_empty() { "none".to_owned() } else { done.join(", ") }
                    )
                });
            }
            report.written.push(
                target
                    .strip_prefix(root)
                    .map(Path::to_path_buf)
                    .unwrap_or_else(|_| target.clone()),
            );
        }
        for rel in leftovers {
            match std::fs::remove_file(root.join(&rel)) {
                Ok(()) => report.removed.push(rel),
                // Gone already is what was wanted.
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => return Err(e).with_context(|| format!("removing {}", rel.display())),
            }
        }
        Ok(report)
    }

    fn stage(
        &self,
        root: &Path,
        stale: &[Stale<'_>],
        staged: &mut Vec<(PathBuf, PathBuf)>,
    ) -> Result<()> {
        for (i, (rel, _, new)) in stale.iter().enumerate() {
            if self.fail_after == Some(i) {
                bail!("simulated interruption after {i} staged files");
            }
            let target = root.join(rel);
            let dir = target
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| root.to_path_buf());
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
            let name = target
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let tmp = dir.join(format!(".{name}{TEMP_SUFFIX}"));
            let mut f = std::fs::File::create(&tmp)
                .with_context(|| format!("writing {}", tmp.display()))?;
            staged.push((tmp.clone(), target.clone()));
            f.write_all(new.as_bytes())
                .with_context(|| format!("writing {}", tmp.display()))?;
            f.sync_all()
                .with_context(|| format!("syncing {}", tmp.display()))?;
        }
        Ok(())
    }
}

/// A stale output: its path, what is on disk (if anything) and what is new.
type Stale<'a> = (PathBuf, Option<String>, &'a str);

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
        out.add("a.txt", "new a".into()).unwrap();
        out.add("b.txt", "new b".into()).unwrap();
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
        out.add("a.txt", "two\n".into()).unwrap();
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
        out.add("a.txt", "same".into()).unwrap();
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
        out.add("gen/new.rs", "y".into()).unwrap();
        out.own_dir("gen");
        assert!(out.apply(&root, Mode::Check).is_err());
        out.apply(&root, Mode::Write).unwrap();
        assert!(!root.join("gen/old.rs").exists());
    }

    #[test]
    fn a_live_lock_refuses_a_second_run() {
        let root = tree();
        let held = Lock::take(&root).unwrap();
        let err = Lock::take(&root)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(
            err.contains("another `cargo xtask derive` is writing in this tree"),
            "{err}"
        );
        // The lock goes with its holder, whatever the lock file says.
        drop(held);
        assert!(root.join("target/xtask-derive.lock").exists());
        Lock::take(&root).unwrap();
    }

    #[test]
    fn a_lock_file_of_a_dead_or_unrelated_process_does_not_block() {
        let root = tree();
        std::fs::create_dir_all(root.join("target")).unwrap();
        // The old pid lock: a pid that is alive (this process) no longer matters.
        std::fs::write(
            root.join("target/xtask-derive.lock"),
            std::process::id().to_string(),
        )
        .unwrap();
        let mut out = Outputs::default();
        out.add("a.txt", "a".into()).unwrap();
        out.apply(&root, Mode::Write).unwrap();
        assert_eq!(std::fs::read_to_string(root.join("a.txt")).unwrap(), "a");
    }

    #[test]
    fn paths_outside_their_directory_are_refused() {
        let mut out = Outputs::default();
        for bad in ["../escape.rs", "/etc/escape", "a/../../b", "./a", ""] {
            let e = out.add(bad, String::new()).unwrap_err().to_string();
            assert!(e.contains("not a plain relative path"), "{bad}: {e}");
        }
        for bad in ["a/b.snap", "../b.snap", "..", ".hidden.snap", "a\\b.snap"] {
            let e = out
                .add_in("snaps", bad, String::new())
                .unwrap_err()
                .to_string();
            assert!(e.contains("not a plain file name"), "{bad}: {e}");
        }
        let long = "x".repeat(256);
        let e = out
            .add_in("snaps", &long, String::new())
            .unwrap_err()
            .to_string();
        assert!(e.contains("256 bytes long, expected at most 255"), "{e}");
        out.add_in("snaps", "a.snap", "one".into()).unwrap();
        let e = out
            .add("snaps/a.snap", "two".into())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("two outputs would be written to snaps/a.snap"),
            "{e}"
        );
    }

    #[test]
    fn a_directory_linked_outside_the_root_is_refused_before_writing() {
        let root = tree();
        let outside = tree();
        std::os::unix::fs::symlink(&outside, root.join("gen")).unwrap();
        let mut out = Outputs::default();
        out.add("gen/a.rs", "x".into()).unwrap();
        let e = out.apply(&root, Mode::Write).unwrap_err().to_string();
        assert!(e.contains("outside the workspace root"), "{e}");
        assert_eq!(std::fs::read_dir(&outside).unwrap().count(), 0);
    }

    /// The names of the temporary files under `dir`.
    fn temps_in(dir: &Path) -> Vec<String> {
        std::fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| is_temp(n))
            .collect()
    }

    #[test]
    fn a_leftover_temporary_file_is_swept_even_when_nothing_is_stale() {
        let root = tree();
        std::fs::create_dir_all(root.join("gen")).unwrap();
        std::fs::write(root.join("gen/a.rs"), "a").unwrap();
        // Left by a run killed after staging, for a model since reverted.
        std::fs::write(root.join("gen/.a.rs.xtask-tmp"), "half").unwrap();
        std::fs::write(root.join(".top.md.xtask-tmp"), "half").unwrap();
        let mut out = Outputs::default();
        out.add("gen/a.rs", "a".into()).unwrap();
        out.add("top.md", "t".into()).unwrap();
        out.own_dir("gen");
        let e = format!("{:#}", out.apply(&root, Mode::Check).unwrap_err());
        assert!(
            e.contains("gen/.a.rs.xtask-tmp is a temporary file left by an interrupted derive"),
            "{e}"
        );
        let r = out.apply(&root, Mode::Write).unwrap();
        assert_eq!(r.removed.len(), 2, "{r}");
        assert!(temps_in(&root).is_empty() && temps_in(&root.join("gen")).is_empty());
        out.apply(&root, Mode::Check).unwrap();
    }

    #[test]
    fn a_kill_between_two_renames_is_repaired_by_the_next_run() {
        let root = tree();
        for f in ["a.txt", "b.txt", "c.txt"] {
            std::fs::write(root.join(f), "old").unwrap();
        }
        let mut out = Outputs::default();
        for f in ["a.txt", "b.txt", "c.txt"] {
            out.add(f, format!("new {f}")).unwrap();
        }
        out.kill_after_renames = Some(1);
        assert!(out.apply(&root, Mode::Write).is_err());
        // Each file is whole, old or new, and the rest are still staged.
        let contents: Vec<String> = ["a.txt", "b.txt", "c.txt"]
            .iter()
            .map(|f| std::fs::read_to_string(root.join(f)).unwrap())
            .collect();
        assert_eq!(contents, ["new a.txt", "old", "old"]);
        assert_eq!(temps_in(&root).len(), 2);
        out.kill_after_renames = None;
        let r = out.apply(&root, Mode::Write).unwrap();
        assert_eq!(r.written.len(), 2, "{r}");
        assert!(temps_in(&root).is_empty());
        out.apply(&root, Mode::Check).unwrap();
    }
}
