//! The `melting` experiment (issue 18): the smoke pipelines (the kicks and
//! the rescaling thermostat) record one run per agitation and seed, the
//! phase measures order the states as a crystal-like, a fluid and an
//! evaporating drop, the bytes do not depend on the thread count, and bad
//! parameters are refused with the key named.

mod common;

use clathrate::experiments::melting::{MeltingResult, TOPIC};
use clathrate::pipeline::Cache;
use clathrate::registry::StageParams;
use clathrate::telemetry::read_records;

fn results(file: &str, threads: usize) -> (Vec<MeltingResult>, Vec<(String, Vec<u8>)>) {
    let dir = tempfile::tempdir().unwrap();
    let path = common::root().join("pipeline").join(file);
    let r = common::run(&path, dir.path(), Some(threads), &[], None);
    let tel = Cache::new(dir.path()).telemetry(&r[0].id).unwrap();
    let recs = read_records(&tel, TOPIC).unwrap();
    (recs, common::tree(dir.path()))
}

#[test]
fn melting_orders_the_states_and_is_thread_count_independent() {
    orders_the_states("melting.toml");
}

/// Without local damping, vapour disks reach the box's walls with the
/// whole Maxwell tail; the walls must hold them (before they were as stiff
/// as a disk, a small disk at 0.5 well depths ran a radius into one).
#[test]
fn melting_under_rescaling_orders_the_states_and_is_thread_count_independent() {
    orders_the_states("melting_rescale.toml");
}

fn orders_the_states(file: &str) {
    let (recs, one) = results(file, 1);
    // Smoke: agitations 0.05, 0.4, 0.8 with one seed.
    let a: Vec<f64> = recs.iter().map(|r| r.agitation).collect();
    assert_eq!(a, [0.05, 0.4, 0.8]);
    let (cold, warm, hot) = (&recs[0], &recs[1], &recs[2]);
    eprintln!("{recs:#?}");
    // The warmer the ensemble, the further its disks move.
    assert!(cold.rms_displacement < warm.rms_displacement);
    assert!(warm.rms_displacement < hot.rms_displacement);
    assert!(cold.diffusion < warm.diffusion);
    // At 0.4 the drop holds together and flows; at 0.8 it evaporates.
    assert!(warm.fluid, "{warm:?}");
    assert!(warm.condensed_fraction >= 0.9);
    assert!(hot.condensed_fraction < warm.condensed_fraction);
    assert!(recs.iter().all(|r| (0.0..=1.0).contains(&r.psi6)));
    let (_, two) = results(file, 2);
    assert_eq!(one, two, "cache bytes on 1 and 2 threads");
}

#[test]
fn bad_melting_parameters_are_refused_naming_the_key() {
    let bad = |k: &str, v: toml::Value| {
        let mut t = toml::Table::new();
        t.insert(k.into(), v);
        let p = StageParams::parse("melting", t).unwrap();
        p.validate().unwrap_err().to_string()
    };
    assert!(bad("disks", toml::Value::Integer(2)).contains("`disks`"));
    assert!(bad("samples", toml::Value::Integer(2)).contains("`samples`"));
    let e = bad(
        "agitations",
        toml::Value::Array(vec![toml::Value::Float(-1.0)]),
    );
    assert!(e.contains("`agitations`"), "{e}");
    let mut t = toml::Table::new();
    t.insert("temperature".into(), toml::Value::Float(1.0));
    let e = format!("{:#}", StageParams::parse("melting", t).unwrap_err());
    assert!(e.contains("temperature"), "{e}");
}

#[test]
fn the_melting_figure_reruns_byte_identically() {
    let render = || {
        let d = tempfile::tempdir().unwrap();
        let (cache, out) = (d.path().join("cache"), d.path().join("fig"));
        let o = common::cli(&[
            "figures",
            "--scale",
            "smoke",
            "--only",
            "x-hydrate-melting",
            "--cache",
            cache.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", common::stderr(&o));
        common::tree(&out)
    };
    let (a, b) = (render(), render());
    let names: Vec<&str> = a.iter().map(|f| f.0.as_str()).collect();
    assert!(
        names.iter().any(|n| n.ends_with("x-hydrate-melting.png")),
        "{names:?}"
    );
    assert_eq!(a, b);
}
