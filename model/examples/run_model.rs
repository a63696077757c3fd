//! Runs a model file and prints each proof: a quick look for model authors.
fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "model/models/tss.model".into());
    match tethys_model::run_file(std::path::Path::new(&path), &path) {
        Ok(d) => {
            for it in &d.items {
                println!(
                    "{} [{:?}] = {}",
                    it.name,
                    it.time,
                    tethys_derive::text(&d.ctx, it.expr)
                );
            }
            for p in &d.proofs {
                println!(
                    "PROOF {} {:?}: exact={} residual={} cx={:?} ({:?})",
                    p.name, p.eq, p.proof.exact, p.proof.residual, p.proof.counterexample, p.time
                );
            }
            println!("total {:?}", d.time);
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
