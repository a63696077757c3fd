//! The drift check of the committed report: `docs/paper/` holds exactly what
//! `cargo xtask paper` builds now, to the precision each number is printed with.

use std::path::Path;

#[test]
fn the_committed_report_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(tethys_sim::paper::DOCS_DIR);
    if let Err(e) = tethys_sim::paper::check(&dir) {
        panic!("{e:#}");
    }
}
