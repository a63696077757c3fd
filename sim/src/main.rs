//! Runs the emitted integrators.
fn main() {}
