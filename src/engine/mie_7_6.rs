//! Law: Mie 7-6 surface-tension potential between hydrate disks
//! (thesis article p2, eqs. 1, 12–14), with the 4× overlap spring of §2.5.
//!
//! For separated disks (r ≥ σ, σ = r₁ + r₂)
//!   w(r) = −A r⁻⁶ + B r⁻⁷,  A = 7γσ⁷,  B = 6Aσ/7,
//! which has its minimum at σ with w(σ) = −γσ (so two planar surfaces of a
//! close-packed array part with energy 2γσ per disk, eq. 8–9).
//! The force we use is the repulsive-positive F(r) = −dw/dr
//!   F(r) = −6A r⁻⁷ + 7B r⁻⁸
//! (the printed eq. 14 carries the opposite sign label: it gives dw/dr).
//! The stiffness is D(r) = d²w/dr² = −42A r⁻⁸ + 56B r⁻⁹, D(σ) = 42γ/σ.
//! For overlapping disks (r < σ) a linear spring of stiffness 4 D(σ) acts:
//! w = −γσ + ½·4D(σ)(r − σ)², F = 4D(σ)(σ − r), continuous at σ (F(σ) = 0).
//!
//! This file holds the pair law itself; the Mie interaction pass of the
//! engine (agitation, cutoff, neighbour lists) builds on it.

use super::laws::{Law, Pass, Reach};
use crate::model::{Kind, Material};
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

/// Constants of one pair for a surface energy γ (J/m²) and contact distance σ (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mie76 {
    pub gamma: f64,
    pub sigma: f64,
    pub a: f64,
    pub b: f64,
}

/// Stiffness multiplier of the overlap spring (thesis p2 §2.5).
pub const OVERLAP_STIFFNESS_FACTOR: f64 = 4.0;

impl Mie76 {
    pub fn new(gamma: f64, sigma: f64) -> Self {
        let a = 7.0 * gamma * sigma.powi(7);
        Mie76 {
            gamma,
            sigma,
            a,
            b: 6.0 * a * sigma / 7.0,
        }
    }

    /// Pure Mie potential w(r), J/m (per metre of depth).
    pub fn mie_potential(&self, r: f64) -> f64 {
        let i = 1.0 / r;
        let i6 = (i * i * i) * (i * i * i);
        -self.a * i6 + self.b * i6 * i
    }

    /// Pure Mie force F(r) = −dw/dr (positive = repulsive), N/m.
    pub fn mie_force(&self, r: f64) -> f64 {
        let i = 1.0 / r;
        let i7 = (i * i * i) * (i * i * i) * i;
        -6.0 * self.a * i7 + 7.0 * self.b * i7 * i
    }

    /// Pure Mie stiffness d²w/dr², N/m².
    pub fn mie_stiffness(&self, r: f64) -> f64 {
        let i = 1.0 / r;
        let i8 = (i * i) * (i * i) * (i * i) * (i * i);
        -42.0 * self.a * i8 + 56.0 * self.b * i8 * i
    }

    /// Stiffness at contact D(σ) = 42γ/σ.
    pub fn contact_stiffness(&self) -> f64 {
        42.0 * self.gamma / self.sigma
    }

    /// Stiffness of the overlap spring, 4 D(σ).
    pub fn overlap_stiffness(&self) -> f64 {
        OVERLAP_STIFFNESS_FACTOR * self.contact_stiffness()
    }

    /// The law used in the simulation: Mie for r ≥ σ, spring for r < σ.
    pub fn potential(&self, r: f64) -> f64 {
        if r >= self.sigma {
            self.mie_potential(r)
        } else {
            -self.gamma * self.sigma + 0.5 * self.overlap_stiffness() * (r - self.sigma).powi(2)
        }
    }

    pub fn force(&self, r: f64) -> f64 {
        if r >= self.sigma {
            self.mie_force(r)
        } else {
            self.overlap_stiffness() * (self.sigma - r)
        }
    }

    pub fn stiffness(&self, r: f64) -> f64 {
        if r >= self.sigma {
            self.mie_stiffness(r)
        } else {
            self.overlap_stiffness()
        }
    }
}

/// The law's parameters as the interaction table holds them (one entry per
/// surface-tensed kind, between the disks of that kind).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MieLaw {
    /// Input surface energy γ, J/m².
    pub gamma: f64,
    /// Correction on γ; the law uses γ · correction.
    pub correction: f64,
    /// Cutoff in σ; `None` = every pair.
    pub cutoff: Option<f64>,
}

