//! Model mutants through the derive path: structured edits of the real models
//! (duplicated and removed statements, renamed models, snapshots and modules with
//! path-like, keyword, invalid and colliding names, swapped emit kinds, dropped list
//! entries, invisible characters) give either a located error or emitted code that
//! parses with syn and declares each module once; never a panic, and, through the
//! write path in a temporary copy of the tree, never a file outside it.
//!
//! `TETHYS_MUTANTS` sets the number of in-memory mutants (default 64); every eighth
//! also goes through `render_all` and `apply` in the copy.

use proptest::prelude::*;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Names a careless or hostile user might give a model, snapshot or module.
const NAMES: &[&str] = &[
    "../../../../escape",
    "../escape",
    "a/b",
    "/tmp/absolute",
    ".hidden",
    "fn",
    "self",
    "crate",
    "Self",
    "tss extra",
    "lin-ear",
    "Tss",
    "a__b",
    "ünï",
    "1abc",
    "",
    "tss",
    "tss_j2",
    "libration",
    "jacobi",
    "controls",
    "runtime",
    "emitted",
    "new_name",
    "x_",
];

/// One structured edit of a model's text.
#[derive(Clone, Debug)]
enum Mutation {
    /// Repeat the statement starting at this line (an index into the statements).
    Duplicate(usize),
    /// Remove it.
    Remove(usize),
    /// Rename the model.
    RenameModel(usize),
    /// Rename the k-th snapshot or emit to `NAMES[n]`.
    RenameSnapshot(usize, usize),
    RenameEmit(usize, usize),
    /// Make the k-th emit one of ode, function, mass or an unknown kind.
    SwapKind(usize, usize),
    /// Drop the j-th comma-separated entry of a statement.
    DropEntry(usize, usize),
    /// Insert an invisible or control character into a statement.
    Invisible(usize, usize, usize),
    /// Give a statement another statement's keyword.
    Rekey(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let n = NAMES.len();
    prop_oneof![
        any::<usize>().prop_map(Mutation::Duplicate),
        any::<usize>().prop_map(Mutation::Remove),
        (0..n).prop_map(Mutation::RenameModel),
        (any::<usize>(), 0..n).prop_map(|(k, i)| Mutation::RenameSnapshot(k, i)),
        (any::<usize>(), 0..n).prop_map(|(k, i)| Mutation::RenameEmit(k, i)),
        (any::<usize>(), 0..4usize).prop_map(|(k, i)| Mutation::SwapKind(k, i)),
        (any::<usize>(), any::<usize>()).prop_map(|(k, j)| Mutation::DropEntry(k, j)),
        (any::<usize>(), any::<usize>(), 0..4usize)
            .prop_map(|(k, at, c)| Mutation::Invisible(k, at, c)),
        (any::<usize>(), any::<usize>()).prop_map(|(k, j)| Mutation::Rekey(k, j)),
    ]
}

/// The indices of the lines that start a statement with `keyword` (any, if empty).
fn statements(lines: &[String], keyword: &str) -> Vec<usize> {
    (0..lines.len())
        .filter(|&i| {
            let l = &lines[i];
            !l.is_empty()
                && !l.starts_with(char::is_whitespace)
                && !l.starts_with('#')
                && (keyword.is_empty() || l.split_whitespace().next() == Some(keyword))
        })
        .collect()
}

/// The statement at `lines[i]` with its continuation lines.
fn extent(lines: &[String], i: usize) -> std::ops::Range<usize> {
    let mut end = i + 1;
    while end < lines.len() && lines[end].starts_with(char::is_whitespace) {
        end += 1;
    }
    i..end
}

/// Replaces the word after `emit KIND` or `snapshot`/`model` at line `i`.
fn rename(line: &str, skip: usize, name: &str) -> String {
    let mut words: Vec<&str> = line.splitn(skip + 2, ' ').collect();
    if words.len() <= skip {
        return line.to_owned();
    }
    let rest = words.pop().unwrap_or("");
    let old = rest.split(':').next().unwrap_or("");
    let tail = &rest[old.len()..];
    format!("{} {name}{tail}", words.join(" "))
}

fn apply(src: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = src.lines().map(str::to_owned).collect();
    let pick = |lines: &[String], kw: &str, k: usize| {
        let s = statements(lines, kw);
        (!s.is_empty()).then(|| s[k % s.len()])
    };
    match *m {
        Mutation::Duplicate(k) => {
            if let Some(i) = pick(&lines, "", k) {
                let r = extent(&lines, i);
                let copy: Vec<String> = lines[r.clone()].to_vec();
                lines.splice(r.end..r.end, copy);
            }
        }
        Mutation::Remove(k) => {
            if let Some(i) = pick(&lines, "", k) {
                let r = extent(&lines, i);
                lines.drain(r);
            }
        }
        Mutation::RenameModel(n) => {
            if let Some(i) = pick(&lines, "model", 0) {
                lines[i] = format!("model {}", NAMES[n]);
            }
        }
        Mutation::RenameSnapshot(k, n) => {
            if let Some(i) = pick(&lines, "snapshot", k) {
                lines[i] = rename(&lines[i], 1, NAMES[n]);
            }
        }
        Mutation::RenameEmit(k, n) => {
            if let Some(i) = pick(&lines, "emit", k) {
                lines[i] = rename(&lines[i], 2, NAMES[n]);
            }
        }
        Mutation::SwapKind(k, n) => {
            if let Some(i) = pick(&lines, "emit", k) {
                let kind = ["ode", "function", "mass", "odes"][n];
                let mut w: Vec<&str> = lines[i].splitn(3, ' ').collect();
                if w.len() == 3 {
                    w[1] = kind;
                    lines[i] = w.join(" ");
                }
            }
        }
        Mutation::DropEntry(k, j) => {
            if let Some(i) = pick(&lines, "", k) {
                let parts: Vec<&str> = lines[i].split(", ").collect();
                if parts.len() > 1 {
                    let drop = 1 + j % (parts.len() - 1);
                    let kept: Vec<&str> = parts
                        .iter()
                        .enumerate()
                        .filter(|(x, _)| *x != drop)
                        .map(|(_, p)| *p)
                        .collect();
                    lines[i] = kept.join(", ");
                }
            }
        }
        Mutation::Invisible(k, at, c) => {
            if let Some(i) = pick(&lines, "", k) {
                let ch = ['\u{feff}', '\0', '\u{200b}', '\u{202e}'][c];
                let cuts: Vec<usize> = lines[i].char_indices().map(|(b, _)| b).collect();
                let b = cuts[at % cuts.len()];
                lines[i].insert(b, ch);
            }
        }
        Mutation::Rekey(k, j) => {
            if let Some(i) = pick(&lines, "", k) {
                let kw = tethys_model::lang::KEYWORDS;
                let new = kw[j % kw.len()];
                let old_len = lines[i].find(' ').unwrap_or(lines[i].len());
                lines[i].replace_range(..old_len, new);
            }
        }
    }
    let mut out = lines.join("\n");
    out.push('\n');
    out
}

/// Whether `e` starts with `path:LINE:COL: ` with LINE within the file.
fn located(e: &str, path: &str, lines: usize) -> bool {
    let Some(rest) = e.strip_prefix(path).and_then(|r| r.strip_prefix(':')) else {
        return false;
    };
    let mut it = rest.splitn(3, ':');
    let line = it.next().and_then(|l| l.parse::<usize>().ok());
    let col = it.next().and_then(|c| c.parse::<usize>().ok());
    matches!((line, col, it.next()), (Some(l), Some(c), Some(m)) if l >= 1 && l <= lines + 1 && c >= 1 && m.starts_with(' '))
}

/// The names of the top-level `mod` items of a Rust file, which must parse.
fn modules(src: &str) -> Result<Vec<String>, String> {
    let file = syn::parse_file(src).map_err(|e| format!("does not parse: {e}"))?;
    Ok(file
        .items
        .iter()
        .filter_map(|i| match i {
            syn::Item::Mod(m) => Some(m.ident.to_string()),
            _ => None,
        })
        .collect())
}

fn distinct(names: &[String]) -> bool {
    names.iter().collect::<BTreeSet<_>>().len() == names.len()
}

/// A mutant of one of the models, run in memory: a located error, or code that
/// parses and declares each module once. Returns whether it was accepted.
fn in_memory(path: &str, src: &str) -> Result<bool, TestCaseError> {
    match tethys_model::run_source(path, src) {
        Err(e) => {
            let e = e.to_string();
            prop_assert!(located(&e, path, src.lines().count()), "not located: {e}");
            Ok(false)
        }
        Ok(mut d) => match xtask::emit::model_file(&mut d) {
            Err(e) => {
                let e = format!("{e:#}");
                prop_assert!(located(&e, path, src.lines().count()), "not located: {e}");
                Ok(false)
            }
            Ok(code) => {
                let mods = modules(&code.text).map_err(TestCaseError::fail)?;
                prop_assert!(distinct(&mods), "a module is declared twice: {mods:?}");
                Ok(true)
            }
        },
    }
}

/// Every file under `dir`, relative to it.
fn files_under(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.insert(
                    p.strip_prefix(root).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// A mutant of tss.model through `render_all` and `apply` in a copy of the tree that
/// lies two directories deep in a scratch directory: nothing may appear outside it.
fn through_the_tree(
    scratch: &Path,
    pristine: &BTreeMap<PathBuf, Vec<u8>>,
    src: &str,
) -> Result<(), TestCaseError> {
    let _ = std::fs::remove_dir_all(scratch);
    let tree = scratch.join("a/b/tree");
    for (rel, contents) in pristine {
        let p = tree.join(rel);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, contents).unwrap();
    }
    std::fs::write(tree.join("model/models/tss.model"), src).unwrap();
    let before = files_under(scratch);
    match xtask::render_all(&tree) {
        Err(e) => {
            let e = format!("{e:#}");
            let ok = tethys_model::model_paths(&tree)
                .unwrap()
                .iter()
                .any(|m| located(&e, m, src.lines().count() + 200));
            prop_assert!(ok, "not located: {e}");
            prop_assert!(files_under(scratch) == before, "a failed render wrote");
        }
        Ok((_, out)) => {
            out.apply(&tree, xtask::write::Mode::Write)
                .map_err(|e| TestCaseError::fail(format!("{e:#}")))?;
            let after = files_under(scratch);
            for rel in after.keys() {
                prop_assert!(
                    rel.starts_with("a/b/tree"),
                    "wrote {} outside the tree",
                    rel.display()
                );
            }
            let emitted = tree.join("generated/src/emitted");
            let index = std::fs::read_to_string(tree.join("generated/src/emitted.rs")).unwrap();
            let mods = modules(&index).map_err(TestCaseError::fail)?;
            prop_assert!(
                distinct(&mods),
                "emitted.rs declares a module twice: {mods:?}"
            );
            for m in &mods {
                let file = std::fs::read_to_string(emitted.join(format!("{m}.rs")))
                    .map_err(|e| TestCaseError::fail(format!("{m}.rs: {e}")))?;
                let inner = modules(&file).map_err(TestCaseError::fail)?;
                prop_assert!(
                    distinct(&inner),
                    "{m}.rs declares a module twice: {inner:?}"
                );
            }
        }
    }
    Ok(())
}

#[test]
fn model_mutants_give_a_located_error_or_a_tree_that_parses() {
    let root = xtask::workspace_root();
    let paths = tethys_model::model_paths(&root).unwrap();
    let models: Vec<(&str, String)> = paths
        .iter()
        .map(|m| (m.as_str(), std::fs::read_to_string(root.join(m)).unwrap()))
        .collect();
    let mut pristine = BTreeMap::new();
    let mut rels: Vec<PathBuf> = tethys_model::model_paths(&root)
        .unwrap()
        .iter()
        .map(PathBuf::from)
        .collect();
    rels.push("docs/derivation.md".into());
    rels.push("generated/src/emitted.rs".into());
    rels.push("generated/OPS.md".into());
    for dir in ["generated/src/emitted", "tests/snapshots"] {
        for e in std::fs::read_dir(root.join(dir)).unwrap().flatten() {
            rels.push(Path::new(dir).join(e.file_name()));
        }
    }
    for rel in rels {
        pristine.insert(rel.clone(), std::fs::read(root.join(&rel)).unwrap());
    }
    let scratch = std::env::temp_dir().join(format!("tethys-mutants-{}", std::process::id()));
    let cases: u32 = std::env::var("TETHYS_MUTANTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64);
    let config = ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    };
    let counts = std::cell::RefCell::new([0usize; 3]);
    let result = proptest::test_runner::TestRunner::new(config).run(
        &(0..models.len(), proptest::collection::vec(mutation(), 1..4)),
        |(which, edits)| {
            let (path, src) = &models[which];
            let mutant = edits.iter().fold(src.clone(), |s, m| apply(&s, m));
            let accepted = in_memory(path, &mutant)?;
            let mut c = counts.borrow_mut();
            c[0] += 1;
            c[2] += usize::from(accepted);
            if c[0] % 8 == 0 {
                c[1] += 1;
                let tss = edits.iter().fold(models[0].1.clone(), |s, m| apply(&s, m));
                through_the_tree(&scratch, &pristine, &tss)?;
            }
            Ok(())
        },
    );
    let _ = std::fs::remove_dir_all(&scratch);
    if let Err(e) = result {
        panic!("{e}");
    }
    let c = counts.borrow();
    eprintln!(
        "{} model mutants in memory ({} accepted, the rest located errors), {} of them through the write path",
        c[0], c[2], c[1]
    );
}
