//! Settings of the surface-tensed medium (thesis article p2 §2–3).

use super::KindId;
use serde::{Deserialize, Serialize};

/// Mie 7-6 attraction between disks of one kind (hydrate), see
/// `engine::mie_7_6` for the law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SurfaceTension {
    /// Which particles attract each other (both disks of a pair must be).
    pub kind: KindId,
    /// Input surface energy γ, J/m² (J/m in 2D per metre of depth).
    pub gamma: f64,
    /// Packing correction factor applied to γ (thesis: 1/1.329 close packed,
    /// 1/1.2 random, 1/1.25 du Noüy); the law uses γ · correction.
    pub correction: f64,
    /// Cutoff distance in multiples of σ = r₁ + r₂; `None` = every pair.
    pub cutoff: Option<f64>,
}

impl SurfaceTension {
    /// γ actually used by the pair law.
    pub fn effective_gamma(&self) -> f64 {
        self.gamma * self.correction
    }
}

/// Random velocity kicks that hold the mean translational kinetic energy of
/// the agitated disks at a target (an emulated temperature, p2 §3.3).
///
/// Each step in which the mean is below the target, every agitated disk is,
/// with probability `kick_probability`, given a new velocity of random
/// direction and the target kinetic energy (an Andersen-type thermostat
/// acting only upward; the slight `damping` removes energy in between).
/// Draws come from a ChaCha stream keyed by (seed, step, particle id), so
/// they do not depend on thread count or iteration order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Agitation {
    pub kind: KindId,
    /// Target mean translational kinetic energy per agitated disk, J/m.
    pub target_energy: f64,
    pub kick_probability: f64,
    /// Local damping α of the agitated disks (replaces the scene's).
    pub damping: f64,
    pub seed: u64,
}

/// How the hydrate's temperature is held.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Thermostat {
    /// The thesis' agitation (p2 §3.3): lab-frame kicks while the mean
    /// energy is below the target, and local damping.
    #[default]
    Kicks,
    /// Stochastic velocity rescaling about the mean velocity
    /// (`model::StochasticRescale`), no local damping: keeps collective flow.
    Rescale,
}

impl Thermostat {
    /// The name a pipeline file spells it with.
    pub fn name(self) -> &'static str {
        match self {
            Thermostat::Kicks => "kicks",
            Thermostat::Rescale => "rescale",
        }
    }
}

/// Kinetic-energy relaxation time of [`Thermostat::Rescale`], steps.
pub fn d_rescale_steps() -> f64 {
    100.0
}
