//! Law: disk–disk and disk–wall linear springs with Coulomb friction
//! (Cundall & Strack 1979; PFC "linear model" with slip).
//!
//! Normal force F_n = k_n δ (δ = overlap, repulsive only, no tension).
//! Shear force is incremental: F_s ← F_s + k_s v_t Δt, with v_t the relative
//! tangential velocity of the contact points, then capped at |F_s| ≤ μ F_n.
//! Stiffnesses of the two bodies act in series, k = k₁k₂/(k₁+k₂); friction is
//! the smaller of the two coefficients.
//!
//! Sign convention (2D): n points from body i to body j, t = (−n_y, n_x);
//! `fs` is the tangential force on i along t, so the force on i is
//! F_i = −F_n n + F_s t and on j it is −F_i. The contact point lies in the
//! middle of the overlap δ, so the torque is (r_i − δ/2) F_s on i and
//! (r_j − δ/2) F_s on j (both same sign), which conserves angular momentum
//! exactly; the tangential velocity uses the same arms.

use super::laws::{Law, Pass, Reach};
use crate::model::{Kind, Material, Wall};
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

/// The law's parameters, the effective springs of one contact: for a pair
/// of kinds, by default the two kinds' own springs in series and the
/// smaller friction (`LinearContact::between`), stored in the interaction
/// table; for a wall contact, the kind's springs with the wall's.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearContact {
    pub kn: f64,
    pub ks: f64,
    pub friction: f64,
}

#[inline]
fn series(a: f64, b: f64) -> f64 {
    a * b / (a + b)
}

impl LinearContact {
    pub fn between(a: &Material, b: &Material) -> Self {
        LinearContact {
            kn: series(a.kn, b.kn),
            ks: series(a.ks, b.ks),
            friction: a.friction.min(b.friction),
        }
    }

    pub fn with_wall(a: &Material, w: &Wall) -> Self {
        LinearContact {
            kn: series(a.kn, w.kn),
            ks: series(a.ks, w.ks),
            friction: a.friction.min(w.friction),
        }
    }

    /// New (normal, shear) force of a contact with overlap `overlap` > 0,
    /// relative tangential velocity `vt`, previous shear force `fs_old`.
    #[inline]
    pub fn forces(&self, overlap: f64, vt: f64, dt: f64, fs_old: f64) -> (f64, f64) {
        let fn_ = self.kn * overlap;
        let fs = fs_old + self.ks * vt * dt;
        let cap = self.friction * fn_;
        let fs = if fs.abs() > cap { cap.copysign(fs) } else { fs };
        (fn_, fs)
    }
}

impl Law for LinearContact {
    fn name(&self) -> &'static str {
        "linear contact"
    }
    fn pass(&self) -> Pass {
        Pass::Contact
    }
    fn validate(&self, a: &Kind, b: &Kind, _: bool) -> Result<()> {
        let ok = |x: f64| x.is_finite() && x > 0.0;
        if !(ok(self.kn) && ok(self.ks) && self.friction.is_finite() && self.friction >= 0.0) {
            bail!(
                "linear contact of ({}, {}): kn = {}, ks = {} must be > 0 and friction = {} ≥ 0",
                a.name,
                b.name,
                self.kn,
                self.ks,
                self.friction
            );
        }
        Ok(())
    }
    /// The kind's own spring bounds the pair's (springs in series are
    /// softer than either), unless the pair was given stiffer springs.
    fn timestep_stiffness(&self, own: &Material, _: f64, _: f64) -> f64 {
        own.kn.max(own.ks).max(self.kn).max(self.ks)
    }
    fn timestep_stiffness_is_radius_free(&self) -> bool {
        true
    }
    fn reach(&self) -> Reach {
        Reach::Sigma(1.0)
    }
    #[inline]
    fn contact_forces(&self, overlap: f64, vt: f64, dt: f64, fs_old: f64) -> (f64, f64) {
        self.forces(overlap, vt, dt, fs_old)
    }
    fn describe(&self) -> String {
        format!(
            "linear contact (kn {:.4e} N/m, ks {:.4e} N/m, μ {})",
            self.kn, self.ks, self.friction
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(kn: f64, mu: f64) -> Material {
        Material {
            kn,
            ks: kn / 2.0,
            friction: mu,
            density: 1.0,
        }
    }

    #[test]
    fn springs_in_series_and_smaller_friction() {
        let s = LinearContact::between(&mat(2.0, 0.5), &mat(2.0, 0.3));
        assert_eq!(s.kn, 1.0);
        assert_eq!(s.ks, 0.5);
        assert_eq!(s.friction, 0.3);
    }

    #[test]
    fn shear_force_is_capped_by_coulomb() {
        let s = LinearContact {
            kn: 10.0,
            ks: 10.0,
            friction: 0.5,
        };
        // Small slip: elastic.
        let (fnn, fs) = s.forces(0.1, 0.01, 1.0, 0.0);
        assert_eq!(fnn, 1.0);
        assert!((fs - 0.1).abs() < 1e-15);
        // Large slip: capped at μ F_n with the slip's sign.
        let (_, fs) = s.forces(0.1, -1.0, 1.0, 0.0);
        assert_eq!(fs, -0.5);
    }
}
