//! Renderings of a derivation that are checked in: the insta snapshots and
//! the derivation report. They contain no timings and no line numbers of the
//! model, so that a model edit that leaves the equations unchanged leaves
//! them byte-identical.

use crate::run::Derivation;

/// The header of the snapshot files that `cargo xtask derive` writes.
pub const SNAPSHOT_SOURCE: &str = "tests/it/derivation.rs";

/// The file name (without `.snap`) of a model's snapshot.
pub fn snapshot_name(model: &str, snapshot: &str) -> String {
    format!("{model}__{snapshot}")
}

/// The widest line, in characters, that the snapshots and the report aim
/// for: one top-level term per line beyond it.
pub const WIDTH: usize = 100;

/// The largest LaTeX block of the report, in characters: GitLab and Gitea
/// refuse to render longer ones, so a longer equation is split.
pub const MAX_BLOCK: usize = 1000;

/// The presentation of item `name`: in the order of the paper's terms where
/// a proof against the paper holds.
fn presented(
    d: &mut Derivation,
    name: &str,
    expr: tethys_derive::Id,
) -> tethys_derive::Presentation {
    let p = d.ctx.present(expr);
    let order = d
        .proofs
        .iter()
        .find(|pr| pr.name == name && pr.proof.holds() && !pr.target_terms.is_empty())
        .map(|pr| pr.target_terms.clone());
    match order {
        Some(order) => p.in_order_of(&mut d.ctx, &order),
        None => p,
    }
}

/// The LaTeX lines of each item printed so far, by name and expression:
/// the snapshots and the report print the same items, and an item's lines
/// depend on nothing else. The map is only looked up, never iterated.
type Latex = rustc_hash::FxHashMap<(String, tethys_derive::Id), Vec<String>>;

/// The LaTeX lines of item `name`'s presentation `p`, made once.
fn latex_of(
    latex: &mut Latex,
    d: &Derivation,
    name: &str,
    expr: tethys_derive::Id,
    p: &tethys_derive::Presentation,
) -> Vec<String> {
    latex
        .entry((name.to_owned(), expr))
        .or_insert_with(|| p.latex_lines(&d.ctx, WIDTH))
        .clone()
}

/// Each snapshot of the derivation: `(name, contents)`. Every item is
/// printed in its presentation form, proved equal to the canonical one;
/// an item proved against a target shows the target beside it.
pub fn snapshots(d: &mut Derivation) -> Vec<(String, String)> {
    snapshots_with(d, &mut Latex::default())
}

/// The snapshots ([`snapshots`]) and the report's section
/// ([`report_section`]) of one derivation, each item's LaTeX made once for
/// both.
pub fn snapshots_and_section(d: &mut Derivation) -> (Vec<(String, String)>, String) {
    let mut latex = Latex::default();
    let snapshots = snapshots_with(d, &mut latex);
    (snapshots, report_section_with(d, &mut latex))
}

fn snapshots_with(d: &mut Derivation, latex: &mut Latex) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for s in d.snapshots.clone() {
        let mut body = String::new();
        for name in &s.items {
            let Some(item) = d.item(name) else { continue };
            let (expr, indep) = (item.expr, item.indep.clone());
            let eq = item
                .eq
                .as_deref()
                .map(|e| format!(" {e}"))
                .unwrap_or_default();
            body.push_str(&format!("{name}{eq}, a function of {indep}:\n"));
            let p = presented(d, name, expr);
            body.push_str(&indented(&p.text_lines(&d.ctx, WIDTH)));
            let tex = latex_of(latex, d, name, expr, &p);
            if let [one] = tex.as_slice() {
                body.push_str(&format!("  latex: {one}\n"));
            } else {
                body.push_str("  latex:\n");
                for l in &tex {
                    body.push_str(&format!("    {l}\n"));
                }
            }
            for pr in d.proofs.iter().filter(|pr| pr.name == *name) {
                let eq = pr
                    .eq
                    .as_deref()
                    .map(|e| format!(" {e}"))
                    .unwrap_or_default();
                body.push_str(&format!(
                    "  target{eq}: {}\n",
                    pr.target_text.replace('\n', " ")
                ));
                if pr.proof.holds() {
                    body.push_str(&format!(
                        "  proved equal: an exact zero{}, {} random points agree\n",
                        if pr.expanded {
                            " with definitions expanded"
                        } else {
                            ""
                        },
                        pr.proof.probes
                    ));
                } else {
                    body.push_str(&format!("  not proved: residual {}\n", pr.proof.residual));
                }
            }
        }
        out.push((snapshot_name(&d.name, &s.name), body));
    }
    out
}

/// Text lines under an item's header: one line as is, several as a column
/// of terms with their signs hanging to the left.
fn indented(lines: &[String]) -> String {
    match lines {
        [one] => format!("  {one}\n"),
        _ => lines
            .iter()
            .enumerate()
            .map(|(i, l)| {
                if i == 0 && !l.starts_with('−') {
                    format!("    {l}\n")
                } else if i == 0 {
                    format!("  − {}\n", l.trim_start_matches('−'))
                } else {
                    format!("  {l}\n")
                }
            })
            .collect(),
    }
}

