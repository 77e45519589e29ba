//! The surface-tension benchmark scenes of thesis article p2 §3, each a
//! stage (no input checkpoint) with its own pipeline file.

pub mod du_nouy;
pub mod hydrate_box;
pub mod lattice;
pub mod melting;
pub mod phase;
pub mod pressure_tensor;
pub mod probe_work;
pub mod random_ensemble;
pub mod shells;
pub mod tension;
