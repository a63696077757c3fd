//! The derived equations against the paper, transcribed here independently
//! of the model file, and the insta snapshots of every derived equation.

use tethys_derive::{Env, parse, text};

/// The paper's (1.8) and (2.1), transcribed as printed, in the engine's
/// notation, with `lhs = rhs` written as `lhs − (rhs)`.
const PAPER: &[(&str, &str, &str)] = &[
    (
        "θ_reduced",
        "(1.8)",
        "θ″ cos²φ + 2 G̃ (θ′ + 1) cos²φ − φ′ (θ′ + 1) sin(2φ) + 3/(2σ) cos²φ sin(2θ) − Q̃_θ",
    ),
    (
        "φ_reduced",
        "(1.8)",
        "φ″ + 2 G̃ φ′ + (θ′ + 1)²/2 sin(2φ) + 3/(2σ) cos²θ sin(2φ) − Q̃_φ",
    ),
    ("θ_linear", "(2.1)", "θ″ + 2 G̃ (θ′ + 1) + 3 θ − Q̃_θ"),
    ("φ_linear", "(2.1)", "φ″ + 2 G̃ φ′ + 4 φ − Q̃_φ"),
];

fn nu_env(d: &tethys_model::Derivation) -> Env {
    crate::model_env(d, "ν")
}

#[test]
fn derived_equations_are_the_papers() {
    let mut d = crate::tss();
    let env = nu_env(&d);
    for (name, eq, src) in PAPER {
        let derived = d
            .item(name)
            .unwrap_or_else(|| panic!("no item {name}"))
            .expr;
        let paper = parse(&mut d.ctx, &env, src).unwrap_or_else(|e| panic!("{eq}: {e}"));
        let proof = d.ctx.prove_equal(derived, paper, 500).unwrap();
        assert!(
            proof.holds(),
            "{name} is not {eq}:\n  first differing terms: {:?}\n  counterexample: {:?}\n  derived: {}",
            proof.first_terms,
            proof.counterexample.map(|c| c.to_string()),
            text(&d.ctx, derived)
        );
    }
}

#[test]
fn a_wrong_transcription_is_caught_with_a_counterexample() {
    // The proof must be able to fail: a misprinted coefficient is reported
    // with the differing term and a point where the two sides differ.
    let mut d = crate::tss();
    let env = nu_env(&d);
    let derived = d.item("θ_linear").unwrap().expr;
    let wrong = parse(&mut d.ctx, &env, "θ″ + 2 G̃ (θ′ + 1) + 4 θ − Q̃_θ").unwrap();
    let proof = d.ctx.prove_equal(derived, wrong, 50).unwrap();
    assert!(!proof.exact);
    assert_eq!(proof.residual, "−θ");
    assert!(proof.counterexample.is_some());
}

#[test]
fn every_proof_in_the_model_holds() {
    let d = crate::tss();
    assert!(
        d.proofs.len() >= 8,
        "the model proves (1.2), (1.3), (1.8), (2.1) and the Jacobi integral"
    );
    for p in &d.proofs {
        assert!(
            p.proof.holds(),
            "{} {:?}: residual {}",
            p.name,
            p.eq,
            p.proof.residual
        );
    }
}

#[test]
fn snapshots() {
    // Every model of `model/models/`, so that no checked-in snapshot goes
    // unreferenced and `cargo insta review` sees each of them.
    let mut settings = insta::Settings::clone_current();
    settings.set_snapshot_path(crate::root().join("tests/snapshots"));
    settings.set_prepend_module_to_snapshot(false);
    let mut asserted = 0;
    for path in tethys_model::model_paths(&crate::root()).unwrap_or_else(|e| panic!("{e}")) {
        let mut d = tethys_model::run_file(&crate::root().join(&path), &path)
            .unwrap_or_else(|e| panic!("{e}"));
        // A shipped model reads everything it declares, as a user's model
        // should: a declaration never read is warned of.
        assert!(d.warnings.is_empty(), "{path}: {:?}", d.warnings);
        settings.bind(|| {
            for (name, contents) in tethys_model::render::snapshots(&mut d) {
                insta::assert_snapshot!(name, contents);
                asserted += 1;
            }
        });
    }
    let on_disk = std::fs::read_dir(crate::root().join("tests/snapshots"))
        .unwrap()
        .filter(|f| {
            f.as_ref()
                .is_ok_and(|f| f.path().extension().is_some_and(|x| x == "snap"))
        })
        .count();
    assert_eq!(asserted, on_disk, "every snapshot file is asserted");
}

