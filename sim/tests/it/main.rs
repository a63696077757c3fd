//! The one integration-test binary of `tethys-sim`: the binary on bad input
//! (`reject`), the drift check of the committed report (`report`), and `run`
//! on every kind of model, good and bad (`run`).

mod reject;
mod report;
mod run;
