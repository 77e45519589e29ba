//! A long grow stage saves in-stage snapshots at its safe points and
//! continues from the last one (`stages::resume`): a run paused again and
//! again, on alternating thread counts, ends with the checkpoint and the
//! telemetry bytes of the run that was never interrupted; a damaged or
//! foreign snapshot is ignored (the stage starts over, same result); the
//! CLI pauses with exit 7 and names the stage and the step.

mod common;

use clathrate::error::{kind, Kind};
use clathrate::pipeline::{run_pipeline, Cache, RunOptions, Scale, StageResult};
use clathrate::stages::resume::SnapshotPolicy;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The resolution cell at smoke scale: its grow stage runs ≈ 14 000 steps
/// with an output (a safe point) every 1000.
fn pipeline() -> PathBuf {
    common::root().join("pipeline/growth_resolution.toml")
}

fn opts(cache: &Path, threads: usize, policy: SnapshotPolicy) -> RunOptions {
    let mut o = RunOptions::new(cache, Scale::Smoke);
    o.threads = Some(threads);
    o.snapshots = policy;
    o
}

/// Save at every safe point and stop at the first one.
fn pause_now() -> SnapshotPolicy {
    SnapshotPolicy {
        every: Some(std::time::Duration::ZERO),
        stop_at: Some(Instant::now()),
    }
}

fn grow_id(results: &[StageResult]) -> String {
    results
        .iter()
        .find(|r| r.label == "grow")
        .unwrap()
        .id
        .clone()
}

fn snapshots(cache: &Path) -> Vec<PathBuf> {
    match std::fs::read_dir(cache.join("partial")) {
        Ok(rd) => rd.map(|e| e.unwrap().path()).collect(),
        Err(_) => Vec::new(),
    }
}

fn uninterrupted(dir: &Path) -> (String, Vec<u8>) {
    let cache = dir.join("whole");
    let r = run_pipeline(
        &pipeline(),
        &opts(&cache, 1, SnapshotPolicy::never()),
        |_| {},
    )
    .unwrap();
    let id = grow_id(&r);
    let tel = Cache::new(&cache).telemetry(&id).unwrap();
    (id, tel)
}

#[test]
fn a_grow_stage_paused_again_and_again_ends_as_the_uninterrupted_run() {
    let dir = tempfile::tempdir().unwrap();
    let (whole_id, whole_tel) = uninterrupted(dir.path());

    let cache = dir.path().join("paused");
    let mut pauses = 0;
    let result = loop {
        let threads = 1 + pauses % 2;
        match run_pipeline(&pipeline(), &opts(&cache, threads, pause_now()), |_| {}) {
            Ok(r) => break r,
            Err(e) => {
                assert_eq!(kind(&e), Some(Kind::Paused), "{e:#}");
                let msg = format!("{e:#}");
                assert!(msg.contains("stage `grow` paused"), "{msg}");
                assert!(
                    msg.contains(&format!("loop step {}", (pauses + 1) * 1000)),
                    "{msg}"
                );
                assert_eq!(snapshots(&cache).len(), 1, "one snapshot while paused");
                pauses += 1;
                assert!(pauses < 100, "the stage never finished");
            }
        }
    };
    assert!(
        pauses >= 5,
        "only {pauses} pauses: the test no longer interrupts the stage"
    );
    assert_eq!(
        grow_id(&result),
        whole_id,
        "checkpoint after {pauses} pauses"
    );
    assert_eq!(
        Cache::new(&cache).telemetry(&whole_id).unwrap(),
        whole_tel,
        "telemetry bytes after {pauses} pauses"
    );
    assert!(
        snapshots(&cache).is_empty(),
        "the spent snapshot is removed"
    );
}

