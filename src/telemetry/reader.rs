use super::{ScalarRecord, EVENTS_TOPIC, SCALARS_TOPIC};
use anyhow::{Context, Result};

fn messages(bytes: &[u8], topic: &str) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    for m in mcap::MessageStream::new(bytes).context("reading MCAP telemetry")? {
        let m = m.context("reading MCAP message")?;
        if m.channel.topic == topic {
            out.push(m.data.into_owned());
        }
    }
    Ok(out)
}

/// All scalar records of a telemetry file, in step order.
pub fn read_scalars(bytes: &[u8]) -> Result<Vec<ScalarRecord>> {
    messages(bytes, SCALARS_TOPIC)?
        .iter()
        .map(|d| serde_json::from_slice(d).context("decoding scalar record"))
        .collect()
}

/// All records of a channel added with `TelemetryWriter::add_channel`.
pub fn read_records<T: serde::de::DeserializeOwned>(bytes: &[u8], topic: &str) -> Result<Vec<T>> {
    messages(bytes, topic)?
        .iter()
        .map(|d| serde_json::from_slice(d).with_context(|| format!("decoding a {topic} record")))
        .collect()
}

/// All events as JSON objects `{step, event, detail}`.
pub fn read_events(bytes: &[u8]) -> Result<Vec<serde_json::Value>> {
    messages(bytes, EVENTS_TOPIC)?
        .iter()
        .map(|d| serde_json::from_slice(d).context("decoding event"))
        .collect()
}
