use super::{EVENTS_TOPIC, SCALARS_TOPIC};
use anyhow::{bail, Context, Result};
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

/// One call made on a [`TelemetryWriter`], kept in order: the MCAP bytes are
/// a pure function of this list, so a stage resumed from an in-stage
/// snapshot (`stages::resume`) replays it and ends with the same bytes as
/// the run that was never interrupted.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
enum Op {
    /// A JSON channel with its schema; channels are numbered in the order
    /// they are added (0 scalars, 1 events, then the stage's own).
    Channel {
        topic: String,
        schema_name: String,
        schema_json: String,
    },
    /// A message on channel `channel` (that number) at simulation step `step`.
    Message {
        channel: u16,
        step: u64,
        data: Vec<u8>,
    },
}

/// Everything a stage run has written to its telemetry so far.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TelemetryJournal {
    stage: String,
    ops: Vec<Op>,
}

/// Collects one stage run's telemetry in memory as the journal of its
/// calls; `finish` writes the MCAP bytes, which the cache stores atomically
/// beside the checkpoint.
pub struct TelemetryWriter {
    journal: TelemetryJournal,
    /// Topics by channel number.
    topics: Vec<String>,
}

impl TelemetryWriter {
    pub fn new(stage: &str) -> Result<Self> {
        let mut w = TelemetryWriter {
            journal: TelemetryJournal {
                stage: stage.to_string(),
                ops: Vec::new(),
            },
            topics: Vec::new(),
        };
        w.add_channel(SCALARS_TOPIC, "clathrate.Scalars", SCALARS_SCHEMA)?;
        w.add_channel(EVENTS_TOPIC, "clathrate.Event", EVENTS_SCHEMA)?;
        Ok(w)
    }

    /// What has been written so far (for an in-stage snapshot).
    pub fn journal(&self) -> &TelemetryJournal {
        &self.journal
    }

    /// A writer that has written exactly `journal` (a resumed stage's).
    pub fn replay(journal: TelemetryJournal) -> Self {
        let topics = journal
            .ops
            .iter()
            .filter_map(|op| match op {
                Op::Channel { topic, .. } => Some(topic.clone()),
                Op::Message { .. } => None,
            })
            .collect();
        TelemetryWriter { journal, topics }
    }

    /// The stage kind the telemetry belongs to.
    pub fn stage(&self) -> &str {
        &self.journal.stage
    }

    /// Register a further JSON channel (an experiment's records); register
    /// channels in a fixed order so the bytes stay deterministic.
    pub fn add_channel(&mut self, topic: &str, schema_name: &str, schema_json: &str) -> Result<()> {
        if self.topics.iter().any(|t| t == topic) {
            bail!("telemetry channel {topic} is added twice");
        }
        self.topics.push(topic.to_string());
        self.journal.ops.push(Op::Channel {
            topic: topic.to_string(),
            schema_name: schema_name.to_string(),
            schema_json: schema_json.to_string(),
        });
        Ok(())
    }

    /// Write one JSON record on a channel added with `add_channel`.
    pub fn record<T: Serialize>(&mut self, topic: &str, step: u64, value: &T) -> Result<()> {
        let channel = self
            .topics
            .iter()
            .skip(2)
            .position(|t| t == topic)
            .with_context(|| format!("telemetry channel {topic} was not added"))?;
        let data = serde_json::to_vec(value)?;
        self.write(channel as u16 + 2, step, data);
        Ok(())
    }

    fn write(&mut self, channel: u16, step: u64, data: Vec<u8>) {
        self.journal.ops.push(Op::Message {
            channel,
            step,
            data,
        });
    }

    pub fn scalars(&mut self, rec: &ScalarRecord) -> Result<()> {
        let data = serde_json::to_vec(rec)?;
        self.write(0, rec.step, data);
        Ok(())
    }

    /// A discrete event (convergence, expansion, bond break, split, ...).
    pub fn event(&mut self, step: u64, event: &str, detail: serde_json::Value) -> Result<()> {
        let data = serde_json::to_vec(
            &serde_json::json!({"step": step, "event": event, "detail": detail}),
        )?;
        self.write(1, step, data);
        Ok(())
    }

    /// The MCAP bytes of everything written (messages numbered in order,
    /// log and publish time = step).
    pub fn finish(self) -> Result<Vec<u8>> {
        let opts = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_threads(0)
            .profile("clathrate")
            .library(format!(
                "clathrate-telemetry-1 stage={}",
                self.journal.stage
            ));
        let mut writer =
            Writer::with_options(Cursor::new(Vec::new()), opts).context("opening MCAP writer")?;
        let no_meta = BTreeMap::new();
        let mut ids: Vec<u16> = Vec::new();
        let mut sequence = 0u32;
        for op in &self.journal.ops {
            match op {
                Op::Channel {
                    topic,
                    schema_name,
                    schema_json,
                } => {
                    let s = writer.add_schema(schema_name, "jsonschema", schema_json.as_bytes())?;
                    ids.push(writer.add_channel(s, topic, "json", &no_meta)?);
                }
                Op::Message {
                    channel,
                    step,
                    data,
                } => {
                    let header = MessageHeader {
                        channel_id: *ids
                            .get(*channel as usize)
                            .context("telemetry journal: a message before its channel")?,
                        sequence,
                        log_time: *step,
                        publish_time: *step,
                    };
                    sequence += 1;
                    writer.write_to_known_channel(&header, data)?;
                }
            }
        }
        writer.finish()?;
        Ok(writer.into_inner().into_inner())
    }
}
