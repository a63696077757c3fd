//! Writing (or checking) every generated file at once, in the style of
//! rust-analyzer's `ensure_file_contents`.
//!
//! All outputs are rendered into an [`Outputs`] first; nothing touches the
//! disk until [`Outputs::apply`]. In [`Mode::Write`] only files whose contents
//! changed are rewritten, each atomically (temporary file, fsync, rename), and
//! every temporary is written before any is renamed, so a failure part-way
//! leaves every target as it was. In [`Mode::Check`] nothing is written; each
//! stale file is shown as a unified diff and the run fails.

use anyhow::{Context, Result, anyhow, bail};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Component, Path, PathBuf};
use std::time::{Duration, SystemTime};

/// What [`Outputs::apply`] does with the rendered files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Bring the files on disk up to date.
    Write,
    /// Write nothing; fail with a diff if any file on disk is stale.
    Check,
}

/// A directory whose files are all generated: any file in it (matching the
/// extension, if one is given) that the run does not produce is stale.
#[derive(Clone, Debug)]
struct OwnedDir {
    dir: PathBuf,
    ext: Option<String>,
}

/// Every file a run produces, keyed by its path relative to the root.
#[derive(Debug, Default)]
pub struct Outputs {
    files: BTreeMap<PathBuf, String>,
    owned_dirs: Vec<OwnedDir>,
    /// Problems found while collecting (a path added twice, an absolute
    /// path), reported by [`Outputs::apply`] so that adding stays infallible.
    errors: Vec<String>,
    /// A test hook: fail with an injected error after writing this many
    /// temporary files, as if the disk filled up or the process was killed.
    pub fail_after: Option<usize>,
}

/// What [`Outputs::apply`] did (or, in check mode, found up to date).
#[derive(Debug, Default)]
pub struct Report {
    /// The mode the report is for.
    pub mode: Option<Mode>,
    /// Files written because they were missing or stale.
    pub written: Vec<PathBuf>,
    /// Files already up to date, left untouched.
    pub unchanged: Vec<PathBuf>,
    /// Stale files removed from owned directories.
    pub removed: Vec<PathBuf>,
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.mode {
            Some(Mode::Check) => write!(
                f,
                "check: all {} generated files are up to date",
                self.unchanged.len()
            ),
            _ => {
                write!(
                    f,
                    "derive: {} written, {} unchanged, {} removed",
                    self.written.len(),
                    self.unchanged.len(),
                    self.removed.len()
                )?;
                for p in &self.written {
                    write!(f, "\n  wrote   {}", p.display())?;
                }
                for p in &self.removed {
                    write!(f, "\n  removed {}", p.display())?;
                }
                Ok(())
            }
        }
    }
}

/// A stale, missing or superfluous file, as found by a comparison with disk.
#[derive(Debug)]
struct Change {
    rel: PathBuf,
    /// The file's contents on disk, or `None` when it does not exist.
    old: Option<Vec<u8>>,
    /// The contents it should have, or `None` when it should not exist.
    new: Option<String>,
}

impl Outputs {
    /// No files yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a file at `path` (relative to the root given to
    /// [`Outputs::apply`]). Adding a path twice, or an absolute path, or one
    /// that climbs out with `..`, is reported as an error by `apply`.
    pub fn add(&mut self, path: impl Into<PathBuf>, contents: impl Into<String>) {
        let path = path.into();
        if !is_relative_inside(&path) {
            self.errors.push(format!(
                "{} is not a relative path inside the root",
                path.display()
            ));
            return;
        }
        if self.files.insert(path.clone(), contents.into()).is_some() {
            self.errors
                .push(format!("{} is produced twice", path.display()));
        }
    }

    /// Declares `dir` (relative to the root) to hold only generated files:
    /// any other file in it, at any depth, is stale.
    pub fn own_dir(&mut self, dir: impl Into<PathBuf>) {
        self.own(dir.into(), None);
    }

    /// Like [`Outputs::own_dir`], but only files with extension `ext` (no
    /// dot) are considered generated; others in the directory are left alone.
    pub fn own_dir_with_ext(&mut self, dir: impl Into<PathBuf>, ext: &str) {
        self.own(dir.into(), Some(ext.to_owned()));
    }

