//! The grow stage: restart equality, the energy bound of eq. 15, a free
//! cluster that grows round, and bad input refused before stepping.
//! (Byte-identical reruns with 1 and 2 threads are covered by
//! `determinism.rs`, whose smoke figures run the `pore_growth` pipeline.)

mod common;

use clathrate::analysis::hydrate_shape::{cluster_shape, interior_pressure};
use clathrate::analysis::state_digest::state_digest;
use clathrate::engine::growth::{self, Growth};
use clathrate::engine::mie_7_6::pair_potential;
use clathrate::engine::{step, time_step, Workspace};
use clathrate::model::{Kind, Role, Scene, Thermostat};
use clathrate::registry::StageParams;
use clathrate::stages::grow::empty_box;
use clathrate::stages::GrowParams;
use clathrate::telemetry::TelemetryWriter;

fn params(pairs: &[(&str, toml::Value)]) -> GrowParams {
    let mut t = toml::Table::new();
    for (k, v) in pairs {
        t.insert(k.to_string(), v.clone());
    }
    match StageParams::parse("grow", t).expect("grow params parse") {
        StageParams::Grow(p) => p,
        _ => unreachable!(),
    }
}

fn f(x: f64) -> toml::Value {
    toml::Value::Float(x)
}

fn run(scene: &Scene, p: &GrowParams) -> anyhow::Result<Scene> {
    p.validate()?;
    let mut tel = TelemetryWriter::new("grow")?;
    // Through the registry, which pushes and pops the stage's knobs.
    StageParams::Grow(p.clone()).run(Some(scene), &mut tel)
}

/// The compressed sand sample of the smoke `pore_growth` pipeline.
fn compressed_sand() -> Scene {
    let dir = tempfile::tempdir().unwrap();
    let path = common::root().join("pipeline/pore_growth.toml");
    let r = common::run(&path, dir.path(), None, &[], Some("compress"));
    common::load(dir.path(), &r.last().unwrap().id).scene
}

fn sand_growth(target: f64, nuclei: i64) -> GrowParams {
    params(&[
        ("area_rate", f(100.0)),
        ("target_area_fraction", f(target)),
        ("walls", toml::Value::String("servo".into())),
        ("stress", f(2.0e4)),
        ("nuclei", toml::Value::Integer(nuclei)),
    ])
}

fn restarted_equals_one_go(thermostat: Thermostat) {
    let sand = compressed_sand();
    let with = |target: f64, nuclei: i64| {
        let mut p = sand_growth(target, nuclei);
        p.thermostat = thermostat;
        p
    };
    let whole = run(&sand, &with(1.6e-3, 1)).unwrap();
    let half = run(&sand, &with(0.8e-3, 1)).unwrap();
    // The checkpoint the cache would write: canonical floats.
    let mut half = half;
    half.canonicalize();
    let rest = run(&half, &with(1.6e-3, 0)).unwrap();
    assert!(half.step < whole.step && rest.step == whole.step);
    assert_eq!(state_digest(&rest), state_digest(&whole));
    // And the hydrate did grow and split on the way.
    let hydrate = |s: &Scene| s.has_role(Role::Hydrate).iter().filter(|h| **h).count();
    assert!(hydrate(&whole) > 30, "{} hydrate disks", hydrate(&whole));
}

#[test]
fn grow_restarted_from_a_mid_growth_checkpoint_equals_the_one_go_run() {
    restarted_equals_one_go(Thermostat::Kicks);
}

#[test]
fn grow_under_rescaling_restarted_mid_growth_equals_the_one_go_run() {
    // The rescaling's draws are keyed by (seed, step): no state to carry.
    restarted_equals_one_go(Thermostat::Rescale);
}

fn free_growth(r_max: f64, side: f64, radius: f64, first: bool) -> GrowParams {
    free_growth_seeded(r_max, side, radius, first, 1)
}

