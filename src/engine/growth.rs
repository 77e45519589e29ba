//! Hook *before forces*: hydrate disks expand (thesis p2 §2.5).
//!
//! Each step every growing disk expands by the smallest of
//!
//! - Δr_rate: the share of the prescribed hydrate area rate Q. All growing
//!   disks get the same increment (a uniform interface speed), so
//!   Σ 2π r_i Δr = Q Δt to first order;
//! - Δr_E, the energy limit (eq. 15): the overlap energy that growing can
//!   create in one step between two expanding disks in contact, ½ D (2Δr)²,
//!   is at most `fract` times their separation energy E_sep = γσ (the depth
//!   of the Mie well, |w(σ)|, with the corrected γ). With the overlap spring
//!   D = 4 · 42 γ/σ of `mie_7_6` this solves to
//!   Δr_E = √(fract E_sep / (2D)) = σ √(fract / 336),
//!   independent of γ. (The printed eq. 16 has σ³ under the root where
//!   dimensional consistency needs σ⁶; we use eq. 15 directly.) σ = 2r: the
//!   pair is two equal disks, as in the derivation;
//! - Δr_t, the motion limit (eq. 17): the distance the disk travels in one
//!   step when the overlap force D Δr_E accelerates it from rest,
//!   ½ (D Δr_E / m) Δt², with m = ρπr² — the expansion must not outrun
//!   the disk's own response.

use super::fixes::{FixReport, FixSlots};
use super::mie_7_6::OVERLAP_STIFFNESS_FACTOR;
use crate::model::{GrowthFix, KindId, Scene};
use std::f64::consts::PI;

/// Energy limit Δr_E for a disk of radius `r` (σ = 2r), m: from
/// fract · γσ = ½ D (2Δr_E)² with D = 168 γ/σ.
pub fn energy_limit(r: f64, fract: f64) -> f64 {
    let sigma = 2.0 * r;
    sigma * (fract / (2.0 * OVERLAP_STIFFNESS_FACTOR * 42.0)).sqrt()
}

/// Overlap spring D = 4 · 42 γ/σ of two disks of radius `r`, N/m.
pub fn overlap_stiffness(r: f64, gamma_eff: f64) -> f64 {
    OVERLAP_STIFFNESS_FACTOR * 42.0 * gamma_eff / (2.0 * r)
}

/// Motion limit Δr_t = ½ (D Δr_E / m) Δt² of eq. 17, m.
pub fn motion_limit(dr_e: f64, stiffness: f64, mass: f64, dt: f64) -> f64 {
    0.5 * stiffness * dr_e / mass * dt * dt
}

/// How one step's increments were set, and the area they added.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GrowthCounts {
    /// Increments set by the area rate (the limits were not reached).
    pub by_rate: u64,
    /// Increments cut to the energy limit Δr_E.
    pub by_energy: u64,
    /// Increments cut to the motion limit Δr_t.
    pub by_motion: u64,
    /// Hydrate area added, m² (per metre of depth: m³).
    pub area_added: f64,
}

impl GrowthCounts {
    pub fn add(&mut self, o: &GrowthCounts) {
        self.by_rate += o.by_rate;
        self.by_energy += o.by_energy;
        self.by_motion += o.by_motion;
        self.area_added += o.area_added;
    }
}

/// The growth law's parameters.
#[derive(Clone, Copy, Debug)]
pub struct Growth {
    pub kind: KindId,
    /// Hydrate area rate Q, m²/s (per metre of depth).
    pub area_rate: f64,
    /// Energy fraction of eq. 15 (thesis: 0.2).
    pub fract: f64,
    /// γ · correction, J/m².
    pub gamma_eff: f64,
}

/// Expand every free disk of `g.kind` by its increment for a step of `dt`.
/// Serial and in index order (the sums are reproducible; the pass is O(n)).
pub fn grow(scene: &mut Scene, g: &Growth, dt: f64) -> GrowthCounts {
    let p = &mut scene.particles;
    let growing = |i: usize| p.kind[i] == g.kind && !p.fixed[i] && p.clump[i].is_none();
    let perimeter: f64 = (0..p.len())
        .filter(|&i| growing(i))
        .map(|i| 2.0 * PI * p.radius[i])
        .sum();
    let mut c = GrowthCounts::default();
    if perimeter == 0.0 {
        return c;
    }
    let dr_rate = g.area_rate * dt / perimeter;
    for i in 0..p.len() {
        if !(p.kind[i] == g.kind && !p.fixed[i] && p.clump[i].is_none()) {
            continue;
        }
        let r = p.radius[i];
        let dr_e = energy_limit(r, g.fract);
        let m = p.density[i] * PI * r * r;
        let dr_t = motion_limit(dr_e, overlap_stiffness(r, g.gamma_eff), m, dt);
        let dr = if dr_rate <= dr_e.min(dr_t) {
            c.by_rate += 1;
            dr_rate
        } else if dr_e <= dr_t {
            c.by_energy += 1;
            dr_e
        } else {
            c.by_motion += 1;
            dr_t
        };
        p.radius[i] = r + dr;
        c.area_added += PI * ((r + dr) * (r + dr) - r * r);
    }
    c
}

/// The growth fix: the expansion before forces, the rate taken per box
/// area at this step.
impl FixSlots for GrowthFix {
    fn before_forces(
        &self,
        scene: &mut Scene,
        dt: f64,
        report: &mut FixReport,
    ) -> anyhow::Result<()> {
        let law = Growth {
            kind: self.kind,
            area_rate: self.area_rate * scene.box_area(),
            fract: self.fract,
            gamma_eff: self.gamma_eff,
        };
        report.growth = grow(scene, &law, dt);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn energy_limit_solves_eq_15() {
        // fract · γσ = ½ D (2Δr_E)² for any γ, r, fract.
        for &(r, gamma, fract) in &[(1e-6, 0.078, 0.2), (3e-3, 0.039, 0.05), (0.5, 1.0, 0.9)] {
            let dr = energy_limit(r, fract);
            let d = overlap_stiffness(r, gamma);
            let e_sep = gamma * 2.0 * r;
            let spring = 0.5 * d * (2.0 * dr) * (2.0 * dr);
            assert!(((spring - fract * e_sep) / (fract * e_sep)).abs() < 1e-12);
        }
        // fract = 0.2: Δr_E = 2r √(0.2/336) = 0.048795 r.
        assert!((energy_limit(1.0, 0.2) - 0.048_795).abs() < 1e-6);
    }

    #[test]
    fn motion_limit_is_the_distance_travelled_from_rest_in_one_step() {
        // x = ½ a Δt² with a = F/m, F = D Δr_E.
        let (dre, d, m, dt) = (2e-8, 5e6, 8e-10, 3e-9);
        let a = d * dre / m;
        assert!((motion_limit(dre, d, m, dt) - 0.5 * a * dt * dt).abs() < 1e-24);
    }
}