    fn own(&mut self, dir: PathBuf, ext: Option<String>) {
        if is_relative_inside(&dir) {
            self.owned_dirs.push(OwnedDir { dir, ext });
        } else {
            self.errors.push(format!(
                "{} is not a relative path inside the root",
                dir.display()
            ));
        }
    }

    /// The files collected so far, in path order.
    pub fn files(&self) -> impl Iterator<Item = (&Path, &str)> {
        self.files.iter().map(|(p, c)| (p.as_path(), c.as_str()))
    }

    /// Writes or checks every file under `root`; check mode prints its diffs
    /// to standard error.
    pub fn apply(&self, root: &Path, mode: Mode) -> Result<Report> {
        self.apply_to(root, mode, &mut io::stderr().lock())
    }

    /// [`Outputs::apply`], with check mode's diffs written to `diffs`.
    pub fn apply_to(&self, root: &Path, mode: Mode, diffs: &mut dyn Write) -> Result<Report> {
        if !self.errors.is_empty() {
            bail!("invalid outputs: {}", self.errors.join("; "));
        }
        // In write mode the lock is held from the comparison to the last
        // rename, so that two runs cannot interleave their files.
        let _lock = match mode {
            Mode::Write => Some(Lock::acquire(
                &root.join("target").join("xtask-derive.lock"),
            )?),
            Mode::Check => None,
        };
        let (changes, unchanged) = self.compare(root)?;
        let mut report = Report {
            mode: Some(mode),
            unchanged,
            ..Report::default()
        };
        match mode {
            Mode::Check => {
                check(&changes, diffs)?;
            }
            Mode::Write => {
                let (writes, removals): (Vec<&Change>, Vec<&Change>) =
                    changes.iter().partition(|c| c.new.is_some());
                write_all(root, &writes, self.fail_after)?;
                report.written = writes.iter().map(|c| c.rel.clone()).collect();
                for c in removals {
                    let path = root.join(&c.rel);
                    fs::remove_file(&path)
                        .with_context(|| format!("removing stale {}", path.display()))?;
                    report.removed.push(c.rel.clone());
                }
            }
        }
        Ok(report)
    }

    /// Splits the outputs into those that differ from disk (including
    /// superfluous files in owned directories) and those that do not.
    fn compare(&self, root: &Path) -> Result<(Vec<Change>, Vec<PathBuf>)> {
        let mut changes = Vec::new();
        let mut unchanged = Vec::new();
        for (rel, new) in &self.files {
            let path = root.join(rel);
            let old = read_if_exists(&path)?;
            if old.as_deref() == Some(new.as_bytes()) {
                unchanged.push(rel.clone());
            } else {
                changes.push(Change {
                    rel: rel.clone(),
                    old,
                    new: Some(new.clone()),
                });
            }
        }
        let mut extra = BTreeSet::new();
        for owned in &self.owned_dirs {
            let mut found = Vec::new();
            list_files(root, &owned.dir, &mut found)?;
            for rel in found {
                let matches = owned
                    .ext
                    .as_deref()
                    .is_none_or(|e| rel.extension().is_some_and(|x| x == e));
                if matches && !self.files.contains_key(&rel) {
                    extra.insert(rel);
                }
            }
        }
        for rel in extra {
            let old = read_if_exists(&root.join(&rel))?;
            changes.push(Change {
                rel,
                old,
                new: None,
            });
        }
        Ok((changes, unchanged))
    }
}

/// Whether `p` is relative and never climbs above its starting point.
fn is_relative_inside(p: &Path) -> bool {
    !p.as_os_str().is_empty()
        && p.components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

fn read_if_exists(path: &Path) -> Result<Option<Vec<u8>>> {
    match fs::read(path) {
        Ok(b) => Ok(Some(b)),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e).with_context(|| format!("reading {}", path.display())),
    }
}

