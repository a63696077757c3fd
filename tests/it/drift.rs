//! The checked-in generated code, snapshots and report are what
//! `cargo xtask derive` would write now.

#[test]
fn checked_in_outputs_are_up_to_date() {
    let root = crate::root();
    let (_, out) = xtask::render_all(&root).unwrap();
    if let Err(e) = out.apply(&root, xtask::write::Mode::Check) {
        panic!("{e:#}");
    }
}

#[test]
fn derive_is_deterministic() {
    let root = crate::root();
    let (_, a) = xtask::render_all(&root).unwrap();
    let (_, b) = xtask::render_all(&root).unwrap();
    assert_eq!(a.files(), b.files());
}
