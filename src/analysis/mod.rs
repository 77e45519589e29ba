//! Derived quantities of a scene: stress tensors, coordination, summaries.

pub mod fabric;
pub mod hydrate_shape;
pub mod hydrate_stability;
pub mod mohr_coulomb;
pub mod state_digest;
pub mod statistics;
pub mod stress;
pub mod summary;

pub use stress::{contact_stress, wall_stress};
pub use summary::Summary;
