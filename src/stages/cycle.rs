//! The loop of the sediment stages: [`crate::engine::stepping`] with
//! bond-break events, the scalar telemetry record every `every` steps and
//! a stop criterion.

use crate::engine::stepping::{self, Flow, Hooks, TimeStep};
use crate::engine::{StepStats, Workspace};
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
/// returned as an error (the caller writes no checkpoint). The loop is
/// [`stepping::run`] with bond-break events at the end of each step and the
/// scalar record as output.
pub fn cycle(
    scene: &mut Scene,
    dt: f64,
    max_steps: u64,
    every: u64,
    tel: &mut TelemetryWriter,
    done: impl FnMut(&Scene, &StepStats) -> bool,
) -> Result<(u64, bool)> {
    let solid = scene.particles.solid_area();
    let mut hooks = CycleHooks { tel, done, solid };
    stepping::run(
        scene,
        &mut Workspace::default(),
        &mut hooks,
        TimeStep::Fixed(dt),
        max_steps,
        every,
    )
}

/// The slots of [`cycle`].
struct CycleHooks<'a, F> {
    tel: &'a mut TelemetryWriter,
    done: F,
    solid: f64,
}

impl<F: FnMut(&Scene, &StepStats) -> bool> Hooks for CycleHooks<'_, F> {
    fn end_of_step(
        &mut self,
        scene: &mut Scene,
        _ws: &Workspace,
        stats: &StepStats,
        _k: u64,
        _dt: f64,
    ) -> Result<Flow> {
        report_bond_breaks(self.tel, scene.step, stats)?;
        Ok(if (self.done)(scene, stats) {
            Flow::Stop
        } else {
            Flow::Continue
        })
    }

    fn output(&mut self, scene: &Scene, stats: &StepStats, _k: u64, _dt: f64) -> Result<()> {
        self.tel.scalars(&record(scene, self.solid, stats))
    }
}
