//! clathrate: a deterministic, checkpointed 2D Distinct Element simulator of
//! gas hydrate growing in the pores of marine sediment (after Kreiter 2007).
//!
//! Layers: `model` (what a scene is), `engine` (how it moves), `stages`
//! (pure checkpoint → checkpoint steps), `pipeline` (files, cache, runner,
//! diff), `telemetry` (MCAP), `analysis` (derived quantities), `figures`
//! (plotters, reading only the cache), `bench` (speed measurements).

pub mod analysis;
pub mod bench;
pub mod budget;
pub mod check;
pub mod code_fingerprint;
pub mod engine;
pub mod error;
pub mod experiments;
pub mod export;
pub mod figures;
pub mod materials;
pub mod model;
pub mod observe;
pub mod output;
pub mod pipeline;
pub mod progress;
pub mod registry;
pub mod stages;
pub mod telemetry;
