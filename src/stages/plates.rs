//! `plates`: replace every disk of a prepared sample by a rigid plate of
//! `length` aligned touching disks (thesis p3 §4.1, fig. 3b). Each plate is
//! inscribed in the disk it replaces — members of radius R/k along a
//! diameter — so no new overlap is created; its orientation is drawn
//! uniformly within ±`orientation_range` degrees of horizontal from the
//! scene's ChaCha stream. The sample is left at rest for `compress`.

use crate::budget::{Budgeted, Need};
use crate::check;
use crate::model::{ContactStore, Particles, Scene};
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Result};
use nalgebra::Vector2;
use rand::RngExt;
use serde::{Deserialize, Serialize};

fn d_length() -> u32 {
    3
}
fn d_range() -> f64 {
    30.0
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlatesParams {
    /// Disks per plate, k ≥ 1 (the thesis needs ≥ 3 for layered growth;
    /// 1 keeps the disks and only makes each a one-member clump).
    #[serde(default = "d_length")]
    pub length: u32,
    /// Half-range of plate angles about horizontal, degrees, in [0, 90].
    #[serde(default = "d_range")]
    pub orientation_range: f64,
}

impl PlatesParams {
    pub fn validate(&self) -> Result<()> {
        if self.length < 1 {
            bail!("`length` = {} must be ≥ 1", self.length);
        }
        check::finite("orientation_range", self.orientation_range)?;
        if !(0.0..=90.0).contains(&self.orientation_range) {
            bail!(
                "`orientation_range` = {}° is out of range [0°, 90°]",
                self.orientation_range
            );
        }
        Ok(())
    }
}

pub fn run(input: &Scene, p: &PlatesParams, tel: &mut TelemetryWriter) -> Result<Scene> {
    if !input.clumps.is_empty() {
        bail!("the input sample already has clumps; `plates` replaces plain disks");
    }
    let mut rng = input.rng.generator();
    let src = &input.particles;
    let k = p.length as usize;
    let mut out = Particles::default();
    let mut groups = Vec::with_capacity(src.len());
    let mut angles = Vec::with_capacity(src.len());
    for i in 0..src.len() {
        let theta = (2.0 * rng.random::<f64>() - 1.0) * p.orientation_range.to_radians();
        let dir = Vector2::new(theta.cos(), theta.sin());
        let r = src.radius[i] / k as f64;
        let mut g = Vec::with_capacity(k);
        for m in 0..k {
            let off = (2.0 * m as f64 - (k as f64 - 1.0)) * r;
            let id = out.len() as u32;
            g.push(id);
            out.push(
                id,
                src.pos[i] + off * dir,
                Vector2::zeros(),
                0.0,
                r,
                src.density[i],
                src.kind[i],
            );
            let last = out.len() - 1;
            out.fixed[last] = src.fixed[i];
        }
        groups.push(g);
        angles.push(theta);
    }
    let mut s = input.clone();
    s.particles = out;
    s.contacts = ContactStore::default();
    s.clumps.clear();
    s.add_clumps(groups);
    s.rng = crate::model::RngState::capture(&rng);
    let (mean, max) = angles
        .iter()
        .fold((0.0, 0.0_f64), |(m, x), a| (m + a.abs(), x.max(a.abs())));
    tel.event(
        s.step,
        "plates",
        serde_json::json!({
            "plates": s.clumps.len(),
            "members": s.particles.len(),
            "mean_abs_angle_deg": (mean / angles.len().max(1) as f64).to_degrees(),
            "max_abs_angle_deg": max.to_degrees(),
        }),
    )?;
    Ok(s)
}

impl Budgeted for PlatesParams {
    /// Every disk becomes `length` members; no stepping.
    fn need(&self, n: f64, _: Option<&Scene>) -> Need {
        Need::new(
            n * self.length as f64,
            "`length` × the input's disks",
            0.0,
            "none",
        )
    }
}

impl crate::model::integration::StageKnobs for PlatesParams {}
