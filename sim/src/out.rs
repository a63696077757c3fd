//! Standard output that a closed pipe does not break.
//!
//! `println!` panics when the reader has gone away (`tethys-sim run … | head -1`),
//! which would abort a run between writing one output file and the next. These
//! write the same text, treat a closed pipe as nothing left to say, so that
//! the run goes on to write every file it was asked for, and return any other
//! error for the caller to report.

use std::io::{ErrorKind, Write};

/// Writes `args` to standard output; a closed pipe is not an error.
pub(crate) fn print(args: std::fmt::Arguments<'_>) -> std::io::Result<()> {
    match std::io::stdout().lock().write_fmt(args) {
        Err(e) if e.kind() == ErrorKind::BrokenPipe => Ok(()),
        r => r,
    }
}

/// `print!` through [`print`]: an `io::Result`.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::out::print(format_args!($($arg)*))
    };
}

/// `println!` through [`print`]: an `io::Result`.
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::out::print(format_args!("{}\n", format_args!($($arg)*)))
    };
}
