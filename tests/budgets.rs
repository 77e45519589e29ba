//! Budgets before stepping (issue 11, item 3): params that would need
//! ≈ 10⁸ disks, billions of steps or 10⁵ threads are refused before any
//! stage steps, naming the stage, the keys, what it would need and the
//! limit; the override flags let a user who means it through.

mod common;

use common::{cli, names, stderr, stdout};

fn refused(args: &[&str]) -> String {
    let d = tempfile::tempdir().unwrap();
    let cache = d.path().join("cache");
    let mut a = args.to_vec();
    a.extend(["--cache", cache.to_str().unwrap()]);
    let o = cli(&a);
    assert!(!o.status.success(), "expected refusal for {args:?}");
    assert!(stdout(&o).is_empty(), "a stage ran: {}", stdout(&o));
    assert!(names(&cache.join("checkpoints")).is_empty());
    stderr(&o)
}

#[test]
fn huge_samples_and_step_counts_are_refused_before_stepping() {
    let oed = "pipeline/oedometer.toml";
    let e = refused(&[
        "run",
        oed,
        "--set",
        "prepare.width=1.0",
        "--set",
        "prepare.height=1.0",
    ]);
    assert!(
        e.contains("stage `prepare`") && e.contains("`width`") && e.contains("--max-particles"),
        "{e}"
    );
    let e = refused(&["run", oed, "--set", "prepare.expansion_stages=4294967295"]);
    assert!(
        e.contains("`expansion_stages`") && e.contains("--max-steps"),
        "{e}"
    );
    let e = refused(&[
        "run",
        oed,
        "--set",
        "prepare.steps_per_expansion=9200000000000000000",
    ]);
    assert!(e.contains("`steps_per_expansion`"), "{e}");
    // A later stage's size is checked before the first one runs.
    let e = refused(&[
        "run",
        "pipeline/plates.toml",
        "--set",
        "plates.length=100000",
    ]);
    assert!(
        e.contains("stage `plates`") && e.contains("`length`"),
        "{e}"
    );
    let e = refused(&[
        "run",
        "pipeline/du_nouy.toml",
        "--set",
        "du_nouy.disks=4000000000",
    ]);
    assert!(e.contains("`disks`"), "{e}");
    // Memory: the smoke sample (≈ 170 disks, ≈ 0.3 MiB) under 100 KiB,
    // both sizes in KiB (not "0 MiB").
    let e = refused(&["run", oed, "--max-memory", "100K"]);
    assert!(
        e.contains("--max-memory") && e.contains("334 KiB") && e.contains("limit of 100 KiB"),
        "{e}"
    );
    let e = refused(&["run", oed, "--threads", "100000"]);
    assert!(e.contains("--threads 100000"), "{e}");
}

#[test]
fn raised_limits_let_a_run_through() {
    let d = tempfile::tempdir().unwrap();
    let cache = d.path().join("cache");
    // The smoke prepare budget is 10 × 200 + 10⁵ steps: refused under
    // 10³, run with the limit raised.
    let c = cache.to_str().unwrap();
    let o = cli(&[
        "run",
        "pipeline/oedometer.toml",
        "--max-steps",
        "1e3",
        "--cache",
        c,
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--max-steps"), "{}", stderr(&o));
    let o = cli(&[
        "run",
        "pipeline/oedometer.toml",
        "--until",
        "prepare",
        "--max-steps",
        "1e9",
        "--cache",
        c,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}
