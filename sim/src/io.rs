//! File output: a regular file is written to a temporary sibling and renamed into place;
//! anything else (a device such as `/dev/null`, a FIFO, a terminal) is written through.
//!
//! A rename within one directory is atomic on POSIX file systems, so a reader (or a
//! crashed run) never sees a half-written CSV, SVG or report. A rename onto a device or
//! a FIFO would replace the node itself with a regular file (as root, `/dev/null` would
//! stop being the null device), so such a path is opened and written instead. A symbolic
//! link is followed: the file it points to is replaced, or written through, and the link
//! stays; a link to nothing is refused.

use anyhow::{Context, Result, bail};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The longest file name (in bytes) that every common file system accepts.
pub const MAX_NAME_BYTES: usize = 255;

/// Where the bytes for `path` go.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// A regular file (or nothing yet) at this path, after any symbolic link:
    /// written atomically.
    Replace(PathBuf),
    /// An existing device, FIFO or socket: written through in place.
    Through(PathBuf),
}

/// The directory that `path` lies in (`.` for a bare file name).
fn dir_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// Decides, before any work is done, where the output `path` goes, and checks that it can
/// be written there: it names a file (not a directory, no trailing `/`), its name is at
/// most [`MAX_NAME_BYTES`] long, its directory exists, and a file can be created in it.
/// `flag` names the option.
pub fn check_output_file(flag: &str, path: &Path) -> Result<Target> {
    let shown = path.display();
    if path.as_os_str().is_empty() || path.file_name().is_none() {
        bail!("{flag} {shown:?}: expected a file name");
    }
    // `Path` drops a trailing `/`, but the file system does not: `run.csv/` names a
    // directory that does not exist.
    if path.as_os_str().as_encoded_bytes().ends_with(b"/") {
        bail!("{flag} {shown}: ends with `/`, expected a file name");
    }
    if path.is_dir() {
        bail!("{flag} {shown}: is a directory, expected a file name");
    }
    let name_len = path.file_name().map_or(0, |n| n.len());
    if name_len > MAX_NAME_BYTES {
        bail!(
            "{flag} {shown}: the file name is {name_len} bytes long, expected at most {MAX_NAME_BYTES}"
        );
    }
    match (fs::symlink_metadata(path), fs::metadata(path)) {
        (Ok(_), Ok(m)) if !m.is_file() => return Ok(Target::Through(path.to_path_buf())),
        (Ok(l), Err(_)) if l.file_type().is_symlink() => {
            let to = fs::read_link(path).unwrap_or_default();
            bail!(
                "{flag} {shown}: is a symbolic link to {}, which does not exist; expected a link to a file",
                to.display()
            );
        }
        _ => {}
    }
    // A link to a regular file: the file is replaced, in its own directory.
    let real = if fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink()) {
        fs::canonicalize(path)
            .with_context(|| format!("{flag} {shown}: cannot resolve the link"))?
    } else {
        path.to_path_buf()
    };
    let dir = dir_of(&real);
    if !dir.exists() {
        bail!(
            "{flag} {shown}: the directory {} does not exist",
            dir.display()
        );
    }
    if !dir.is_dir() {
        bail!("{flag} {shown}: {} is not a directory", dir.display());
    }
    // Creating the temporary file now finds a read-only directory or a full inode table
    // before the integration, not after.
    let tmp = temp_path(&real);
    fs::File::create(&tmp)
        .and_then(|_| fs::remove_file(&tmp))
        .with_context(|| format!("{flag} {shown}: cannot create a file in {}", dir.display()))?;
    Ok(Target::Replace(real))
}

/// The temporary sibling of `path`: short, whatever the length of its name, so that a
/// name near the limit still has a temporary file.
fn temp_path(path: &Path) -> PathBuf {
    dir_of(path).join(format!(".tethys-sim.{}.tmp", std::process::id()))
}

