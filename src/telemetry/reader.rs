use super::{ScalarRecord, EVENTS_TOPIC, SCALARS_TOPIC};
use anyhow::{bail, Context, Result};

/// Largest decompressed size a chunk may claim: 4096 × its compressed size
/// plus 1 MiB, and never over 4 GiB.
fn most_uncompressed(compressed: usize) -> u64 {
    (4096 * compressed as u64 + (1 << 20)).min(1 << 32)
}

/// Every chunk decompresses to the size its header claims and matches its
/// CRC, checked before `mcap` opens any: its reader allocates whatever a
/// damaged length field inside a chunk claims (seen: 3e18 bytes, an abort,
/// not an error), so damage must be found first.
fn check_chunks(bytes: &[u8]) -> Result<()> {
    for r in mcap::read::LinearReader::new(bytes).context("reading MCAP telemetry")? {
        let mcap::records::Record::Chunk { header, data } = r.context("reading an MCAP record")?
        else {
            continue;
        };
        if header.uncompressed_size > most_uncompressed(data.len()) {
            bail!(
                "damaged MCAP chunk: it claims {} bytes uncompressed from {} compressed",
                header.uncompressed_size,
                data.len()
            );
        }
        let size = header.uncompressed_size as usize;
        let plain = match header.compression.as_str() {
            "" => data.to_vec(),
            "zstd" => zstd::bulk::decompress(&data, size).context("damaged MCAP chunk (zstd)")?,
            other => bail!("MCAP chunk compressed with `{other}`, which this reader does not take"),
        };
        if plain.len() != size {
            bail!(
                "damaged MCAP chunk: {} bytes uncompressed, its header says {size}",
                plain.len()
            );
        }
        if header.uncompressed_crc != 0 && crc32fast::hash(&plain) != header.uncompressed_crc {
            bail!("damaged MCAP chunk: CRC mismatch");
        }
    }
    Ok(())
}

fn messages(bytes: &[u8], topic: &str) -> Result<Vec<Vec<u8>>> {
    check_chunks(bytes)?;
    let mut out = Vec::new();
    // Chunk CRCs checked: a damaged chunk is an error, not garbage.
    let crcs = mcap::read::Options::ValidateChunkCrcs.into();
    for m in mcap::MessageStream::new_with_options(bytes, crcs).context("reading MCAP telemetry")? {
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
