//! Contact history: the tangential spring force carried from step to step.
//! Both lists are kept sorted by key so that merging the new contact set with
//! the old history is a linear two-pointer walk and the order never depends
//! on thread scheduling.

use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairContact {
    /// Particle indices, i < j.
    pub i: u32,
    pub j: u32,
    /// Tangential (shear) spring force along t = perp(n), N.
    pub fs: f64,
    /// Normal force of the last step (≥ 0 compressive), N; output only.
    pub fn_: f64,
}

impl PairContact {
    #[inline]
    pub fn key(&self) -> u64 {
        ((self.i as u64) << 32) | self.j as u64
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallContact {
    pub i: u32,
    /// Wall index in `WallSet::walls`.
    pub w: u32,
    pub fs: f64,
    pub fn_: f64,
}

impl WallContact {
    #[inline]
    pub fn key(&self) -> u64 {
        ((self.w as u64) << 32) | self.i as u64
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactStore {
    pub pairs: Vec<PairContact>,
    pub walls: Vec<WallContact>,
}
