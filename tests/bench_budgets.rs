//! `bench` is bounded like a stage (issue 22, B): sizes, steps and thread
//! counts out of range are named errors (exit 2) before any work, not a
//! panic, an abort or an unbounded run.

mod common;

use common::{cli, stderr};

fn refused(args: &[&str], names: &str) {
    let mut all = vec!["bench"];
    all.extend_from_slice(args);
    let o = cli(&all);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{all:?}: {e}");
    assert!(e.contains(names), "{all:?}: {e}");
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn out_of_range_benchmarks_are_refused_by_name() {
    refused(&["--only", "granular", "--sizes", "0"], "--sizes 0");
    refused(
        &["--only", "granular", "--sizes", "100000000000"],
        "--sizes 100000000000",
    );
    refused(&["--steps", "0"], "--steps 0");
    refused(
        &["--steps", "18446744073709551615"],
        "--steps 18446744073709551615",
    );
    refused(&["--threads", "0"], "--threads 0");
    refused(&["--threads", "100000"], "--threads 100000");
}