/// Every regular file under `root/rel`, as paths relative to `root`, in a
/// sorted order. A missing directory has no files.
fn list_files(root: &Path, rel: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    let dir = root.join(rel);
    let entries = match fs::read_dir(&dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(e).with_context(|| format!("listing {}", dir.display())),
    };
    let mut names = Vec::new();
    for entry in entries {
        let entry = entry.with_context(|| format!("listing {}", dir.display()))?;
        names.push((entry.file_name(), entry.file_type()?));
    }
    names.sort_by(|a, b| a.0.cmp(&b.0));
    for (name, ty) in names {
        let child = rel.join(&name);
        if ty.is_dir() {
            list_files(root, &child, out)?;
        } else if ty.is_file() {
            out.push(child);
        }
    }
    Ok(())
}

/// Check mode: prints a diff for every change and fails if there is one.
fn check(changes: &[Change], diffs: &mut dyn Write) -> Result<()> {
    if changes.is_empty() {
        return Ok(());
    }
    let mut names = Vec::new();
    for c in changes {
        let old = c
            .old
            .as_deref()
            .map(String::from_utf8_lossy)
            .unwrap_or_default();
        let new = c.new.as_deref().unwrap_or("");
        let shown = c.rel.display().to_string();
        let (a, b, what) = match (&c.old, &c.new) {
            (None, _) => ("/dev/null".to_owned(), format!("b/{shown}"), "missing"),
            (_, None) => (
                format!("a/{shown}"),
                "/dev/null".to_owned(),
                "should not exist",
            ),
            _ => (format!("a/{shown}"), format!("b/{shown}"), "stale"),
        };
        let diff = similar::TextDiff::from_lines(old.as_ref(), new);
        write!(
            diffs,
            "{}",
            diff.unified_diff().context_radius(3).header(&a, &b)
        )
        .context("writing the diff")?;
        names.push(format!("{shown} ({what})"));
    }
    diffs.flush().context("writing the diff")?;
    bail!(
        "{} generated file{} out of date: {}; run `cargo xtask derive` and commit the result",
        names.len(),
        if names.len() == 1 { " is" } else { "s are" },
        names.join(", ")
    )
}

/// A temporary file written next to its target, removed again unless it was
/// renamed into place.
struct Temp {
    path: PathBuf,
    target: PathBuf,
    renamed: bool,
}

impl Drop for Temp {
    fn drop(&mut self) {
        if !self.renamed {
            // The temporary is ours and worthless once the run has failed; a
            // failure to remove it only leaves litter, which the next run's
            // owned-directory sweep or a `git clean` removes.
            let _ = fs::remove_file(&self.path);
        }
    }
}

/// Directories created for new files, removed again (when still empty) if
/// the run fails, so a failed run leaves the tree as it found it.
struct CreatedDirs {
    dirs: Vec<PathBuf>,
    keep: bool,
}

impl Drop for CreatedDirs {
    fn drop(&mut self) {
        if !self.keep {
            // Deepest first; `remove_dir` refuses non-empty directories,
            // which is exactly the safety wanted here.
            for d in self.dirs.iter().rev() {
                let _ = fs::remove_dir(d);
            }
        }
    }
}

/// Creates `dir` and any missing ancestors, remembering which were new.
fn create_dirs(dir: &Path, created: &mut CreatedDirs) -> Result<()> {
    let mut missing = Vec::new();
    let mut d = dir;
    while !d.exists() {
        missing.push(d.to_path_buf());
        match d.parent() {
            Some(p) => d = p,
            None => break,
        }
    }
    for m in missing.into_iter().rev() {
        match fs::create_dir(&m) {
            Ok(()) => created.dirs.push(m),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e).with_context(|| format!("creating {}", m.display())),
        }
    }
    Ok(())
}