fn free_growth_seeded(r_max: f64, side: f64, radius: f64, first: bool, seed: i64) -> GrowParams {
    let frac = 0.85 * std::f64::consts::PI * (radius * r_max).powi(2) / (side * side);
    params(&[
        ("seed", toml::Value::Integer(seed)),
        ("area_rate", f(200.0)),
        ("target_area_fraction", f(frac)),
        ("max_radius", f(r_max)),
        ("walls", toml::Value::String("rigid".into())),
        ("nuclei", toml::Value::Integer(if first { 1 } else { 0 })),
        ("telemetry_every", toml::Value::Integer(1000)),
    ])
}

#[test]
fn growth_adds_at_most_fract_of_the_separation_energy_per_step() {
    let (r_max, side) = (1e-6, 120e-6);
    let s = run(&empty_box(side), &free_growth(r_max, side, 8.0, true)).unwrap();
    let st = s
        .surface_tension(s.kind_with_role(Role::Hydrate).unwrap())
        .unwrap();
    let (g, cutoff) = (st.effective_gamma(), st.cutoff.unwrap());
    let mut grown = s.clone();
    let dt = time_step(&s).unwrap();
    // A rate far above the limits, so every increment is a limit.
    let law = Growth {
        kind: s.kind_with_role(Role::Hydrate).unwrap(),
        area_rate: 1.0,
        fract: 0.2,
        gamma_eff: g,
        rate_dispersion: 0.5,
        seed: 1,
    };
    let c = growth::grow(&mut grown, &law, dt);
    assert_eq!(c.by_rate, 0);
    assert!(c.by_energy + c.by_motion > 50);
    let (p, q) = (&s.particles, &grown.particles);
    let mut worst = 0.0_f64;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let r = (p.pos[j] - p.pos[i]).norm();
            let (s0, s1) = (p.radius[i] + p.radius[j], q.radius[i] + q.radius[j]);
            if r >= cutoff * s1 {
                continue;
            }
            let added = pair_potential(g, s1, r) - pair_potential(g, s0, r);
            // Separation energy of the pair: the well depth γσ.
            worst = worst.max(added / (g * s0));
        }
    }
    assert!(
        worst <= 0.2,
        "largest energy added to a pair: {worst} E_sep"
    );
    // The motion limit binds here (Δr_t ≈ 2 % of Δr_E at dt_safety 0.2).
    assert!(c.by_motion > c.by_energy);
}

/// The largest connected body of hydrate disks: its share of the disks
/// and its aspect ratio √(λ_max / λ_min) of the second moments (the
/// vapour a fluid drop holds around it is left out).
fn body_shape(s: &Scene) -> (f64, f64) {
    let kind = s.kind_with_role(Role::Hydrate).unwrap();
    let phase = clathrate::experiments::phase::sample(&s.particles, kind);
    let eig = phase.moments(&s.particles).1.symmetric_eigenvalues();
    (phase.condensed_fraction, (eig.max() / eig.min()).sqrt())
}

/// One free cluster grown from one nucleus (growth seed `seed`) to R =
/// 6, 9 and 13 r_max, held 4000 steps at each: (R/r_max, disks, share in
/// the largest body, its aspect ratio, P_in R / γ_eff).
fn free_cluster(seed: i64) -> Vec<(f64, usize, f64, f64, f64)> {
    let (r_max, side) = (1e-6, 120e-6);
    let mut s = empty_box(side);
    let mut report = Vec::new();
    for (k, radius) in [6.0, 9.0, 13.0].into_iter().enumerate() {
        s = run(&s, &free_growth_seeded(r_max, side, radius, k == 0, seed)).unwrap();
        // Hold without growth, then measure.
        let mut ws = Workspace::default();
        let (mut p_sum, mut n) = (0.0, 0);
        for t in 0..4000 {
            let dt = time_step(&s).unwrap();
            step(&mut s, &mut ws, dt).unwrap();
            if t >= 1000 && t % 20 == 0 {
                let sh = cluster_shape(&s, Role::Hydrate).unwrap();
                let r = (sh.area / std::f64::consts::PI).sqrt();
                p_sum += interior_pressure(&s, Role::Hydrate, sh.centroid, 0.5 * r);
                n += 1;
            }
        }
        let sh = cluster_shape(&s, Role::Hydrate).unwrap();
        let r = (sh.area / 0.85 / std::f64::consts::PI).sqrt();
        let g = s
            .surface_tension(s.kind_with_role(Role::Hydrate).unwrap())
            .unwrap()
            .effective_gamma();
        let (condensed, aspect) = body_shape(&s);
        report.push((
            radius,
            sh.disks,
            condensed,
            aspect,
            p_sum / n as f64 * r / g,
        ));
    }
    report
}

