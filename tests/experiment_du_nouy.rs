//! du Noüy ring experiment (thesis p2 §3.3) at smoke scale: the stage runs,
//! records every probe layer every step, agitation holds the liquid's
//! kinetic energy, and the measured surface energy has the right sign and
//! magnitude. The 3 % comparison with the input γ needs the full scale
//! (tens of thousands of steps; see the README), not a CI test.

use clathrate::experiments::du_nouy::{run, DuNouyParams, ProbeLayers, TOPIC};
use clathrate::telemetry::{read_records, TelemetryWriter};

#[test]
fn smoke_run_measures_a_downward_pull_of_the_right_size() {
    let p: DuNouyParams = toml::from_str(
        "disks = 300\nprobe_rows = 16\nbottom_layers = 4\nequilibrate_steps = 1500\npull_steps = 1600\nhold_steps = 3000",
    )
    .unwrap();
    p.validate().unwrap();
    let mut tel = TelemetryWriter::new("du_nouy").unwrap();
    let scene = run(&p, &mut tel).unwrap();
    let recs: Vec<ProbeLayers> = read_records(&tel.finish().unwrap(), TOPIC).unwrap();
    let hold: Vec<&ProbeLayers> = recs.iter().filter(|r| r.phase == "hold").collect();
    assert_eq!(hold.len(), 3000);
    assert!(hold
        .iter()
        .all(|r| r.attractive.len() == 16 && r.total.len() == 16));
    // Agitation holds the free disks near the target (γ_eff σ̄ units).
    let rm = 0.5 * p.r_min * (1.0 + p.size_ratio);
    let target = p.kinetic_energy * p.gamma * p.correction * 2.0 * rm;
    let ke = hold.iter().map(|r| r.kinetic_energy).sum::<f64>() / hold.len() as f64;
    assert!(
        ((ke - target) / target).abs() < 0.2,
        "kinetic energy {ke:e} vs target {target:e}"
    );
    // The liquid pulls the probe down: γ = F/2 positive and within a factor
    // two of the input (statistical error at this size is tens of %).
    let g = hold.iter().map(|r| r.surface_energy(4).0).sum::<f64>() / hold.len() as f64;
    assert!(g > 0.5 * p.gamma && g < 2.0 * p.gamma, "surface energy {g}");
    // Nothing was lost: every free disk is still in the box.
    let (w, h) = (scene.walls.width(), scene.walls.height());
    assert!(scene
        .particles
        .pos
        .iter()
        .all(|q| q.x > 0.0 && q.x < w && q.y > 0.0 && q.y < h));
}

#[test]
fn measured_surface_energy_is_proportional_to_the_correction() {
    // Forces, stiffnesses and the agitation target all scale with
    // γ·correction and the time step with its inverse square root, so the
    // trajectory is the same and the probe forces scale exactly: the
    // premise of calibrating the correction (pipeline/du_nouy.toml).
    let run_with = |correction: f64| -> Vec<f64> {
        let p: DuNouyParams = toml::from_str(&format!(
            "disks = 200\nprobe_rows = 12\nbottom_layers = 3\nkinetic_energy = 0.7\ncorrection = {correction}\nequilibrate_steps = 60\npull_steps = 40\npull_distance = 0.02\nhold_steps = 60"
        ))
        .unwrap();
        let mut tel = TelemetryWriter::new("du_nouy").unwrap();
        run(&p, &mut tel).unwrap();
        let recs: Vec<ProbeLayers> = read_records(&tel.finish().unwrap(), TOPIC).unwrap();
        recs.iter().map(|r| r.surface_energy(3).0).collect()
    };
    let (a, b) = (run_with(0.8), run_with(0.4));
    assert_eq!(a.len(), b.len());
    let scale = a.iter().map(|g| g.abs()).fold(0.0, f64::max);
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(
            (0.5 * x - y).abs() <= 1e-9 * scale,
            "record {k}: {x} at 0.8 vs {y} at 0.4"
        );
    }
}

#[test]
fn the_ring_under_rescaling_holds_the_liquid_at_its_target_without_kicks() {
    let p: DuNouyParams = toml::from_str(
        "disks = 300\nprobe_rows = 16\nbottom_layers = 4\nequilibrate_steps = 1500\npull_steps = 1600\nhold_steps = 1500\nthermostat = \"rescale\"",
    )
    .unwrap();
    p.validate().unwrap();
    let (s, _) = clathrate::experiments::du_nouy::build(&p).unwrap();
    assert!(s.agitations().next().is_none(), "no kicks under rescaling");
    assert!(s
        .fixes
        .iter()
        .any(|f| matches!(f, clathrate::model::Fix::Rescale(_))));
    let mut tel = TelemetryWriter::new("du_nouy").unwrap();
    run(&p, &mut tel).unwrap();
    let recs: Vec<ProbeLayers> = read_records(&tel.finish().unwrap(), TOPIC).unwrap();
    let hold: Vec<&ProbeLayers> = recs.iter().filter(|r| r.phase == "hold").collect();
    // The rescaling holds the free disks at the target (the kicks' test
    // above allows 20 %: their damping runs between kicks).
    let rm = 0.5 * p.r_min * (1.0 + p.size_ratio);
    let target = p.kinetic_energy * p.gamma * p.correction * 2.0 * rm;
    let ke = hold.iter().map(|r| r.kinetic_energy).sum::<f64>() / hold.len() as f64;
    assert!(
        ((ke - target) / target).abs() < 0.05,
        "kinetic energy {ke:e} vs target {target:e}"
    );
    let bad: DuNouyParams =
        toml::from_str("thermostat = \"rescale\"\nrescale_steps = 0.5").unwrap();
    let msg = format!("{:#}", bad.validate().unwrap_err());
    assert!(msg.contains("rescale_steps"), "{msg}");
}