/// Writes `contents` into the existing non-regular file `path` (a device, a FIFO), which
/// a rename would replace.
pub fn write_through(path: &Path, contents: &[u8]) -> Result<()> {
    let mut f = fs::OpenOptions::new()
        .write(true)
        .open(path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    f.write_all(contents)
        .and_then(|()| f.flush())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// Writes `contents` to the regular file `path` through a temporary file in the same
/// directory.
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    if path.file_name().is_none() {
        bail!("{} has no file name", path.display());
    }
    let tmp = temp_path(path);
    let result = (|| -> Result<()> {
        let mut f =
            fs::File::create(&tmp).with_context(|| format!("cannot create {}", tmp.display()))?;
        f.write_all(contents)
            .with_context(|| format!("cannot write {}", tmp.display()))?;
        f.sync_all()
            .with_context(|| format!("cannot flush {}", tmp.display()))?;
        fs::rename(&tmp, path)
            .with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))
    })();
    if result.is_err() {
        // The temporary file is removed so that a failed run leaves nothing behind;
        // a failure to remove it is secondary to the error being reported.
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Replaces the directory `dir` whole with `files` (name, contents): they are written
/// into a fresh staging sibling, which is renamed into place only when every file is
/// written and flushed, so that a failure (a full disk, say) leaves `dir` as it was.
///
/// An existing `dir` must be empty or hold a previous report, recognised by `marker`
/// in its file `index`, so that a mistyped `--out` never deletes someone's files. The
/// old directory is moved aside, the new one renamed in, and the old one removed; a kill
/// between the two renames leaves `dir` missing and a `.NAME.old-PID` sibling, which the
/// next run removes, as it does any leftover `.NAME.staging-PID`.
pub fn replace_dir(
    dir: &Path,
    files: &[(String, String)],
    index: &str,
    marker: &str,
) -> Result<()> {
    let name = dir
        .file_name()
        .with_context(|| format!("--out {}: expected a directory name", dir.display()))?
        .to_string_lossy()
        .into_owned();
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        bail!(
            "--out {}: the directory {} does not exist",
            dir.display(),
            parent.display()
        );
    }
    if dir.exists() {
        check_replaceable(dir, index, marker)?;
    }
    remove_leftovers(parent, &name);
    let pid = std::process::id();
    let staging = parent.join(format!(".{name}.staging-{pid}"));
    let old = parent.join(format!(".{name}.old-{pid}"));
    let written = (|| -> Result<()> {
        fs::create_dir(&staging).with_context(|| format!("cannot create {}", staging.display()))?;
        for (file, contents) in files {
            let path = staging.join(file);
            let mut f = fs::File::create(&path)
                .with_context(|| format!("cannot create {}", path.display()))?;
            f.write_all(contents.as_bytes())
                .and_then(|()| f.sync_all())
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        Ok(())
    })();
    if let Err(e) = written {
        // A secondary failure to clean up must not hide the first error.
        let _ = fs::remove_dir_all(&staging);
        return Err(e.context(format!("{} was left as it was", dir.display())));
    }
    let had_old = dir.exists();
    if had_old {
        fs::rename(dir, &old).with_context(|| {
            let _ = fs::remove_dir_all(&staging);
            format!("cannot move {} aside", dir.display())
        })?;
    }
    if let Err(e) = fs::rename(&staging, dir) {
        if had_old {
            let _ = fs::rename(&old, dir);
        }
        let _ = fs::remove_dir_all(&staging);
        return Err(anyhow::Error::new(e).context(format!(
            "cannot rename {} to {}",
            staging.display(),
            dir.display()
        )));
    }
    if had_old {
        fs::remove_dir_all(&old).with_context(|| format!("cannot remove {}", old.display()))?;
    }
    Ok(())
}

/// Refuses a directory that is neither empty nor a previous report.
fn check_replaceable(dir: &Path, index: &str, marker: &str) -> Result<()> {
    if !dir.is_dir() {
        bail!("--out {}: exists and is not a directory", dir.display());
    }
    let empty = fs::read_dir(dir)
        .with_context(|| format!("cannot read {}", dir.display()))?
        .next()
        .is_none();
    let ours = fs::read_to_string(dir.join(index)).is_ok_and(|t| t.contains(marker));
    if !(empty || ours) {
        bail!(
            "--out {}: the directory holds files but no report ({index} with its @generated \
             line), expected an empty directory, a previous report or a new path; nothing \
             was written",
            dir.display()
        );
    }
    Ok(())
}

/// Removes staging and old directories of `name` that an interrupted run left in `parent`.
fn remove_leftovers(parent: &Path, name: &str) {
    let Ok(entries) = fs::read_dir(parent) else {
        return;
    };
    let prefixes = [format!(".{name}.staging-"), format!(".{name}.old-")];
    for e in entries.filter_map(|e| e.ok()) {
        let n = e.file_name().to_string_lossy().into_owned();
        if prefixes.iter().any(|p| n.starts_with(p.as_str())) {
            // A leftover that cannot be removed is harmless: its pid differs from ours.
            let _ = fs::remove_dir_all(e.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A report directory is replaced whole; a directory of other files is refused and
    /// kept; a failed write (a file name that cannot be created) leaves the old report.
    #[test]
    fn replace_dir_swaps_whole_directories() {
        let base = std::env::temp_dir().join(format!("tethys-sim-dir-{}", std::process::id()));
        let _ = fs::remove_dir_all(&base);
        fs::create_dir_all(&base).unwrap();
        let dir = base.join("report");
        let files = |v: &str| {
            vec![
                ("a.csv".to_string(), format!("a {v}")),
                ("index.md".to_string(), format!("@gen {v}")),
            ]
        };
        replace_dir(&dir, &files("1"), "index.md", "@gen").unwrap();
        replace_dir(&dir, &files("2"), "index.md", "@gen").unwrap();
        assert_eq!(fs::read_to_string(dir.join("a.csv")).unwrap(), "a 2");
        let mut bad = files("3");
        bad.push(("no/such/dir.txt".to_string(), String::new()));
        assert!(replace_dir(&dir, &bad, "index.md", "@gen").is_err());
        assert_eq!(fs::read_to_string(dir.join("index.md")).unwrap(), "@gen 2");
        let names: Vec<_> = fs::read_dir(&base)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "leftovers: {names:?}");
        let other = base.join("mine");
        fs::create_dir_all(&other).unwrap();
        fs::write(other.join("notes.txt"), "keep").unwrap();
        let e = replace_dir(&other, &files("1"), "index.md", "@gen").unwrap_err();
        assert!(e.to_string().contains("no report"), "{e}");
        assert_eq!(fs::read_to_string(other.join("notes.txt")).unwrap(), "keep");
        fs::remove_dir_all(&base).unwrap();
    }

    #[test]
    fn writes_and_replaces_without_leftovers() {
        let dir = std::env::temp_dir().join(format!("tethys-sim-io-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read_to_string(&p).unwrap(), "two");
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "leftover files: {names:?}");
        assert!(write_atomic(&dir.join("missing").join("b.txt"), b"x").is_err());
        fs::remove_dir_all(&dir).unwrap();
    }
}
