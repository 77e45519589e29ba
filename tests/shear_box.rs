//! The direct shear box on the bonded plate sample: normal stress held
//! during shearing, a peak above the residual, and refusal of a shear rate
//! that breaks quasi-static conditions.

mod common;

use clathrate::stages::shear::{ShearRecord, TOPIC};
use clathrate::telemetry::{read_events, read_records};

fn shear_run(sets: &[&str]) -> (Vec<ShearRecord>, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let r = common::run(
        &common::root().join("pipeline/plates.toml"),
        dir.path(),
        None,
        sets,
        None,
    );
    let id = &r.last().unwrap().id;
    let bytes = std::fs::read(dir.path().join("telemetry").join(format!("{id}.mcap"))).unwrap();
    let result = read_events(&bytes)
        .unwrap()
        .into_iter()
        .find(|e| e["event"] == "shear_result")
        .unwrap();
    (
        read_records(&bytes, TOPIC).unwrap(),
        result["detail"].clone(),
    )
}

#[test]
fn shear_box_holds_normal_stress_and_finds_a_peak() {
    let (recs, result) = shear_run(&[]);
    let target = 1e5;
    let body = &recs[recs.len() / 20..];
    // Averaged over 500 steps (50 records) the platen stays within 2 %,
    // and on average within 1 %; single steps fluctuate a little more.
    let mean_dev = body
        .iter()
        .map(|r| ((r.normal_stress - target) / target).abs())
        .sum::<f64>()
        / body.len() as f64;
    assert!(mean_dev < 0.01, "mean normal-stress deviation {mean_dev}");
    for w in body.windows(50) {
        let m = w.iter().map(|r| r.normal_stress).sum::<f64>() / 50.0;
        assert!(
            ((m - target) / target).abs() < 0.02,
            "normal stress drifted to {m}"
        );
    }
    let peak = result["peak_shear_stress"].as_f64().unwrap();
    let residual = result["residual_shear_stress"].as_f64().unwrap();
    assert!(
        peak > residual && residual > 0.0,
        "peak {peak}, residual {residual}"
    );
    // Dense, bonded, frictional plates dilate while they shear.
    assert!(recs.last().unwrap().dilation > 0.0);
}

#[test]
fn vertical_shear_runs_on_the_turned_sample() {
    let (_, rh) = shear_run(&[]);
    let (v, rv) = shear_run(&["shear.direction=\"vertical\""]);
    assert!(!v.is_empty());
    let (ph, pv) = (
        rh["peak_shear_stress"].as_f64().unwrap(),
        rv["peak_shear_stress"].as_f64().unwrap(),
    );
    assert!(ph > 0.0 && pv > 0.0);
    assert!(ph != pv, "the fabric makes the two directions differ");
}

#[test]
fn too_fast_a_shear_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let o = common::cli(&[
        "run",
        "pipeline/plates.toml",
        "--cache",
        dir.path().to_str().unwrap(),
        "--set",
        "shear.displacement_per_step=1e-2",
    ]);
    assert!(!o.status.success());
    let e = common::stderr(&o);
    assert!(
        e.contains("inertial number") && e.contains("displacement_per_step"),
        "{e}"
    );
}

#[test]
fn sheared_checkpoint_can_be_inspected() {
    let dir = tempfile::tempdir().unwrap();
    let r = common::run(
        &common::root().join("pipeline/plates.toml"),
        dir.path(),
        None,
        &[],
        None,
    );
    let o = common::cli(&[
        "inspect",
        &r[4].id,
        "--json",
        "--cache",
        dir.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // Six walls (the split box); the normal stress on the platens is kept.
    let syy = v["summary"]["wall_stress"][2].as_f64().unwrap();
    assert!(syy > 0.5e5 && syy < 1.5e5, "σyy {syy}");
}
