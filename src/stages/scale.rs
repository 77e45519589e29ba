//! `scale`: the same granular sample with every length multiplied by
//! `factor` — the coarse and the fine sediment of p1-f4/p1-f5 and p2-f16
//! as one packing, not two packings drawn from the same seed (compression
//! is chaotic: a packing prepared at another size ends in other pores).
//!
//! Why the scaled state is an equilibrium again: in 2D the linear contact
//! springs are per unit depth (N/m), so at a fixed wall stress σ a contact
//! force is ∝ σL and its overlap F/k ∝ L — the overlaps keep their ratio
//! to the radii. Masses per unit depth go with L² and the critical time
//! step √(m/k) with L, so the equations of motion are the same in the
//! units (L, L/s → unchanged speeds, σ): positions, radii, wall positions
//! and extents scale with L; forces (the contact springs' memory) with L;
//! linear velocities and the servo's speed cap stay; angular velocities go
//! with 1/L. Only scenes whose physics has no length of its own scale this
//! way, so the stage refuses, by name, hydrate disks and their fixes (the
//! Mie law carries σ and γ), bonds, rigid clumps and gravity.

use crate::budget::{Budgeted, Need};
use crate::check;
use crate::model::{Fix, PairLaw, Role, Scene};
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

/// Parameters of the `scale` stage.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScaleParams {
    /// Length factor, 1e-3 ≤ factor ≤ 1e3 (1 = the input unchanged).
    pub factor: f64,
}

impl ScaleParams {
    pub fn validate(&self) -> Result<()> {
        check::in_range("factor", self.factor, 1e-3, 1e3)
    }
}

/// Why `scene` cannot be scaled, if it cannot.
fn refusal(scene: &Scene) -> Option<String> {
    if scene.settings.gravity.norm() != 0.0 {
        return Some("the scene has gravity, a length scale of its own".into());
    }
    if !scene.bonds.is_empty() {
        return Some(format!(
            "the scene has {} bonds (their strengths are not scaled)",
            scene.bonds.len()
        ));
    }
    if !scene.clumps.is_empty() {
        return Some(format!("the scene has {} rigid clumps", scene.clumps.len()));
    }
    let p = &scene.particles;
    if let Some(i) = (0..p.len()).find(|&i| scene.role_of(i) == Role::Hydrate) {
        return Some(format!(
            "particle {} is hydrate (the Mie law has a length and an energy of its own)",
            p.id[i]
        ));
    }
    if let Some(f) = scene.fixes.iter().find(|f| !matches!(f, Fix::Servo(_))) {
        return Some(format!("the scene has the fix `{}`", f.tag()));
    }
    let present = scene.kinds_present();
    for &a in &present {
        for &b in &present {
            if let Some(l) = scene.interactions.law(a, b) {
                if !matches!(l, PairLaw::LinearContact(_) | PairLaw::None(_)) {
                    return Some(format!(
                        "kinds `{}` and `{}` meet by the {} law",
                        scene.kind_name(a),
                        scene.kind_name(b),
                        l.name()
                    ));
                }
            }
        }
    }
    None
}

/// The input with every length times `factor` (module doc).
pub fn scaled(input: &Scene, factor: f64) -> Result<Scene> {
    if let Some(why) = refusal(input) {
        bail!("scale: cannot scale this scene: {why}");
    }
    let mut s = input.clone();
    let p = &mut s.particles;
    for q in &mut p.pos {
        *q *= factor;
    }
    for r in &mut p.radius {
        *r *= factor;
    }
    for w in &mut p.omega {
        *w /= factor;
    }
    for w in &mut s.walls.walls {
        w.position *= factor;
        if let Some([lo, hi]) = w.extent {
            w.extent = Some([lo * factor, hi * factor]);
        }
    }
    for c in &mut s.contacts.pairs {
        c.fs *= factor;
        c.fn_ *= factor;
    }
    for c in &mut s.contacts.walls {
        c.fs *= factor;
        c.fn_ *= factor;
    }
    Ok(s)
}

pub fn run(input: &Scene, p: &ScaleParams, tel: &mut TelemetryWriter) -> Result<Scene> {
    let out = scaled(input, p.factor)?;
    tel.event(
        out.step,
        "scaled",
        serde_json::json!({
            "factor": p.factor,
            "box_area_before": input.box_area(),
            "box_area_after": out.box_area(),
        }),
    )?;
    Ok(out)
}

impl Budgeted for ScaleParams {
    fn need(&self, n: f64, _: Option<&Scene>) -> Need {
        Need::keeps(n, 0.0, "none")
    }
}

impl crate::model::integration::StageKnobs for ScaleParams {}
