//! Prints the operation-count table of any emitted files, such as an older
//! revision's (`git show main:generated/src/emitted/tss.rs > old.rs`), to
//! compare the cost of two emitters: `cargo run -p xtask --example ops -- FILE…`.

fn main() -> anyhow::Result<()> {
    let mut files = Vec::new();
    for path in std::env::args().skip(1) {
        let src = std::fs::read_to_string(&path)?;
        let counts = xtask::ops::count_file(&src)?;
        files.push((path, counts));
    }
    print!("{}", xtask::ops::table("operation counts", &files));
    Ok(())
}
