//! The loop of the sediment stages: [`crate::engine::stepping`] with
//! bond-break events, the scalar telemetry record every `every` steps and
//! a stop criterion — and the `cycle` stage, which runs that loop alone on
//! a given scene (PFC's `cycle N`, LAMMPS's `run N`): `steps` steps, or
//! until the unbalanced-force ratio is below `ufr_tolerance`, walls as the
//! input has them (a servo keeps servoing), telemetry as usual.

use crate::budget::{Budgeted, Need};
use crate::check;
use crate::engine::stepping::{self, Flow, Hooks, TimeStep};
use crate::engine::{time_step, StepStats, Workspace};
use crate::model::integration::{Integration, StageKnobs};
use crate::model::Scene;
use crate::stages::resume::InStage;
use crate::telemetry::{ScalarRecord, TelemetryWriter};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

fn d_every() -> u64 {
    1
}

/// Parameters of the `cycle` stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CycleParams {
    /// Steps to run (the budget when `ufr_tolerance` is given), ≥ 1.
    pub steps: u64,
    /// Stop as soon as the mean unbalanced-force ratio is below this
    /// (default: none, run all `steps`); not reaching it within `steps` is
    /// an error.
    #[serde(default)]
    pub ufr_tolerance: Option<f64>,
    /// Local damping α for this stage only (default: the scene's); the
    /// output keeps the input's.
    #[serde(default)]
    pub damping: Option<f64>,
    /// Time-step safety factor for this stage only (default: the scene's);
    /// the output keeps the input's.
    #[serde(default)]
    pub dt_safety: Option<f64>,
    /// Record telemetry every this many steps (default 1).
    #[serde(default = "d_every")]
    pub telemetry_every: u64,
}

impl CycleParams {
    pub fn validate(&self) -> Result<()> {
        if self.steps == 0 {
            bail!("`steps` = 0 must be ≥ 1");
        }
        if let Some(t) = self.ufr_tolerance {
            check::positive("ufr_tolerance", t)?;
        }
        check::stage_knobs(self.damping, self.dt_safety)?;
        if self.telemetry_every == 0 {
            bail!("`telemetry_every` = 0 must be ≥ 1");
        }
        Ok(())
    }
}

/// The `cycle` stage: step the input scene as it is. A long run saves
/// in-stage snapshots at its safe points and continues from the last one
/// (`stages::resume`).
pub fn run(
    input: &Scene,
    p: &CycleParams,
    tel: &mut TelemetryWriter,
    snapshots: &mut InStage,
) -> Result<Scene> {
    let mut scene = input.clone();
    let dt = time_step(&scene).context("cycle: no free particle to integrate")?;
    let mut from = 0;
    if let Some(r) = snapshots.resume() {
        r.check(&scene, 0)?;
        from = r.loop_steps;
        scene = r.scene;
        *tel = TelemetryWriter::replay(r.telemetry);
    }
    let tol = p.ufr_tolerance;
    let (steps, met) = cycle_resumable(
        &mut scene,
        dt,
        Resumable {
            from,
            snapshots,
            counters: Vec::new,
        },
        p.steps,
        p.telemetry_every,
        tel,
        |_, s| tol.is_some_and(|t| s.unbalanced_ratio() < t),
    )?;
    if let (Some(t), false) = (tol, met) {
        bail!(
            "cycle did not reach equilibrium: unbalanced-force ratio still ≥ `ufr_tolerance` = {t} after `steps` = {} steps",
            p.steps
        );
    }
    tel.event(
        scene.step,
        "cycled",
        serde_json::json!({"steps": steps, "equilibrium": met, "dt": dt}),
    )?;
    Ok(scene)
}

impl StageKnobs for CycleParams {
    fn integration(&self, _input: Option<&Scene>) -> Integration {
        Integration {
            damping: self.damping,
            dt_safety: self.dt_safety,
            ..Integration::default()
        }
    }
}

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
    let mut none = InStage::none();
    let plain = Resumable {
        from: 0,
        snapshots: &mut none,
        counters: Vec::new,
    };
    cycle_resumable(scene, dt, plain, max_steps, every, tel, done)
}

/// Where a resumable [`cycle`] starts and what its safe points save.
pub struct Resumable<'a, C> {
    /// Loop steps already taken (from a snapshot; 0 for a fresh start).
    pub from: u64,
    pub snapshots: &'a mut InStage,
    /// The caller's loop counters at a safe point (saved with the scene).
    pub counters: C,
}

/// [`cycle`] continued after `r.from` steps, saving in-stage snapshots at
/// its safe points (after each output record) through `r.snapshots`.
pub fn cycle_resumable<C: Fn() -> Vec<u64>>(
    scene: &mut Scene,
    dt: f64,
    r: Resumable<'_, C>,
    max_steps: u64,
    every: u64,
    tel: &mut TelemetryWriter,
    done: impl FnMut(&Scene, &StepStats) -> bool,
) -> Result<(u64, bool)> {
    let solid = scene.particles.solid_area();
    let mut hooks = CycleHooks {
        tel,
        done,
        solid,
        snapshots: r.snapshots,
        counters: r.counters,
    };
    let mut ws = if scene.surface_tensions().is_empty() {
        Workspace::default()
    } else {
        hydrate_workspace()
    };
    stepping::run_from(
        r.from,
        scene,
        &mut ws,
        &mut hooks,
        TimeStep::Fixed(dt),
        max_steps,
        every,
    )
}

/// Verlet skins (in smallest radii) of the stages that step hydrate in
/// sediment without growing it (compress, cycle): speed only, the forces
/// do not depend on the lists. Without growth only motion spends the Mie
/// list's budget, so a thinner skin than the grow stage's 2 pays: on the
/// oedometer study's relaxed and loaded samples at r_min/15 (17 754
/// particles, `clathrate bench --only skins`) 0.5 and 1 listed 16 Mie
/// pairs per disk against 26 at 2 and 2, rebuilt the Mie list every ≈ 100
/// steps, and stepped 1.2–1.3× faster on one and two threads; 0.25 rebuilt
/// every 30 steps and lost again.
pub const HYDRATE_MIE_SKIN: f64 = 0.5;
pub const HYDRATE_CONTACT_SKIN: f64 = 1.0;

/// The workspace of [`cycle`] for a scene with hydrate.
pub fn hydrate_workspace() -> Workspace {
    Workspace::with_skins(HYDRATE_MIE_SKIN, HYDRATE_CONTACT_SKIN)
}

/// The slots of [`cycle`].
struct CycleHooks<'a, F, C> {
    tel: &'a mut TelemetryWriter,
    done: F,
    solid: f64,
    snapshots: &'a mut InStage,
    counters: C,
}

impl<F: FnMut(&Scene, &StepStats) -> bool, C: Fn() -> Vec<u64>> Hooks for CycleHooks<'_, F, C> {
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

    fn safe_point(&mut self, scene: &Scene, k: u64) -> Result<()> {
        self.snapshots
            .safe_point(k, &self.counters, scene, self.tel)
    }
}

impl Budgeted for CycleParams {
    fn need(&self, n: f64, _: Option<&Scene>) -> Need {
        Need::keeps(n, self.steps as f64, "`steps`")
    }
}
