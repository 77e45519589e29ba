//! The `cycle` stage (issue 11, item 14): a given scene stepped as it is,
//! N steps or until equilibrium, with telemetry — here an explicit head-on
//! collision of two equal disks, which before this stage could only be run
//! through `prepare`'s equilibration test.

mod common;

use clathrate::pipeline::Cache;
use std::path::Path;

const R: f64 = 1e-3;
const V0: f64 = 0.01;

fn pipeline(dir: &Path, half_distance: f64, cycle: &str) -> std::path::PathBuf {
    let text = format!(
        r#"name = "two_disks"

[[stage]]
name = "prepare"
[stage.params]
width = 1.0
height = 1.0
equilibrate = false
damping = 0.0
particles = [{{ x = {x0}, y = 0.5, r = {R}, vx = {v} }}, {{ x = {x1}, y = 0.5, r = {R}, vx = {mv} }}]
[stage.params.material]
kn = 1.0e6
ks = 1.0e6
friction = 0.0
density = 2650.0
[stage.params.wall]
kn = 1.0e6

[[stage]]
name = "cycle"
[stage.params]
{cycle}
"#,
        x0 = 0.5 - half_distance * R,
        x1 = 0.5 + half_distance * R,
        v = V0 / 2.0,
        mv = -V0 / 2.0,
    );
    let p = dir.join("two.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Undamped: the disks leave with their approach speed (e = 1 within 1 %),
/// and a rerun is a cache hit with identical checkpoint bytes.
#[test]
fn cycle_steps_an_explicit_collision_elastically() {
    let d = tempfile::tempdir().unwrap();
    // Gap 0.04 R closes in 0.04 R / V0 = 4 ms; contact lasts
    // t_c = π√(m_eff/k) ≈ 0.29 ms. dt = 0.05 √(m/k) ≈ 4.6 µs (≈ 63 steps
    // per contact), so 3000 steps ≈ 14 ms end well after the rebound.
    let p = pipeline(
        d.path(),
        1.02,
        "steps = 3000\ndt_safety = 0.05\ntelemetry_every = 100",
    );
    let cache = d.path().join("cache");
    let r = common::run(&p, &cache, None, &[], None);
    assert_eq!(r.len(), 2);
    let s = common::load(&cache, &r[1].id).scene;
    assert_eq!(s.step, 3000);
    // The stage's dt_safety is its own: the output keeps the input's.
    assert_eq!(s.settings.dt_safety, 0.2);
    let v_rel = s.particles.vel[1].x - s.particles.vel[0].x;
    assert!(
        (v_rel / V0 - 1.0).abs() < 0.01,
        "restitution {}",
        v_rel / V0
    );
    assert!(s.particles.vel[0].x < 0.0 && s.particles.vel[1].x > 0.0);
    let events =
        clathrate::telemetry::read_events(&Cache::new(&cache).telemetry(&r[1].id).unwrap())
            .unwrap();
    assert!(
        events.iter().any(|e| e.to_string().contains("cycled")),
        "{events:?}"
    );

    let again = common::run(&p, &cache, Some(2), &[], None);
    assert_eq!(again[1].id, r[1].id);
    assert!(again[1].hit);
}

/// An equilibrium the scene cannot reach within its steps is an error
/// naming the keys, and nothing is cached for the stage; bad values are
/// refused before stepping.
#[test]
fn cycle_refuses_missed_equilibrium_and_bad_values() {
    let d = tempfile::tempdir().unwrap();
    let cache = d.path().join("cache");
    // Two disks overlapping by 0.2 R: the contact force is all unbalanced
    // (ratio 1) for the 5 steps the budget allows (they part at step 9).
    let p = pipeline(d.path(), 0.9, "steps = 5\nufr_tolerance = 1e-6");
    let o = common::cli(&[
        "run",
        p.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ]);
    let e = common::stderr(&o);
    assert!(!o.status.success());
    assert!(
        e.contains("`ufr_tolerance` = 0.000001") && e.contains("`steps` = 5"),
        "{e}"
    );
    // Only the prepare checkpoint is cached.
    assert_eq!(common::names(&cache.join("checkpoints")).len(), 1);

    for (set, want) in [
        ("cycle.steps=0", "`steps` = 0"),
        ("cycle.damping=1.5", "`damping` = 1.5"),
        ("cycle.telemetry_every=0", "`telemetry_every` = 0"),
    ] {
        let p = pipeline(d.path(), 1.02, "steps = 5");
        let o = common::cli(&[
            "run",
            p.to_str().unwrap(),
            "--set",
            set,
            "--cache",
            d.path().join("c2").to_str().unwrap(),
        ]);
        assert!(!o.status.success());
        assert!(
            common::stderr(&o).contains(want),
            "{set}: {}",
            common::stderr(&o)
        );
    }
}