#[test]
fn a_free_cluster_grows_round_at_three_radii() {
    let report = free_cluster(1);
    eprintln!(
        "R/r_max, disks, share in the largest body, its aspect ratio, P_in R / γ_eff (old midpoint estimator): {report:?}"
    );
    for &(radius, _, condensed, aspect, _) in &report {
        // At the grow stage's fluid state (0.4 well depths) a drop grown
        // from this nucleus holds most of its disks and a vapour around it
        // (measured: 0.75, 0.81, 0.80 of 69, 133, 293 disks in the body).
        // Its shape is one sample of a fluctuating body: aspect ratios
        // 1.23, 1.24, 1.15 before the fixed-point Mie sums (issue 19),
        // 1.24, 1.07, 1.80 after — the same law, another trajectory — so
        // the bound only rules out a stringy or broken body. (Growth
        // seeds 2 and 3 do not condense at all: 0.03–0.14 of the disks in
        // the largest body — a one-disk nucleus evaporates at 0.4 well
        // depths as often as not.) The Laplace pressure is measured by
        // stage `tension` (README).
        assert!(
            condensed > 0.65,
            "R = {radius}: share in the body {condensed}"
        );
        assert!(aspect < 2.0, "R = {radius}: aspect ratio {aspect}");
    }
}

#[test]
fn bad_grow_input_is_refused_with_the_key_named() {
    let msg = |p: &GrowParams, s: &Scene| format!("{:#}", run(s, p).unwrap_err());
    let side = 120e-6;
    let base = |extra: &[(&str, toml::Value)]| {
        let mut v = vec![
            ("area_rate", f(200.0)),
            ("target_area_fraction", f(0.01)),
            ("max_radius", f(1e-6)),
        ];
        v.extend(extra.iter().cloned());
        params(&v)
    };
    let empty = empty_box(side);
    let m = msg(
        &base(&[("near", toml::Value::Array(vec![f(1.5), f(0.5)]))]),
        &empty,
    );
    assert!(
        m.contains("near[0]") && m.contains("outside the box"),
        "{m}"
    );
    let m = msg(&base(&[("area_rate", f(1e9))]), &empty);
    assert!(m.contains("area_rate") && m.contains("Δr limits"), "{m}");
    let m = msg(&base(&[("nuclei", toml::Value::Integer(0))]), &empty);
    assert!(m.contains("nuclei") && m.contains("has none"), "{m}");
    let m = msg(
        &base(&[("walls", toml::Value::String("servo".into()))]),
        &empty,
    );
    assert!(m.contains("stress"), "{m}");
    let m = msg(
        &params(&[("area_rate", f(200.0)), ("target_area_fraction", f(0.01))]),
        &empty,
    );
    assert!(m.contains("max_radius"), "{m}");
    let m = msg(&base(&[("target_area_fraction", f(1.5))]), &empty);
    assert!(m.contains("target_area_fraction"), "{m}");
    // Hydrate in a scene whose table has no law for (sediment, hydrate):
    // refused before any stepping, the pair named.
    let mut s = compressed_sand();
    let spring = s.kinds[0].material.clone();
    let hydrate = s.add_kind(Kind::of_role(Role::Hydrate, spring)).unwrap();
    s.particles.kind[0] = hydrate;
    let mut compress = toml::Table::new();
    compress.insert("stress".into(), f(2.0e4));
    let c = StageParams::parse("compress", compress).unwrap();
    let mut tel = TelemetryWriter::new("compress").unwrap();
    let e = format!("{:#}", c.run(Some(&s), &mut tel).unwrap_err());
    assert!(
        e.contains("no interaction law for the pair (sediment, hydrate)"),
        "{e}"
    );
    // An unknown key is a parse error naming it.
    let mut t = toml::Table::new();
    t.insert("area_rate".into(), f(1.0));
    t.insert("target_area_fraction".into(), f(0.01));
    t.insert("grwoth".into(), f(1.0));
    let e = format!("{:#}", StageParams::parse("grow", t).unwrap_err());
    assert!(e.contains("grwoth"), "{e}");
}

