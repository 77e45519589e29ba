//! Two runs on one cache (issue 11, item 7): the per-key lock makes the
//! second wait for the first's stage and reuse it, so every stage is
//! computed once; a `figures` run beside them reads only complete results.

mod common;

use std::process::{Command, Stdio};

#[test]
fn concurrent_runs_compute_each_stage_once() {
    let d = tempfile::tempdir().unwrap();
    let cache = d.path().join("cache");
    let c = cache.to_str().unwrap().to_string();
    let spawn = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_clathrate"))
            .args(args)
            .current_dir(common::root())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let a = spawn(&["run", "pipeline/oedometer.toml", "--cache", &c]);
    let b = spawn(&["run", "pipeline/oedometer.toml", "--cache", &c]);
    let out = d.path().join("fig");
    let f = spawn(&[
        "figures",
        "--only",
        "c-compress",
        "--cache",
        &c,
        "--out",
        out.to_str().unwrap(),
    ]);
    let (a, b, f) = (
        a.wait_with_output().unwrap(),
        b.wait_with_output().unwrap(),
        f.wait_with_output().unwrap(),
    );
    for o in [&a, &b, &f] {
        assert!(o.status.success(), "{}", common::stderr(o));
    }
    let lines = |o: &std::process::Output| -> Vec<Vec<String>> {
        common::stdout(o)
            .lines()
            .map(|l| l.split_whitespace().map(str::to_string).collect())
            .collect()
    };
    let (la, lb) = (lines(&a), lines(&b));
    assert_eq!(la.len(), 2, "{la:?}");
    for (x, y) in la.iter().zip(&lb) {
        assert_eq!(x[0], y[0]);
        assert_eq!(x[2], y[2], "both runs end at the same checkpoint");
    }
    // Across the three processes each stage was computed once: two
    // checkpoints in the cache, and at most one of the two runs missed
    // each stage (the figures run may have been the one).
    assert_eq!(common::names(&cache.join("checkpoints")).len(), 2);
    for k in 0..2 {
        let misses = [&la[k], &lb[k]].iter().filter(|l| l[1] == "miss").count();
        assert!(misses <= 1, "stage {} computed {misses} times", la[k][0]);
    }
    assert!(common::names(&out)
        .iter()
        .any(|n| n.starts_with("c-compress")));
}
