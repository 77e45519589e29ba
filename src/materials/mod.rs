//! Material properties from published equations of state and measured
//! data, each with its source: what a stage needs to turn a pressure and a
//! temperature into a density, a stiffness or a surface energy. Pure
//! functions of the state; no scene data.

pub mod hydrate;
pub mod methane;