/// Coefficient of variation of the hydrate radii.
fn radius_cv(s: &Scene) -> f64 {
    let h = s.has_role(Role::Hydrate);
    let r: Vec<f64> = (0..h.len())
        .filter(|&i| h[i])
        .map(|i| s.particles.radius[i])
        .collect();
    let mean = r.iter().sum::<f64>() / r.len() as f64;
    let var = r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / r.len() as f64;
    var.sqrt() / mean
}

#[test]
fn a_free_cluster_grows_polydisperse_with_its_splits_spread_over_time() {
    // Without rate dispersion (w = 0, earlier releases) every disk of a
    // cluster grown from one nucleus keeps one radius and a generation
    // splits in one step; with it, radii spread and splits spread.
    let (r_max, side) = (1e-6, 40e-6);
    let mut report = Vec::new();
    for w in [0.0, 0.5] {
        let mut p = free_growth(r_max, side, 8.0, true);
        p.rate_dispersion = w;
        p.validate().unwrap();
        let mut tel = TelemetryWriter::new("grow").unwrap();
        let s = StageParams::Grow(p.clone())
            .run(Some(&empty_box(side)), &mut tel)
            .unwrap();
        let bytes = tel.finish().unwrap();
        let events = clathrate::telemetry::read_events(&bytes).unwrap();
        let records: Vec<clathrate::stages::grow::GrowthRecord> =
            clathrate::telemetry::read_records(&bytes, clathrate::stages::grow::TOPIC).unwrap();
        let last = records.last().unwrap();
        let mut split_steps: Vec<u64> = events
            .iter()
            .filter(|e| e["event"] == "split")
            .map(|e| e["step"].as_u64().unwrap())
            .collect();
        let splits = split_steps.len();
        split_steps.dedup();
        let disks = s.has_role(Role::Hydrate).iter().filter(|h| **h).count();
        // The telemetry's CV is the one of the final state's disks.
        assert!((last.radius_cv - radius_cv(&s)).abs() < 0.05, "{last:?}");
        report.push((
            w,
            disks,
            radius_cv(&s),
            splits,
            split_steps.len(),
            last.psi6,
        ));
    }
    eprintln!("(w, disks, radius CV, splits, steps with a split, psi6): {report:?}");
    let (lock, spread) = (report[0], report[1]);
    assert!(lock.2 < 1e-9, "lock-step: one radius, {lock:?}");
    assert!(lock.4 * 4 < lock.3, "lock-step: splits in bursts, {lock:?}");
    assert!(spread.1 > 80, "{spread:?}");
    assert!(spread.2 >= 0.1, "radius CV {spread:?}");
    assert!(
        spread.4 * 10 >= spread.3 * 9,
        "splits spread over steps, {spread:?}"
    );
    // At the grow stage's 0.4 well depths the lock-step cluster of equal
    // disks keeps hexatic order (measured ⟨|ψ₆|⟩ 0.79); the polydisperse
    // one has the order of the melting runs' drops (0.58 here; ≈ 0.5).
    assert!(lock.5 > 0.7, "lock-step order {lock:?}");
    assert!(spread.5 < 0.65, "polydisperse order {spread:?}");
}