#[test]
fn a_damaged_or_foreign_snapshot_is_ignored_and_the_stage_starts_over() {
    let dir = tempfile::tempdir().unwrap();
    let (whole_id, whole_tel) = uninterrupted(dir.path());
    let cache = dir.path().join("damaged");
    let paused = run_pipeline(&pipeline(), &opts(&cache, 1, pause_now()), |_| {});
    assert_eq!(kind(&paused.unwrap_err()), Some(Kind::Paused));
    let snap = snapshots(&cache).pop().unwrap();
    let good = std::fs::read(&snap).unwrap();

    // One flipped bit in the scene: the digest no longer matches.
    let mut bad = good.clone();
    let at = bad.len() / 2;
    bad[at] ^= 0x10;
    std::fs::write(&snap, &bad).unwrap();
    let r = run_pipeline(
        &pipeline(),
        &opts(&cache, 2, SnapshotPolicy::never()),
        |_| {},
    )
    .unwrap();
    assert_eq!(grow_id(&r), whole_id);
    assert_eq!(Cache::new(&cache).telemetry(&whole_id).unwrap(), whole_tel);

    // A valid snapshot of another stage run (another growth seed) under
    // this run's name: refused by its key, the stage starts over.
    let other = dir.path().join("other");
    let seed2 = {
        let mut o = opts(&other, 1, pause_now());
        o.sets = vec!["grow.seed=2".into()];
        o
    };
    assert!(run_pipeline(&pipeline(), &seed2, |_| {}).is_err());
    let foreign = snapshots(&other).pop().unwrap();
    let fresh = dir.path().join("fresh");
    std::fs::create_dir_all(fresh.join("partial")).unwrap();
    std::fs::copy(
        &foreign,
        fresh.join("partial").join(snap.file_name().unwrap()),
    )
    .unwrap();
    let r = run_pipeline(
        &pipeline(),
        &opts(&fresh, 1, SnapshotPolicy::never()),
        |_| {},
    )
    .unwrap();
    assert_eq!(grow_id(&r), whole_id);
    assert_eq!(Cache::new(&fresh).telemetry(&whole_id).unwrap(), whole_tel);

    // Truncated to less than its digest.
    std::fs::write(
        fresh.join("partial").join(snap.file_name().unwrap()),
        b"short",
    )
    .unwrap();
    let r = run_pipeline(
        &pipeline(),
        &opts(&fresh, 1, SnapshotPolicy::never()),
        |_| {},
    )
    .unwrap();
    assert_eq!(
        grow_id(&r),
        whole_id,
        "a hit, the snapshot beside it untouched"
    );
}

#[test]
fn the_cli_pauses_with_exit_7_and_refuses_a_negative_wall_time() {
    let dir = tempfile::tempdir().unwrap();
    let cache = dir.path().join("cache");
    let c = cache.to_str().unwrap();
    let p = pipeline();
    let p = p.to_str().unwrap();
    let o = common::cli(&["run", p, "--cache", c, "--quiet", "--stop-after", "0"]);
    assert_eq!(o.status.code(), Some(7), "{}", common::stderr(&o));
    let err = common::stderr(&o);
    assert!(
        err.contains("stage `grow` paused") && err.contains("loop step 1000"),
        "{err}"
    );
    assert!(err.contains("run the same command again"), "{err}");
    // The stages before it are stored and listed.
    assert!(
        common::stdout(&o).contains("settle miss"),
        "{}",
        common::stdout(&o)
    );

    // `status` says what the rerun will continue from.
    let o = common::cli(&["status", p, "--cache", c]);
    let out = common::stdout(&o);
    assert!(out.contains("in-stage snapshot at loop step 1000"), "{out}");

    let o = common::cli(&["run", p, "--cache", c, "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}", common::stderr(&o));
    assert!(common::stderr(&o).contains("continuing from the in-stage snapshot"));

    for bad in ["-1", "nan"] {
        let flag = format!("--stop-after={bad}");
        let o = common::cli(&["run", p, "--cache", c, &flag]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", common::stderr(&o));
        assert!(
            common::stderr(&o).contains("--stop-after"),
            "{}",
            common::stderr(&o)
        );
    }
}
