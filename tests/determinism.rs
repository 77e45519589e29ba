//! Byte-identical results: the same smoke pipeline from empty caches gives
//! the same checkpoint ids, telemetry bytes and figure bytes — on a rerun
//! with another thread count (1 and 2), and when compress restarts from the
//! cached prepare. (A rerun with the same thread count is compared, faster,
//! in `mie_and_agitation.rs`.)

mod common;

use common::{cli, tree};

/// (relative path, bytes) of every file in a folder.
type Files = Vec<(String, Vec<u8>)>;

/// Run `clathrate figures` (which runs the oedometer pipeline) into fresh
/// cache and figure folders; returns (cache files, figure files).
fn figures_run(threads: &str) -> (Files, Files) {
    let dir = tempfile::tempdir().unwrap();
    let (cache, out) = (dir.path().join("cache"), dir.path().join("figures"));
    let o = cli(&[
        "figures",
        "--scale",
        "smoke",
        "--threads",
        threads,
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "figures failed: {}", common::stderr(&o));
    (tree(&cache), tree(&out))
}

#[test]
fn rerun_with_another_thread_count_gives_identical_bytes() {
    let a = figures_run("1");
    let c = figures_run("2");
    assert!(
        a.0.len() >= 6,
        "expected checkpoints, telemetry and run records"
    );
    assert!(a.1.iter().any(|(n, _)| n == "c-compress.png"));
    let names = |v: &Files| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&a.0), names(&c.0), "cache file names differ");
    assert_eq!(names(&a.1), names(&c.1), "figure file names differ");
    for (f, g) in a.0.iter().zip(&c.0).chain(a.1.iter().zip(&c.1)) {
        assert!(f.1 == g.1, "{} differs between 1 and 2 threads", f.0);
    }
}

#[test]
fn restart_from_cached_prepare_equals_one_go() {
    let one = tempfile::tempdir().unwrap();
    let two = tempfile::tempdir().unwrap();
    let whole = common::run(&common::oedometer(), one.path(), None, &[], None);
    // Second cache: prepare alone, then the whole pipeline reusing it (in a
    // separate process, so nothing in memory carries over).
    let first = common::run(&common::oedometer(), two.path(), None, &[], Some("prepare"));
    assert_eq!(first.len(), 1);
    let o = cli(&[
        "run",
        "pipeline/oedometer.toml",
        "--cache",
        two.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let lines = common::stdout(&o);
    let l: Vec<&str> = lines.lines().collect();
    assert_eq!(l[0], format!("prepare hit {}", whole[0].id));
    assert_eq!(l[1], format!("compress miss {}", whole[1].id));
    assert_eq!(tree(one.path()), tree(two.path()));
}

#[test]
fn changing_a_later_stage_reruns_only_that_stage() {
    let dir = tempfile::tempdir().unwrap();
    let a = common::run(&common::oedometer(), dir.path(), None, &[], None);
    let b = common::run(
        &common::oedometer(),
        dir.path(),
        None,
        &["compress.stress=8e4"],
        None,
    );
    assert!(b[0].hit && b[0].id == a[0].id, "prepare must be reused");
    assert!(!b[1].hit && b[1].id != a[1].id, "compress must rerun");
    let c = common::run(&common::oedometer(), dir.path(), None, &[], None);
    assert!(c.iter().all(|r| r.hit), "original params are still cached");
    // A prepare change invalidates both stages.
    let d = common::run(
        &common::oedometer(),
        dir.path(),
        None,
        &["prepare.seed=99"],
        Some("prepare"),
    );
    assert!(!d[0].hit && d[0].id != a[0].id);
}

#[test]
fn telemetry_has_both_channels_in_step_order() {
    let dir = tempfile::tempdir().unwrap();
    let r = common::run(&common::oedometer(), dir.path(), None, &[], None);
    let bytes = std::fs::read(
        dir.path()
            .join("telemetry")
            .join(format!("{}.mcap", r[1].id)),
    )
    .unwrap();
    let scalars = clathrate::telemetry::read_scalars(&bytes).unwrap();
    let events = clathrate::telemetry::read_events(&bytes).unwrap();
    assert!(scalars.len() > 100);
    assert!(scalars.windows(2).all(|w| w[0].step < w[1].step));
    assert!(events.iter().any(|e| e["event"] == "converged"));
    // The summary must list both channels and schemas for standard readers.
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("summary section");
    let mut topics: Vec<String> = summary.channels.values().map(|c| c.topic.clone()).collect();
    topics.sort();
    assert_eq!(topics, vec!["/clathrate/events", "/clathrate/scalars"]);
    assert_eq!(summary.schemas.len(), 2);
}