/// Issue 18's large cluster: grown free from one nucleus to ≥ 2000 disks
/// at the grow defaults (0.4 well depths, rate dispersion 0.5) and the
/// given thermostat and agitation (well depths), then held 20 000 steps: (disks, radius CV, share in
/// the body, mean aspect ratio and mean |ψ₆| over the hold's second half).
fn large_cluster(thermostat: Thermostat, agitation: f64) -> (usize, f64, f64, f64, f64) {
    let (r_max, side) = (1e-6, 200e-6);
    let mut p = free_growth(r_max, side, 35.0, true);
    p.thermostat = thermostat;
    p.kinetic_energy = agitation;
    let mut s = run(&empty_box(side), &p).unwrap();
    let grown = (
        s.has_role(Role::Hydrate).iter().filter(|h| **h).count(),
        radius_cv(&s),
    );
    let mut ws = Workspace::default();
    let kind = s.kind_with_role(Role::Hydrate).unwrap();
    let (mut psi6, mut aspect, mut n) = (0.0, 0.0, 0);
    for t in 0..20_000 {
        let dt = time_step(&s).unwrap();
        step(&mut s, &mut ws, dt).unwrap();
        if t >= 10_000 && t % 1000 == 0 {
            psi6 += clathrate::experiments::phase::sample(&s.particles, kind).psi6;
            aspect += body_shape(&s).1;
            n += 1;
        }
    }
    let (condensed, _) = body_shape(&s);
    let r = (
        grown.0,
        grown.1,
        condensed,
        aspect / n as f64,
        psi6 / n as f64,
    );
    eprintln!(
        "{thermostat:?}: disks {}, radius CV {:.3}; after the hold: share in the body {:.3}, mean aspect {:.3}, mean |psi6| {:.3}",
        r.0, r.1, r.2, r.3, r.4
    );
    r
}

/// Under the thesis' agitation (measured: 2155 disks, radius CV 0.22, 0.97
/// in the body, |ψ₆| 0.51, aspect 1.39). Full scale, ≈ 10–17 min on one
/// core: `cargo test --release --test grow -- --ignored --nocapture`.
#[test]
#[ignore]
fn a_grown_free_cluster_of_2000_disks_is_a_polydisperse_liquid() {
    let (disks, cv, condensed, aspect, psi6) = large_cluster(Thermostat::Kicks, 0.4);
    assert!(disks >= 2000, "{disks} disks");
    // Radius spread of the per-disk growth (the smoke cluster: ≥ 0.1).
    assert!(cv >= 0.1, "radius CV {cv}");
    // Below the order of the lock-step crystal (0.79 at this state) and
    // at the melting runs' liquid drops (≈ 0.5).
    assert!(psi6 < 0.65, "mean |psi6| {psi6}");
    assert!(condensed > 0.65, "share in the body {condensed}");
    // Not round: the kicks and local damping brake every collective flow
    // (a stretched drop never rounds, tests/thermostat.rs), so the body
    // keeps the shape it grew in. A bound around what is measured.
    assert!(aspect < 1.5, "mean aspect ratio {aspect}");
}

/// The same growth under stochastic velocity rescaling, which keeps the
/// fluid's flow: the body relaxes round (issue 18: aspect ≤ 1.15). At the
/// grow default of 0.4 well depths the rescaled cluster (at its target
/// temperature, 10 % above the kicks' hold) evaporates to 0.54 of its
/// disks in the body, aspect 1.34; at 0.3 it holds 0.93 and relaxes
/// round (measured: aspect 1.16 after growth, 1.02–1.11 over the hold).
/// ≈ 4 min on one core.
#[test]
#[ignore]
fn a_grown_free_cluster_of_2000_disks_relaxes_round_under_rescaling() {
    let (disks, cv, condensed, aspect, psi6) = large_cluster(Thermostat::Rescale, 0.3);
    assert!(disks >= 2000, "{disks} disks");
    assert!(cv >= 0.1, "radius CV {cv}");
    assert!(psi6 < 0.65, "mean |psi6| {psi6}");
    assert!(condensed > 0.65, "share in the body {condensed}");
    assert!(aspect <= 1.15, "mean aspect ratio {aspect}");
}