#[test]
fn every_presentation_is_proved_and_fits() {
    // The presentation form of every item of every model is proved equal to
    // its canonical form, and no report block is longer than GitLab renders.
    for path in tethys_model::model_paths(&crate::root()).unwrap_or_else(|e| panic!("{e}")) {
        let mut d = tethys_model::run_file(&crate::root().join(&path), &path)
            .unwrap_or_else(|e| panic!("{e}"));
        for it in d.items.clone() {
            let p = d.ctx.present(it.expr);
            assert!(p.proved, "{path}: {} is not proved equal", it.name);
        }
    }
    let report = std::fs::read_to_string(crate::root().join("docs/derivation.md")).unwrap();
    for block in report.split("```math\n").skip(1) {
        let block = block.split("\n```").next().unwrap();
        assert!(block.len() <= tethys_model::render::MAX_BLOCK, "{block}");
    }
}

#[test]
fn an_equation_preserving_edit_leaves_snapshots_identical() {
    // Comments, blank lines and a reordered parameter list change the model
    // file but not its equations, so every snapshot must stay byte-identical.
    let path = crate::root().join("model/models/tss.model");
    let src = std::fs::read_to_string(&path).unwrap();
    let edited = src
        .replace(
            "parameters m ρ f h e μ₂\n",
            "# An added comment.\n\nparameters μ₂ e h f ρ m\n",
        )
        .replace("model tss\n", "model tss\n# Another comment.\n");
    assert_ne!(edited, src);
    let mut a = tethys_model::run_source("tss.model", &src).unwrap();
    let mut b = tethys_model::run_source("tss.model", &edited).unwrap();
    assert_eq!(
        tethys_model::render::snapshots(&mut a),
        tethys_model::render::snapshots(&mut b)
    );
}

#[test]
fn snapshots_and_section_together_are_each_alone() {
    // `cargo xtask derive` renders both in one pass that prints each item's
    // LaTeX once; each alone must give the same text.
    let path = crate::root().join("model/models/tss.model");
    let src = std::fs::read_to_string(&path).unwrap();
    let mut a = tethys_model::run_source("tss.model", &src).unwrap();
    let mut b = tethys_model::run_source("tss.model", &src).unwrap();
    let together = tethys_model::render::snapshots_and_section(&mut a);
    let alone = (
        tethys_model::render::snapshots(&mut b),
        tethys_model::render::report_section(&mut b),
    );
    assert_eq!(together, alone);
}

#[test]
fn a_changed_term_changes_exactly_its_snapshots() {
    // Doubling the potential changes V and the equations derived from it,
    // but not the kinetic energy's first-principles proof.
    let path = crate::root().join("model/models/tss.model");
    let src = std::fs::read_to_string(&path).unwrap();
    let edited = src.replace("let V = −f m/R (1", "let V = −2 f m/R (1");
    assert_ne!(edited, src);
    let mut a = tethys_model::run_source("tss.model", &src).unwrap();
    let mut b = tethys_model::run_source("tss.model", &edited).unwrap();
    let sa = tethys_model::render::snapshots(&mut a);
    let sb = tethys_model::render::snapshots(&mut b);
    let changed: Vec<&str> = sa
        .iter()
        .zip(&sb)
        .filter(|(x, y)| x.1 != y.1)
        .map(|(x, _)| x.0.as_str())
        .collect();
    assert!(changed.contains(&"tss__energies"), "{changed:?}");
    assert!(changed.contains(&"tss__lagrange_equations"), "{changed:?}");
    let failed: Vec<&str> = b
        .proofs
        .iter()
        .filter(|p| !p.proof.holds())
        .map(|p| p.name.as_str())
        .collect();
    assert!(
        failed.contains(&"θ_reduced"),
        "the paper's (1.8) no longer holds: {failed:?}"
    );
    assert!(!failed.contains(&"T_first"), "{failed:?}");
}
