//! `compress`: servo-controlled walls load the sample to a target stress,
//! oedometric (lateral walls fixed, top wall servo) or isotropic (top and
//! right walls servo, each with its own target), until every servo wall is
//! within `tolerance` of its target and the mean unbalanced-force ratio is
//! below `ufr_tolerance`, both for `hold_steps` consecutive steps.
//!
//! The servo stays installed in the output scene, so a later stage (growth,
//! shear) keeps holding the stress.

use super::cycle::{cycle_resumable, Resumable};
use super::resume::InStage;
use crate::budget::{Budgeted, Need};
use crate::check;
use crate::engine::time_step;
use crate::model::integration::{Integration, StageKnobs};
use crate::model::{walls, Scene, Servo};
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use std::cell::Cell;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CompressMode {
    Oedometric,
    Isotropic,
}

fn d_mode() -> CompressMode {
    CompressMode::Oedometric
}
fn d_tol() -> f64 {
    0.01
}
fn d_ufr() -> f64 {
    1e-3
}
fn d_gain() -> f64 {
    0.5
}
fn d_speed_fraction() -> f64 {
    0.002
}
fn d_max_steps() -> u64 {
    500_000
}
fn d_hold() -> u64 {
    200
}
fn d_increments() -> u32 {
    1
}
fn d_every() -> u64 {
    1
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompressParams {
    #[serde(default = "d_mode")]
    pub mode: CompressMode,
    /// Target vertical (top wall) stress, Pa.
    pub stress: f64,
    /// Number of load increments (oedometer-style staged loading): the
    /// targets rise geometrically from `initial_stress` to `stress`, each
    /// level converged before the next; every level is an event.
    #[serde(default = "d_increments")]
    pub load_increments: u32,
    /// First level of the staged loading, Pa (only with load_increments > 1).
    #[serde(default)]
    pub initial_stress: Option<f64>,
    /// Target horizontal (right wall) stress in isotropic mode, Pa;
    /// defaults to `stress`.
    #[serde(default)]
    pub stress_x: Option<f64>,
    /// Relative tolerance on each servo wall's stress, 0 < tol < 1.
    #[serde(default = "d_tol")]
    pub tolerance: f64,
    /// Upper bound on the mean unbalanced-force ratio at convergence.
    #[serde(default = "d_ufr")]
    pub ufr_tolerance: f64,
    /// Whole-sample balance at convergence: opposite walls' stresses
    /// (top–bottom; in isotropic mode also right–left) within this
    /// fraction of the target. Off by default. For samples with agitated
    /// hydrate, whose jitter keeps the unbalanced-force ratio high by
    /// design: with the ratio test off (a large `ufr_tolerance`), a fast
    /// platen reads its target while the load has not reached the far
    /// wall — this test waits until it has.
    #[serde(default)]
    pub balance_tolerance: Option<f64>,
    /// Servo relaxation factor α, 0 < α ≤ 1.
    #[serde(default = "d_gain")]
    pub gain: f64,
    /// Wall speed cap as the wall travel per step in units of the smallest
    /// radius (speed = fraction · r_min / Δt).
    #[serde(default = "d_speed_fraction")]
    pub max_wall_step: f64,
    /// Step budget; not converging within it is an error.
    #[serde(default = "d_max_steps")]
    pub max_steps: u64,
    /// Consecutive converged steps required.
    #[serde(default = "d_hold")]
    pub hold_steps: u64,
    /// Local damping α for this stage only (default: the scene's, 0.7 from
    /// `prepare`); the output keeps the input's (the runner pushes and pops
    /// it, `model::integration`).
    #[serde(default)]
    pub damping: Option<f64>,
    /// Time-step safety factor for this stage only (default: the scene's,
    /// 0.2); the output keeps the input's.
    #[serde(default)]
    pub dt_safety: Option<f64>,
    /// Density (mass) scaling for this stage: every particle's density is
    /// multiplied by this factor while compressing, so the time step grows
    /// by its square root; the output has the original densities. Valid for
    /// quasi-static loading only (check the porosity and stress against an
    /// unscaled run: figure perf-pareto). Not for rigid clumps.
    #[serde(default)]
    pub mass_scale: Option<f64>,
    #[serde(default = "d_every")]
    pub telemetry_every: u64,
}

impl CompressParams {
    pub fn validate(&self) -> Result<()> {
        check::positive("stress", self.stress)?;
        if let Some(s) = self.stress_x {
            check::positive("stress_x", s)?;
            if self.mode == CompressMode::Oedometric {
                bail!("`stress_x` is only used in mode = \"isotropic\"");
            }
        }
        if self.load_increments == 0 {
            bail!("`load_increments` = 0 must be ≥ 1");
        }
        match (self.initial_stress, self.load_increments) {
            (Some(s0), n) if n > 1 => {
                check::positive("initial_stress", s0)?;
                if s0 >= self.stress {
                    bail!(
                        "`initial_stress` = {s0} must be below `stress` = {}",
                        self.stress
                    );
                }
            }
            (None, n) if n > 1 => bail!("`load_increments` = {n} needs `initial_stress`"),
            (Some(_), _) => bail!("`initial_stress` is only used with `load_increments` > 1"),
            _ => {}
        }
        check::in_range("tolerance", self.tolerance, 1e-9, 1.0)?;
        check::positive("ufr_tolerance", self.ufr_tolerance)?;
        if let Some(b) = self.balance_tolerance {
            check::in_range("balance_tolerance", b, 1e-9, 1.0)?;
        }
        if !(self.gain > 0.0 && self.gain <= 1.0) {
            bail!("`gain` = {} is out of range (0, 1]", self.gain);
        }
        check::positive("max_wall_step", self.max_wall_step)?;
        check::stage_knobs(self.damping, self.dt_safety)?;
        if let Some(m) = self.mass_scale {
            check::in_range("mass_scale", m, 1e-6, 1e6 + 1.0)?;
        }
        if self.telemetry_every == 0 {
            bail!("`telemetry_every` = 0 must be ≥ 1");
        }
        if self.hold_steps == 0 {
            bail!("`hold_steps` = 0 must be ≥ 1");
        }
        Ok(())
    }

    /// Load factors of the levels (the last is 1).
    pub fn levels(&self) -> Vec<f64> {
        let n = self.load_increments;
        match self.initial_stress {
            Some(s0) if n > 1 => (0..n)
                .map(|k| (s0 / self.stress).powf(1.0 - k as f64 / (n - 1) as f64))
                .collect(),
            _ => vec![1.0],
        }
    }

    /// (wall index, final target stress) of each servo wall.
    pub fn servo_walls(&self) -> Vec<(usize, f64)> {
        match self.mode {
            CompressMode::Oedometric => vec![(walls::TOP, self.stress)],
            CompressMode::Isotropic => vec![
                (walls::TOP, self.stress),
                (walls::RIGHT, self.stress_x.unwrap_or(self.stress)),
            ],
        }
    }
}

/// Compress `input` (with this stage's knobs pushed by the runner);
/// `base` is the input as it came, without them.
/// A long run saves in-stage snapshots at its safe points — the scene, the
/// load level, the steps taken in it and the converged steps held so far —
/// and continues from the last one (`stages::resume`).
pub fn run(
    input: &Scene,
    base: &Scene,
    p: &CompressParams,
    tel: &mut TelemetryWriter,
    snapshots: &mut InStage,
) -> Result<Scene> {
    let mut scene = input.clone();
    // (level, loop steps in it, converged steps held) to continue from.
    let mut resumed = None;
    if let Some(r) = snapshots.resume() {
        r.check(&scene, 2)?;
        resumed = Some((r.counters[0] as usize, r.loop_steps, r.counters[1]));
        scene = r.scene;
        *tel = TelemetryWriter::replay(r.telemetry);
    }
    // From the input, so a resumed run steps and caps the walls alike.
    let dt = time_step(input).context("compress: no free particle to integrate")?;
    let r_min = input
        .particles
        .radius
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    let max_speed = p.max_wall_step * r_min / dt;
    // The servo stays in the output, and a later stage that keeps the
    // walls keeps its speed cap: that cap comes from the time step of the
    // input without this stage's knobs (dt_safety, mass_scale), so a
    // `--set compress.dt_safety=…` does not reach the later stage.
    let kept_speed =
        p.max_wall_step * r_min / time_step(base).context("compress: no free particle")?;
    let final_targets = p.servo_walls();
    let (tol, ufr_tol) = (p.tolerance, p.ufr_tolerance);
    for (level, factor) in p.levels().into_iter().enumerate() {
        let (from, held0) = match resumed {
            Some((l, _, _)) if level < l => continue,
            Some((l, k, h)) if level == l => (k, h),
            _ => (0, 0),
        };
        let servos: Vec<(usize, f64)> = final_targets
            .iter()
            .map(|&(w, t)| (w, t * factor))
            .collect();
        for &(w, target) in &servos {
            scene.set_servo(
                w,
                Some(Servo {
                    target_stress: target,
                    gain: p.gain,
                    max_speed,
                }),
            );
        }
        let held = Cell::new(held0);
        let resumable = Resumable {
            from,
            snapshots: &mut *snapshots,
            counters: || vec![level as u64, held.get()],
        };
        let (steps, ok) = cycle_resumable(
            &mut scene,
            dt,
            resumable,
            p.max_steps,
            p.telemetry_every,
            tel,
            |_, s| {
                let at_target = servos
                    .iter()
                    .all(|&(w, t)| ((s.wall_stress[w] - t) / t).abs() < tol);
                let balanced = p.balance_tolerance.is_none_or(|b| {
                    servos.iter().all(|&(w, t)| {
                        let opposite = if w == walls::TOP {
                            walls::BOTTOM
                        } else {
                            walls::LEFT
                        };
                        ((s.wall_stress[w] - s.wall_stress[opposite]) / t).abs() < b
                    })
                });
                held.set(if at_target && balanced && s.unbalanced_ratio() < ufr_tol {
                    held.get() + 1
                } else {
                    0
                });
                held.get() >= p.hold_steps
            },
        )?;
        if !ok {
            let w = &scene.walls.walls[walls::TOP];
            bail!(
                "compress did not converge at level {} ({:.6e} Pa) within max_steps = {} (top wall at {:.6e} m, tolerance {}): raise `max_steps` or `max_wall_step`",
                level + 1,
                servos[0].1,
                p.max_steps,
                w.position,
                p.tolerance
            );
        }
        tel.event(
            scene.step,
            "converged",
            serde_json::json!({
                "level": level + 1,
                "steps": steps,
                "stress_y": servos[0].1,
                "stress_x": servos.get(1).map(|s| s.1),
                "void_ratio": scene.void_ratio(),
                "porosity": scene.porosity(),
            }),
        )?;
    }
    for &(w, _) in &final_targets {
        if let Some(mut s) = scene.servo_of(w).cloned() {
            s.max_speed = kept_speed;
            scene.set_servo(w, Some(s));
        }
    }
    Ok(scene)
}

impl StageKnobs for CompressParams {
    fn integration(&self, _input: Option<&Scene>) -> Integration {
        Integration {
            damping: self.damping,
            dt_safety: self.dt_safety,
            mass_scale: self.mass_scale,
            ..Integration::default()
        }
    }
}

impl Budgeted for CompressParams {
    fn need(&self, n: f64, _: Option<&Scene>) -> Need {
        Need::keeps(
            n,
            self.max_steps as f64 * self.load_increments as f64,
            "`max_steps` × `load_increments`",
        )
    }
}
