//! A long grow or compress stage saves in-stage snapshots at its safe
//! points and continues from the last one (`stages::resume`): a run paused
//! again and again, on alternating thread counts, ends with the checkpoint
//! and the telemetry bytes of the run that was never interrupted; a damaged or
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

/// Run `pipeline` up to `stage` with no snapshots (the stages before the
/// one a test pauses: compress stages have safe points too).
fn run_until(pipeline: &Path, cache: &Path, sets: &[String], stage: &str) {
    let mut o = opts(cache, 1, SnapshotPolicy::never());
    o.until = Some(stage.into());
    o.sets = sets.to_vec();
    run_pipeline(pipeline, &o, |_| {}).unwrap();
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
    run_until(&pipeline(), &cache, &[], "settle");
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
    same_as_uninterrupted(&cache, &grow_id(&result), &whole_id, &whole_tel, pauses);
}

/// The paused run's checkpoint and telemetry are the uninterrupted run's,
/// and its spent snapshot is gone.
fn same_as_uninterrupted(cache: &Path, id: &str, whole_id: &str, whole_tel: &[u8], pauses: usize) {
    assert_eq!(id, whole_id, "checkpoint after {pauses} pauses");
    assert_eq!(
        Cache::new(cache).telemetry(whole_id).unwrap(),
        whole_tel,
        "telemetry bytes after {pauses} pauses"
    );
    assert!(snapshots(cache).is_empty(), "the spent snapshot is removed");
}

#[test]
fn a_damaged_or_foreign_snapshot_is_ignored_and_the_stage_starts_over() {
    let dir = tempfile::tempdir().unwrap();
    let (whole_id, whole_tel) = uninterrupted(dir.path());
    let cache = dir.path().join("damaged");
    run_until(&pipeline(), &cache, &[], "settle");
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
    run_until(&pipeline(), &other, &["grow.seed=2".into()], "settle");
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
    let o = common::cli(&["run", p, "--cache", c, "--quiet", "--until", "settle"]);
    assert_eq!(o.status.code(), Some(0), "{}", common::stderr(&o));
    let o = common::cli(&["run", p, "--cache", c, "--quiet", "--stop-after", "0"]);
    assert_eq!(o.status.code(), Some(7), "{}", common::stderr(&o));
    let err = common::stderr(&o);
    assert!(
        err.contains("stage `grow` paused") && err.contains("loop step 1000"),
        "{err}"
    );
    assert!(err.contains("run the same command again"), "{err}");
    // The stages before it are listed.
    assert!(
        common::stdout(&o).contains("settle hit"),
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

/// Pause `stage` of `pipeline` (with `sets`) at every safe point,
/// alternating 1 and 2 threads, after running the stages before it
/// (`before`) in one go; its checkpoint and telemetry must be those of the
/// uninterrupted run. Returns the number of pauses.
fn paused_again_and_again(pipeline: &Path, sets: &[String], before: &str, stage: &str) -> usize {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    let mut o = opts(&whole, 1, SnapshotPolicy::never());
    o.sets = sets.to_vec();
    o.until = Some(stage.into());
    let r = run_pipeline(pipeline, &o, |_| {}).unwrap();
    let id_of = |r: &[StageResult]| r.iter().find(|r| r.label == stage).unwrap().id.clone();
    let whole_id = id_of(&r);
    let whole_tel = Cache::new(&whole).telemetry(&whole_id).unwrap();

    let cache = dir.path().join("paused");
    run_until(pipeline, &cache, sets, before);
    let mut pauses = 0;
    let result = loop {
        let mut o = opts(&cache, 1 + pauses % 2, pause_now());
        o.sets = sets.to_vec();
        o.until = Some(stage.into());
        match run_pipeline(pipeline, &o, |_| {}) {
            Ok(r) => break r,
            Err(e) => {
                assert_eq!(kind(&e), Some(Kind::Paused), "{e:#}");
                let msg = format!("{e:#}");
                assert!(msg.contains(&format!("stage `{stage}` paused")), "{msg}");
                pauses += 1;
                assert!(pauses < 200, "the stage never finished");
            }
        }
    };
    same_as_uninterrupted(&cache, &id_of(&result), &whole_id, &whole_tel, pauses);
    pauses
}

#[test]
fn a_compress_stage_paused_across_its_load_levels_ends_as_the_uninterrupted_run() {
    // Six load levels; a safe point every 3000 steps: the pauses fall inside
    // levels and while the converged steps are being held.
    let p = common::root().join("pipeline/oedometer.toml");
    let sets = ["compress.telemetry_every=3000".to_string()];
    let pauses = paused_again_and_again(&p, &sets, "prepare", "compress");
    assert!(pauses >= 6, "only {pauses} pauses for six levels");
}

#[test]
fn a_compress_stage_with_agitated_hydrate_paused_ends_as_the_uninterrupted_run() {
    // The Mie list, the agitation's counter-based kicks and the servo all
    // continue exactly from a snapshot; a safe point every 100 steps, inside
    // the 200 converged steps the stage must hold, so a resumed run that
    // forgot how many it held would never finish.
    let p = common::root().join("pipeline/oedometer_hydrate.toml");
    let sets = ["early_relax.telemetry_every=100".to_string()];
    let pauses = paused_again_and_again(&p, &sets, "early_grow_4", "early_relax");
    assert!(pauses >= 3, "only {pauses} pauses");
}
