//! Contact bonds (PFC "contact bond", thesis p3 §4.1): a point bond at a
//! contact that carries tension and shear up to its strengths; once either
//! is exceeded it breaks for good and the pair is an ordinary frictional
//! contact again.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bond {
    /// Particle indices, i < j.
    pub i: u32,
    pub j: u32,
    /// Normal and shear stiffness, N/m.
    pub kn: f64,
    pub ks: f64,
    /// Tensile and shear strength (force per metre of depth), N/m.
    pub tensile_strength: f64,
    pub shear_strength: f64,
    /// Shear spring force (history), N/m.
    pub fs: f64,
    /// Normal force of the last step (positive = compression), N/m.
    pub fn_: f64,
    /// Centre distance at which the bond carries no normal force, m.
    pub rest_length: f64,
}

impl Bond {
    #[inline]
    pub fn key(&self) -> u64 {
        ((self.i as u64) << 32) | self.j as u64
    }
}

/// How a bond failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BondFailure {
    Tension,
    Shear,
}
