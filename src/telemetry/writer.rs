use super::{EVENTS_TOPIC, SCALARS_TOPIC};
use anyhow::{Context, Result};
use mcap::{records::MessageHeader, Compression, WriteOptions, Writer};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Cursor;

/// Scalars recorded every `telemetry_every` steps.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScalarRecord {
    pub step: u64,
    /// Simulated time, s.
    pub time: f64,
    /// J per metre of depth.
    pub kinetic_energy: f64,
    /// Mean unbalanced force / mean contact force.
    pub unbalanced_ratio: f64,
    /// Normal stress on the left, right, bottom and top wall, Pa.
    pub stress_left: f64,
    pub stress_right: f64,
    pub stress_bottom: f64,
    pub stress_top: f64,
    pub porosity: f64,
    pub void_ratio: f64,
    pub pair_contacts: u32,
    pub wall_contacts: u32,
}

const SCALARS_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"clathrate.Scalars","type":"object","properties":{"step":{"type":"integer"},"time":{"type":"number","description":"simulated time, s"},"kinetic_energy":{"type":"number","description":"J/m"},"unbalanced_ratio":{"type":"number"},"stress_left":{"type":"number","description":"Pa"},"stress_right":{"type":"number","description":"Pa"},"stress_bottom":{"type":"number","description":"Pa"},"stress_top":{"type":"number","description":"Pa"},"porosity":{"type":"number"},"void_ratio":{"type":"number"},"pair_contacts":{"type":"integer"},"wall_contacts":{"type":"integer"}}}"#;

const EVENTS_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"clathrate.Event","type":"object","properties":{"step":{"type":"integer"},"event":{"type":"string"},"detail":{"type":"object"}}}"#;

/// Collects one stage run's telemetry in memory; `finish` returns the bytes,
/// which the cache writes atomically beside the checkpoint.
pub struct TelemetryWriter {
    writer: Writer<Cursor<Vec<u8>>>,
    scalars: u16,
    events: u16,
    sequence: u32,
    /// Extra channels (topic, id) in registration order.
    extra: Vec<(String, u16)>,
}

impl TelemetryWriter {
    pub fn new(stage: &str) -> Result<Self> {
        let opts = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_threads(0)
            .profile("clathrate")
            .library(format!("clathrate-telemetry-1 stage={stage}"));
        let mut writer =
            Writer::with_options(Cursor::new(Vec::new()), opts).context("opening MCAP writer")?;
        let no_meta = BTreeMap::new();
        let s1 = writer.add_schema("clathrate.Scalars", "jsonschema", SCALARS_SCHEMA.as_bytes())?;
        let scalars = writer.add_channel(s1, SCALARS_TOPIC, "json", &no_meta)?;
        let s2 = writer.add_schema("clathrate.Event", "jsonschema", EVENTS_SCHEMA.as_bytes())?;
        let events = writer.add_channel(s2, EVENTS_TOPIC, "json", &no_meta)?;
        Ok(TelemetryWriter {
            writer,
            scalars,
            events,
            sequence: 0,
            extra: Vec::new(),
        })
    }

    /// Register a further JSON channel (an experiment's records); register
    /// channels in a fixed order so the bytes stay deterministic.
    pub fn add_channel(&mut self, topic: &str, schema_name: &str, schema_json: &str) -> Result<()> {
        let no_meta = BTreeMap::new();
        let s = self
            .writer
            .add_schema(schema_name, "jsonschema", schema_json.as_bytes())?;
        let id = self.writer.add_channel(s, topic, "json", &no_meta)?;
        self.extra.push((topic.to_string(), id));
        Ok(())
    }

    /// Write one JSON record on a channel added with `add_channel`.
    pub fn record<T: Serialize>(&mut self, topic: &str, step: u64, value: &T) -> Result<()> {
        let id = self
            .extra
            .iter()
            .find(|(t, _)| t == topic)
            .map(|c| c.1)
            .with_context(|| format!("telemetry channel {topic} was not added"))?;
        let data = serde_json::to_vec(value)?;
        self.write(id, step, &data)
    }

    fn write(&mut self, channel: u16, step: u64, data: &[u8]) -> Result<()> {
        let header = MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: step,
            publish_time: step,
        };
        self.sequence += 1;
        self.writer.write_to_known_channel(&header, data)?;
        Ok(())
    }

    pub fn scalars(&mut self, rec: &ScalarRecord) -> Result<()> {
        let data = serde_json::to_vec(rec)?;
        self.write(self.scalars, rec.step, &data)
    }

    /// A discrete event (convergence, expansion, bond break, split, ...).
    pub fn event(&mut self, step: u64, event: &str, detail: serde_json::Value) -> Result<()> {
        let data = serde_json::to_vec(
            &serde_json::json!({"step": step, "event": event, "detail": detail}),
        )?;
        self.write(self.events, step, &data)
    }

    pub fn finish(mut self) -> Result<Vec<u8>> {
        self.writer.finish()?;
        Ok(self.writer.into_inner().into_inner())
    }
}