/// Writes every changed file: all temporaries first, then all renames.
fn write_all(root: &Path, writes: &[&Change], fail_after: Option<usize>) -> Result<()> {
    let mut created = CreatedDirs {
        dirs: Vec::new(),
        keep: false,
    };
    let mut temps = Vec::with_capacity(writes.len());
    for (i, c) in writes.iter().enumerate() {
        if fail_after == Some(i) {
            bail!("simulated failure after writing {i} temporary files");
        }
        let target = root.join(&c.rel);
        let dir = target
            .parent()
            .context("a file path has a parent")?
            .to_path_buf();
        create_dirs(&dir, &mut created)?;
        let name = target
            .file_name()
            .context("a file path has a name")?
            .to_string_lossy();
        let temp = Temp {
            path: dir.join(format!(".{name}.derive-tmp.{}", std::process::id())),
            target,
            renamed: false,
        };
        let contents = c.new.as_deref().unwrap_or("");
        write_synced(&temp.path, contents.as_bytes())
            .with_context(|| format!("writing {}", temp.path.display()))?;
        temps.push(temp);
    }
    // Every temporary is on disk; the renames are each atomic, and far less
    // likely to fail than the writes were.
    let mut dirs = BTreeSet::new();
    for t in &mut temps {
        fs::rename(&t.path, &t.target).with_context(|| {
            format!(
                "moving {} into place (files before it in path order were already updated)",
                t.target.display()
            )
        })?;
        t.renamed = true;
        if let Some(d) = t.target.parent() {
            dirs.insert(d.to_path_buf());
        }
    }
    created.keep = true;
    for d in dirs {
        sync_dir(&d);
    }
    Ok(())
}

/// Writes `bytes` to a new file at `path` and flushes it to the disk, so a
/// rename never exposes a file whose data is not yet there.
fn write_synced(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let mut f = OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .open(path)?;
    f.write_all(bytes)?;
    f.sync_all()
}

/// Flushes a directory's entries (the renames) to disk where the platform
/// allows opening a directory; elsewhere the rename is already durable
/// enough, so failures are ignored.
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// How long a lock file without a readable pid is assumed to belong to a run
/// that is still starting up.
const LOCK_GRACE: Duration = Duration::from_secs(10);

/// The lock that keeps two `cargo xtask derive` runs from interleaving. It
/// is a file holding the owner's pid, created with `create_new` and removed
/// on drop; one left behind by a dead process is taken over.
#[derive(Debug)]
pub struct Lock {
    path: PathBuf,
}

impl Lock {
    /// Takes the lock at `path`, creating its directory if needed.
    pub fn acquire(path: &Path) -> Result<Lock> {
        if let Some(dir) = path.parent() {
            fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        }
        // Two attempts: the second follows the removal of a stale lock.
        for _ in 0..2 {
            match OpenOptions::new().write(true).create_new(true).open(path) {
                Ok(mut f) => {
                    let me = std::process::id();
                    f.write_all(me.to_string().as_bytes())
                        .and_then(|()| f.sync_all())
                        .with_context(|| format!("writing {}", path.display()))?;
                    return Ok(Lock {
                        path: path.to_path_buf(),
                    });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                    let text = fs::read_to_string(path).unwrap_or_default();
                    match text.trim().parse::<u32>() {
                        Ok(pid) if pid_alive(pid) => bail!(
                            "another `cargo xtask derive` is running (pid {pid}); if it is not, remove {}",
                            path.display()
                        ),
                        Ok(_) => {}
                        Err(_) => {
                            // An empty lock may be one another run has just
                            // created and not yet filled in.
                            let age = fs::metadata(path)
                                .and_then(|m| m.modified())
                                .ok()
                                .and_then(|t| SystemTime::now().duration_since(t).ok());
                            if age.is_none_or(|a| a < LOCK_GRACE) {
                                bail!(
                                    "another `cargo xtask derive` is starting (lock {} has no pid yet)",
                                    path.display()
                                );
                            }
                        }
                    }
                    // The owner is gone: take the lock over.
                    match fs::remove_file(path) {
                        Ok(()) => {}
                        Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                        Err(e) => {
                            return Err(e).with_context(|| {
                                format!("removing stale lock {}", path.display())
                            });
                        }
                    }
                }
                Err(e) => {
                    return Err(e).with_context(|| format!("creating lock {}", path.display()));
                }
            }
        }
        Err(anyhow!(
            "could not take the lock {}: another run keeps recreating it",
            path.display()
        ))
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        // Nothing useful can be done if removal fails; the next run sees a
        // dead pid and takes the lock over.
        let _ = fs::remove_file(&self.path);
    }
}

