//! Checkpoint = bincode (2.0.1, standard config) of the full state plus
//! provenance; its id is the sha256 of exactly those bytes.

use crate::model::Scene;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

/// Bumped whenever the encoded layout changes.
pub const FORMAT_VERSION: u32 = 1;
/// Recorded in every checkpoint: how the bytes were made.
pub const ENCODING: &str = "bincode 2.0.1 serde, config::standard (varint, little endian)";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// Stage kind that produced this state.
    pub stage: String,
    /// Canonical JSON of the typed stage parameters.
    pub params_json: String,
    /// Id of the input checkpoint, if any.
    pub parent: Option<String>,
    pub code_fingerprint: String,
    pub code_version: String,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub format_version: u32,
    pub encoding: String,
    pub provenance: Provenance,
    pub scene: Scene,
}

impl Checkpoint {
    pub fn new(provenance: Provenance, mut scene: Scene) -> Self {
        scene.canonicalize();
        Checkpoint {
            format_version: FORMAT_VERSION,
            encoding: ENCODING.to_string(),
            provenance,
            scene,
        }
    }

    pub fn encode(&self) -> Vec<u8> {
        bincode::serde::encode_to_vec(self, bincode::config::standard()).expect("checkpoint encode")
    }

    pub fn decode(bytes: &[u8]) -> Result<Self> {
        let (c, used): (Checkpoint, usize) =
            bincode::serde::decode_from_slice(bytes, bincode::config::standard())
                .context("checkpoint bytes do not decode")?;
        if used != bytes.len() {
            bail!("checkpoint has {} trailing bytes", bytes.len() - used);
        }
        if c.format_version != FORMAT_VERSION {
            bail!(
                "checkpoint format version {} is not the supported {FORMAT_VERSION}",
                c.format_version
            );
        }
        Ok(c)
    }

    /// The content id of encoded bytes.
    pub fn id_of(bytes: &[u8]) -> String {
        use sha2::{Digest, Sha256};
        hex::encode(Sha256::digest(bytes))
    }
}