impl Law for MieLaw {
    fn name(&self) -> &'static str {
        "Mie 7-6"
    }
    fn pass(&self) -> Pass {
        Pass::SurfaceTension
    }
    fn validate(&self, a: &Kind, b: &Kind, same: bool) -> Result<()> {
        if !same {
            bail!(
                "Mie 7-6 between different kinds ({}, {}) is not implemented: the Mie pass acts between disks of one kind",
                a.name,
                b.name
            );
        }
        if !(self.gamma.is_finite() && self.gamma > 0.0 && self.correction > 0.0) {
            bail!(
                "Mie 7-6 of {}: γ = {} and correction = {} must be > 0",
                a.name,
                self.gamma,
                self.correction
            );
        }
        if self.cutoff.is_some_and(|c| c.is_nan() || c < 1.0) {
            bail!(
                "Mie 7-6 of {}: cutoff {:?} σ must be ≥ 1 σ",
                a.name,
                self.cutoff
            );
        }
        Ok(())
    }
    /// The overlap spring 4·42γ/σ at the smallest σ the disk can form.
    fn timestep_stiffness(&self, _: &Material, r: f64, r_partner: f64) -> f64 {
        OVERLAP_STIFFNESS_FACTOR * 42.0 * (self.gamma * self.correction) / (r + r_partner)
    }
    fn reach(&self) -> Reach {
        self.cutoff.map_or(Reach::Unbounded, Reach::Sigma)
    }
    fn describe(&self) -> String {
        format!(
            "Mie 7-6 (γ {} J/m², correction {}, cutoff {})",
            self.gamma,
            self.correction,
            self.cutoff.map_or("none".to_string(), |c| format!("{c} σ"))
        )
    }
}

/// Fast form of the simulation law for the hot loop, with s = σ/r:
/// Mie force F = −6A r⁻⁷ + 7B r⁻⁸ = 42γ s⁷ (s − 1) for r ≥ σ, the overlap
/// spring 4·42γ/σ · (σ − r) for r < σ. Returns (F, separated), F positive
/// repulsive, `separated` true where the Mie (attractive) branch applies.
#[inline]
pub fn pair_force(gamma: f64, sigma: f64, r: f64) -> (f64, bool) {
    if r >= sigma {
        let s = sigma / r;
        let s2 = s * s;
        let s7 = s2 * s2 * s2 * s;
        (42.0 * gamma * s7 * (s - 1.0), true)
    } else {
        (
            OVERLAP_STIFFNESS_FACTOR * 42.0 * gamma / sigma * (sigma - r),
            false,
        )
    }
}

/// Vector-friendly form of the separated branch for the row kernel, on a
/// block of N pairs: F/r from r² with no square root and no division
/// (u = 1/r from [`inv_sqrt_lanes`], s = σu, F/r = 42γ s⁷ (s − 1) u);
/// `gamma42` = 42γ. Valid for r ≥ σ; agrees with [`pair_force`] to a few
/// ulp (tested). Each step is a loop over the lanes, so it vectorises.
#[inline(always)]
pub fn mie_force_over_r<const N: usize>(gamma42: f64, sigma: &[f64; N], r2: &[f64; N]) -> [f64; N] {
    let u = inv_sqrt_lanes(r2);
    let mut f = [0.0; N];
    for l in 0..N {
        let s = sigma[l] * u[l];
        let s2 = s * s;
        let s7 = s2 * s2 * s2 * s;
        f[l] = gamma42 * s7 * (s - 1.0) * u[l];
    }
    f
}

/// 1/√x for x > 0 (normal), to within 2 ulp (tested), from plain
/// multiplies and subtracts only: a bit-level first guess (relative error
/// < 3.5 %) and four Newton steps y ← y (3/2 − x/2 · y²), each squaring the
/// error (3.5e-2 → 1.8e-3 → 5e-6 → 4e-11 → rounding). Square root and
/// division are the slowest vector instructions (a Mie pair needed one of
/// each); these are among the fastest, and being ordinary IEEE operations
/// in a fixed order they give the same bits at every vector width and on
/// every machine.
#[inline(always)]
pub fn inv_sqrt_lanes<const N: usize>(x: &[f64; N]) -> [f64; N] {
    let (mut y, mut h) = ([0.0; N], [0.0; N]);
    for l in 0..N {
        y[l] = f64::from_bits(0x5FE6_EB50_C7B5_37A9 - (x[l].to_bits() >> 1));
        h[l] = 0.5 * x[l];
    }
    for _ in 0..3 {
        for l in 0..N {
            y[l] *= 1.5 - h[l] * y[l] * y[l];
        }
    }
    // The last step as a correction added to y rounds better.
    for l in 0..N {
        y[l] += y[l] * (0.5 - h[l] * y[l] * y[l]);
    }
    y
}