/// Whether process `pid` exists. Where that cannot be told, it is assumed
/// alive, so a lock is never stolen from a live run; the error message says
/// how to remove the lock by hand.
fn pid_alive(pid: u32) -> bool {
    if cfg!(target_os = "linux") {
        return Path::new("/proc").join(pid.to_string()).exists();
    }
    if cfg!(unix) {
        return std::process::Command::new("kill")
            .args(["-0", &pid.to_string()])
            .stderr(std::process::Stdio::null())
            .status()
            .map_or(true, |s| s.success());
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A fresh directory under the system temporary directory, removed on
    /// drop.
    struct TempDir(PathBuf);

    impl TempDir {
        fn new(tag: &str) -> Self {
            static N: AtomicUsize = AtomicUsize::new(0);
            let n = N.fetch_add(1, Ordering::Relaxed);
            let p = std::env::temp_dir().join(format!("xtask-fs-{tag}-{}-{n}", std::process::id()));
            let _ = fs::remove_dir_all(&p);
            fs::create_dir_all(&p).unwrap();
            TempDir(p)
        }
    }

    impl Drop for TempDir {
        fn drop(&mut self) {
            let _ = fs::remove_dir_all(&self.0);
        }
    }

    fn all_files(root: &Path) -> Vec<PathBuf> {
        let mut v = Vec::new();
        list_files(root, Path::new("."), &mut v).unwrap();
        v.into_iter()
            .map(|p| p.strip_prefix(".").unwrap().to_path_buf())
            .collect()
    }

    fn write(root: &Path, rel: &str, s: &str) {
        let p = root.join(rel);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(p, s).unwrap();
    }

    #[test]
    fn writes_new_and_changed_files_only() {
        let dir = TempDir::new("write");
        let root = &dir.0;
        write(root, "a.txt", "same\n");
        write(root, "b.txt", "old\n");
        let past = SystemTime::UNIX_EPOCH + Duration::from_secs(1_000_000_000);
        File::options()
            .write(true)
            .open(root.join("a.txt"))
            .unwrap()
            .set_modified(past)
            .unwrap();
        let mut out = Outputs::default();
        out.add("a.txt", "same\n");
        out.add("b.txt", "new\n");
        out.add("sub/dir/c.txt", "c\n");
        let report = out.apply(root, Mode::Write).unwrap();
        assert_eq!(
            report.written,
            vec![PathBuf::from("b.txt"), PathBuf::from("sub/dir/c.txt")]
        );
        assert_eq!(report.unchanged, vec![PathBuf::from("a.txt")]);
        assert_eq!(
            fs::metadata(root.join("a.txt"))
                .unwrap()
                .modified()
                .unwrap(),
            past
        );
        assert_eq!(fs::read_to_string(root.join("b.txt")).unwrap(), "new\n");
        assert_eq!(
            fs::read_to_string(root.join("sub/dir/c.txt")).unwrap(),
            "c\n"
        );
        // The lock is released and no temporaries remain.
        assert!(!root.join("target/xtask-derive.lock").exists());
        let files = all_files(root);
        assert!(
            files
                .iter()
                .all(|f| !f.to_string_lossy().contains("derive-tmp")),
            "{files:?}"
        );
        // A second run has nothing to do.
        let again = out.apply(root, Mode::Write).unwrap();
        assert!(again.written.is_empty() && again.removed.is_empty());
    }

    #[test]
    fn interrupted_write_leaves_targets_old() {
        let dir = TempDir::new("interrupt");
        let root = &dir.0;
        write(root, "a.txt", "old a\n");
        write(root, "b.txt", "old b\n");
        let before = all_files(root);
        for n in 0..3 {
            let mut out = Outputs::default();
            out.add("a.txt", "new a\n");
            out.add("b.txt", "new b\n");
            out.add("fresh/c.txt", "new c\n");
            out.fail_after = Some(n);
            let err = out.apply(root, Mode::Write).unwrap_err();
            assert!(err.to_string().contains("simulated failure"), "{err}");
            assert_eq!(fs::read_to_string(root.join("a.txt")).unwrap(), "old a\n");
            assert_eq!(fs::read_to_string(root.join("b.txt")).unwrap(), "old b\n");
            // No temporaries, no new directories, and the lock is gone.
            assert_eq!(all_files(root), before);
            assert!(!root.join("fresh").exists());
        }
    }

    #[test]
    fn check_never_writes_and_shows_a_diff() {
        let dir = TempDir::new("check");
        let root = &dir.0;
        write(root, "a.txt", "one\ntwo\nthree\n");
        write(root, "gen/stale.rs", "old\n");
        write(root, "gen/keep.rs", "keep\n");
        let mut out = Outputs::default();
        out.add("a.txt", "one\n2\nthree\n");
        out.add("gen/keep.rs", "keep\n");
        out.add("gen/missing.rs", "m\n");
        out.own_dir("gen");
        let before: Vec<_> = all_files(root)
            .into_iter()
            .map(|f| (fs::read(root.join(&f)).unwrap(), f))
            .collect();
        let mut diffs = Vec::new();
        let err = out
            .apply_to(root, Mode::Check, &mut diffs)
            .unwrap_err()
            .to_string();
        let diffs = String::from_utf8(diffs).unwrap();
        assert!(
            err.ends_with("run `cargo xtask derive` and commit the result"),
            "{err}"
        );
        assert!(
            err.contains("a.txt (stale)") && err.contains("gen/missing.rs (missing)"),
            "{err}"
        );
        assert!(err.contains("gen/stale.rs (should not exist)"), "{err}");
        assert!(diffs.contains("--- a/a.txt\n+++ b/a.txt\n"), "{diffs}");
        assert!(diffs.contains("-two\n+2\n"), "{diffs}");
        assert!(
            diffs.contains("--- /dev/null\n+++ b/gen/missing.rs"),
            "{diffs}"
        );
        let after: Vec<_> = all_files(root)
            .into_iter()
            .map(|f| (fs::read(root.join(&f)).unwrap(), f))
            .collect();
        assert_eq!(before, after);
        assert!(!root.join("target").exists());

        // Writing fixes everything, removing the file the run no longer makes.
        let report = out.apply(root, Mode::Write).unwrap();
        assert_eq!(report.removed, vec![PathBuf::from("gen/stale.rs")]);
        out.apply_to(root, Mode::Check, &mut Vec::new()).unwrap();
    }

    #[test]
    fn owned_dir_with_ext_ignores_other_files() {
        let dir = TempDir::new("ext");
        let root = &dir.0;
        write(root, "snaps/old.snap", "x\n");
        write(root, "snaps/README.md", "hand-written\n");
        let mut out = Outputs::default();
        out.add("snaps/new.snap", "y\n");
        out.own_dir_with_ext("snaps", "snap");
        let report = out.apply(root, Mode::Write).unwrap();
        assert_eq!(report.removed, vec![PathBuf::from("snaps/old.snap")]);
        assert!(root.join("snaps/README.md").exists());
    }

    #[test]
    fn lock_excludes_a_live_run_and_takes_over_a_dead_one() {
        let dir = TempDir::new("lock");
        let path = dir.0.join("target/xtask-derive.lock");
        let held = Lock::acquire(&path).unwrap();
        let err = Lock::acquire(&path).unwrap_err().to_string();
        assert!(
            err.contains(&format!(
                "another `cargo xtask derive` is running (pid {})",
                std::process::id()
            )),
            "{err}"
        );
        drop(held);
        assert!(!path.exists());
        // A pid far above any real one stands for a run that died.
        fs::write(&path, "4000000000").unwrap();
        let taken = Lock::acquire(&path).unwrap();
        assert_eq!(
            fs::read_to_string(&path).unwrap(),
            std::process::id().to_string()
        );
        drop(taken);
    }

    #[test]
    fn bad_paths_are_errors() {
        let mut out = Outputs::default();
        out.add("../escape.txt", "x");
        out.add("a.txt", "1");
        out.add("a.txt", "2");
        let err = out
            .apply(Path::new("/nonexistent"), Mode::Check)
            .unwrap_err()
            .to_string();
        assert!(err.contains("escape.txt is not a relative path"), "{err}");
        assert!(err.contains("a.txt is produced twice"), "{err}");
    }
}
