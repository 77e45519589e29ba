//! Per-step telemetry as MCAP: JSON messages with JSON schemas in zstd
//! chunks, readable by standard MCAP tools and Foxglove.
//!
//! Byte-determinism: the header's `library` string is ours (not the crate
//! version), compression runs single-threaded (`compression_threads(0)`), log
//! and publish times are the simulation step number, never wall-clock time,
//! and channels are registered in a fixed order.

mod reader;
mod writer;

pub use reader::{read_events, read_records, read_scalars};
pub use writer::{ScalarRecord, TelemetryJournal, TelemetryWriter};

pub const SCALARS_TOPIC: &str = "/clathrate/scalars";
pub const EVENTS_TOPIC: &str = "/clathrate/events";