/// [`inv_sqrt_lanes`] of one number.
pub fn inv_sqrt(x: f64) -> f64 {
    inv_sqrt_lanes(&[x])[0]
}

/// Potential of the separated branch from u = 1/r (the row kernel's
/// [`inv_sqrt`]), J/m: −γσ(7 s⁶ − 6 s⁷), s = σu.
#[inline(always)]
pub fn mie_potential_from_inv_r(gamma: f64, sigma: f64, u: f64) -> f64 {
    let s = sigma * u;
    let s2 = s * s;
    let s6 = s2 * s2 * s2;
    -gamma * sigma * (7.0 * s6 - 6.0 * s6 * s)
}

/// Potential of the simulation law, J/m: −γσ(7 s⁶ − 6 s⁷) for r ≥ σ.
#[inline]
pub fn pair_potential(gamma: f64, sigma: f64, r: f64) -> f64 {
    if r >= sigma {
        let s = sigma / r;
        let s2 = s * s;
        let s6 = s2 * s2 * s2;
        -gamma * sigma * (7.0 * s6 - 6.0 * s6 * s)
    } else {
        -gamma * sigma + 0.5 * OVERLAP_STIFFNESS_FACTOR * 42.0 * gamma / sigma * (r - sigma).powi(2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_form_equals_definition() {
        for &(g, sg) in &[(0.039, 1.0), (1.0, 0.5), (0.078, 3e-6)] {
            let m = Mie76::new(g, sg);
            for k in 0..200 {
                let r = sg * (0.8 + 0.02 * k as f64);
                let (f, sep) = pair_force(g, sg, r);
                assert_eq!(sep, r >= sg);
                let scale = m.contact_stiffness() * sg;
                assert!((f - m.force(r)).abs() <= 1e-12 * scale, "force at r = {r}");
                assert!((pair_potential(g, sg, r) - m.potential(r)).abs() <= 1e-12 * g * sg);
            }
        }
    }

    #[test]
    fn inv_sqrt_is_within_two_ulp() {
        let mut worst = 0.0_f64;
        for k in 0..200_000 {
            // Spans the squared distances of disks from 1e-10 m to 1 m
            // and the far padding disk, with many mantissas.
            let x =
                10f64.powf(-20.0 + 20.0 * k as f64 / 200_000.0) * (1.0 + 1e-3 * (k % 997) as f64);
            let exact = 1.0 / x.sqrt();
            let ulp = exact - f64::from_bits(exact.to_bits() - 1);
            worst = worst.max((inv_sqrt(x) - exact).abs() / ulp);
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
    }

    #[test]
    fn fast_force_over_r_matches_the_law() {
        let (g, sg) = (0.078, 3e-6);
        for k in 0..500 {
            let r = sg * (1.0 + 0.01 * k as f64);
            let exact = pair_force(g, sg, r).0 / r;
            let fast = mie_force_over_r(42.0 * g, &[sg], &[r * r])[0];
            // F/r scales as 42γ/σ²; near σ, s − 1 cancels, so compare on that scale.
            assert!(
                (fast - exact).abs() <= 1e-13 * 42.0 * g / (sg * sg),
                "r = {r}"
            );
        }
    }

    #[test]
    fn minimum_at_sigma_with_depth_gamma_sigma() {
        let m = Mie76::new(0.039, 1.0);
        assert!((m.mie_potential(1.0) + 0.039).abs() < 1e-15);
        assert!(m.mie_force(1.0).abs() < 1e-15);
        assert!(m.mie_potential(0.999) > m.mie_potential(1.0));
        assert!(m.mie_potential(1.001) > m.mie_potential(1.0));
    }

    #[test]
    fn force_is_minus_derivative_and_stiffness_its_derivative() {
        let m = Mie76::new(0.039, 0.7);
        for &r in &[0.75, 0.9, 1.3] {
            let h = 1e-6;
            let dw = (m.mie_potential(r + h) - m.mie_potential(r - h)) / (2.0 * h);
            assert!((m.mie_force(r) + dw).abs() < 1e-8 * m.gamma);
            let df = (m.mie_force(r + h) - m.mie_force(r - h)) / (2.0 * h);
            assert!((m.mie_stiffness(r) + df).abs() < 1e-6 * m.contact_stiffness());
        }
        assert!((m.mie_stiffness(0.7) - m.contact_stiffness()).abs() < 1e-12);
    }

    #[test]
    fn force_and_potential_continuous_at_sigma() {
        let m = Mie76::new(0.039, 1.0);
        let e = 1e-12;
        assert!((m.force(1.0 - e) - m.force(1.0 + e)).abs() < 1e-9);
        assert!((m.potential(1.0 - e) - m.potential(1.0 + e)).abs() < 1e-12);
    }
}
