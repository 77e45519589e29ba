//! The stepping loop every stage shares: step, record telemetry every
//! `every` steps, stop when the stage's criterion holds.

use crate::engine::{step, StepStats, Workspace};
use crate::model::Scene;
use crate::telemetry::{ScalarRecord, TelemetryWriter};
use anyhow::Result;

/// Telemetry record of the state after a step.
pub fn record(scene: &Scene, solid_area: f64, s: &StepStats) -> ScalarRecord {
    let porosity = 1.0 - solid_area / scene.box_area();
    ScalarRecord {
        step: scene.step,
        time: scene.time,
        kinetic_energy: s.kinetic_energy,
        unbalanced_ratio: s.unbalanced_ratio(),
        stress_left: s.wall_stress[0],
        stress_right: s.wall_stress[1],
        stress_bottom: s.wall_stress[2],
        stress_top: s.wall_stress[3],
        porosity,
        void_ratio: porosity / (1.0 - porosity),
        pair_contacts: s.pair_contacts,
        wall_contacts: s.wall_contacts,
    }
}

/// A `bond_break` event per bond that broke in the step.
pub fn report_bond_breaks(tel: &mut TelemetryWriter, step: u64, stats: &StepStats) -> Result<()> {
    for (i, j, mode) in &stats.bond_breaks {
        tel.event(
            step,
            "bond_break",
            serde_json::json!({"i": i, "j": j, "mode": format!("{mode:?}")}),
        )?;
    }
    Ok(())
}

/// Run up to `max_steps` steps; stop early once `done` returns true.
/// Returns the steps taken and whether `done` was met. An instability is
/// returned as an error (the caller writes no checkpoint).
pub fn cycle(
    scene: &mut Scene,
    dt: f64,
    max_steps: u64,
    every: u64,
    tel: &mut TelemetryWriter,
    mut done: impl FnMut(&Scene, &StepStats) -> bool,
) -> Result<(u64, bool)> {
    let mut ws = Workspace::default();
    let solid = scene.particles.solid_area();
    for k in 1..=max_steps {
        let stats = step(scene, &mut ws, dt)?;
        report_bond_breaks(tel, scene.step, &stats)?;
        let finished = done(scene, &stats);
        if k % every == 0 || finished || k == max_steps {
            tel.scalars(&record(scene, solid, &stats))?;
        }
        if finished {
            return Ok((k, true));
        }
    }
    Ok((max_steps, false))
}