/// The LaTeX of an expression as report blocks: one line when it fits,
/// else `aligned` lines of at most about [`WIDTH`] characters, split into
/// blocks of at most [`MAX_BLOCK`] characters.
fn math_blocks(lines: &[String]) -> String {
    if let [one] = lines {
        return format!("```math\n{one}\n```\n\n");
    }
    let mut out = String::new();
    let mut block: Vec<String> = Vec::new();
    let mut len = 0;
    let overhead = "\\begin{aligned}\n\\end{aligned}".len();
    for l in lines {
        let row = format!("&{l}");
        if !block.is_empty() && len + row.len() + 4 + overhead > MAX_BLOCK {
            out.push_str(&aligned(&block));
            block.clear();
            len = 0;
        }
        len += row.len() + 4;
        block.push(row);
    }
    out.push_str(&aligned(&block));
    out
}

fn aligned(rows: &[String]) -> String {
    format!(
        "```math\n\\begin{{aligned}}\n{}\n\\end{{aligned}}\n```\n\n",
        rows.join(" \\\\\n")
    )
}

/// An insta snapshot file with the given contents.
pub fn snapshot_file(contents: &str) -> String {
    format!(
        "---\nsource: {SNAPSHOT_SOURCE}\nexpression: contents\n---\n{}\n",
        contents.trim_end()
    )
}

/// The derivation report, `docs/derivation.md` (one section per model).
pub fn report(ds: &mut [Derivation]) -> String {
    let sources: Vec<&str> = ds.iter().map(|d| d.path.as_str()).collect();
    let mut out = report_header(&sources);
    for d in ds.iter_mut() {
        out.push_str(&report_section(d));
    }
    out
}

/// The opening of the report, naming the model files it comes from: the
/// sections of [`report_section`] follow it, in the same order.
pub fn report_header(sources: &[&str]) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "<!-- @generated by `cargo xtask derive` from {}; do not edit. -->\n\n",
        sources.join(", ")
    ));
    out.push_str("# The derivation, step by step\n\n");
    out.push_str(
        "Every intermediate result of every model, in its presentation form (grouped by derivatives and factored, each proved equal to the engine's canonical form), and every \
         comparison with its target: the paper's formula as printed, or a result from the \
         literature. A proof is an exact symbolic zero of `derived − target`, checked as well \
         at random points.\n\n",
    );
    out
}

/// One model's section of the report: its proofs against its source, then
/// every step. It depends on that model alone, so that the sections of
/// several models can be rendered side by side.
pub fn report_section(d: &mut Derivation) -> String {
    report_section_with(d, &mut Latex::default())
}

fn report_section_with(d: &mut Derivation, latex: &mut Latex) -> String {
    let mut out = String::new();
    out.push_str(&format!("## Model `{}` ({})\n\n", d.name, d.path));
    if !d.source.is_empty() {
        out.push_str(&format!("Source: {}.\n\n", d.source));
    }
    out.push_str(&proof_table(d));
    out.push_str("\n### Steps\n\n");
    for it in d.items.clone() {
        let eq = it
            .eq
            .as_deref()
            .map(|e| format!(" — {e}"))
            .unwrap_or_default();
        out.push_str(&format!("#### `{}`{eq}\n\n", it.name));
        out.push_str(&format!(
            "`{} {} = {}`\n\n",
            it.kind,
            it.name,
            it.op.replace('\n', " ")
        ));
        let key = (it.name.clone(), it.expr);
        let tex = match latex.get(&key) {
            Some(tex) => tex.clone(),
            None => {
                let p = presented(d, &it.name, it.expr);
                latex_of(latex, d, &it.name, it.expr, &p)
            }
        };
        out.push_str(&math_blocks(&tex));
    }
    out
}

/// The table of a model's proofs against its source (a paper or a
/// textbook, as the model's `source` line names it), one row per proof.
fn proof_table(d: &Derivation) -> String {
    let mut out = String::from(
        "### Proofs against the source\n\n| derived | target, as the source writes it | equation | result |\n|---|---|---|---|\n",
    );
    for p in &d.proofs {
        let result = if p.proof.holds() {
            format!(
                "proved: exact zero{}; {} random points agree",
                if p.expanded {
                    " with definitions expanded"
                } else {
                    ""
                },
                p.proof.probes
            )
        } else {
            format!("**not proved**: residual `{}`", p.proof.residual)
        };
        out.push_str(&format!(
            "| `{}` | `{}` | {} | {} |\n",
            p.name,
            p.target_text.replace('\n', " ").replace('|', "\\|"),
            p.eq.as_deref().unwrap_or("—"),
            result
        ));
    }
    out
}
