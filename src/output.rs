//! Lines for standard output that survive a closed stdout, and warnings
//! for standard error that survive a full or closed stderr.
//!
//! `clathrate run … | head -1` closes the pipe after one line. Printing with
//! `println!` would then panic (exit 101, a backtrace) and the remaining
//! stages would never run; here the first failed write is remembered and
//! every later line dropped, so the work goes on, the cache is filled and
//! the command exits with its own status (`diff` still exits 1 when the
//! checkpoints differ).

use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};

static CLOSED: AtomicBool = AtomicBool::new(false);

/// Write one line to stdout, unless stdout has been found closed.
pub fn line(args: std::fmt::Arguments) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{args}").and_then(|_| out.flush()) {
        CLOSED.store(true, Ordering::Relaxed);
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            warn_line(format_args!(
                "warning: cannot write to stdout ({e}); output dropped, work continues"
            ));
        }
    }
}

/// Write one line to stderr; a failed write (stderr on a full device, or
/// closed) is dropped — `eprintln!` would panic and abort the work for the
/// sake of a warning.
pub fn warn_line(args: std::fmt::Arguments) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{args}").and_then(|_| err.flush());
}

/// Whether a write to stdout has failed (the reader went away).
pub fn closed() -> bool {
    CLOSED.load(Ordering::Relaxed)
}

/// `println!` that survives a closed stdout (see [`line`]).
#[macro_export]
macro_rules! say {
    () => {
        $crate::output::line(format_args!(""))
    };
    ($($arg:tt)*) => {
        $crate::output::line(format_args!($($arg)*))
    };
}

/// `eprintln!` that survives a full or closed stderr (see [`warn_line`]).
#[macro_export]
macro_rules! warn {
    ($($arg:tt)*) => {
        $crate::output::warn_line(format_args!($($arg)*))
    };
}
