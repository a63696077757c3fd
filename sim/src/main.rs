//! `tethys-sim`: runs the emitted integrators on the deployment/retrieval cases of
//! Pascal, Djebli & El Bakkali (2001), sections 2–5.
//!
//! `simulate` integrates (1.8) for one case and writes a CSV; `paper` regenerates the
//! reproduction report (table, Fig. 2, the 20-orbit comparison, the check of (2.3) and
//! the time-domain six-coordinate study). The code lives in the `tethys_sim` library.

fn main() {
    tethys_sim::cli::main();
}
