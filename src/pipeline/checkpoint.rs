//! Checkpoint = bincode (2.0.1, standard config) of the full state plus
//! provenance; its id is the sha256 of exactly those bytes.

use crate::model::Scene;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

/// Bumped whenever the encoded layout changes. 2: the scene carries the
/// interaction table, per-kind agitation and the id high-water mark
/// (format 1 is still read, `pipeline::legacy`).
pub const FORMAT_VERSION: u32 = 2;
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

/// Format 1's layout: the same header, the scene of `legacy::SceneV1`.
#[derive(Deserialize)]
struct CheckpointV1 {
    #[allow(dead_code)]
    format_version: u32,
    encoding: String,
    provenance: Provenance,
    scene: super::legacy::SceneV1,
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

    /// Decode checkpoint bytes of this format or of format 1 (upgraded by
    /// the legacy reader; `format_version` then still says 1).
    pub fn decode(bytes: &[u8]) -> Result<Self> {
        let cfg = bincode::config::standard();
        let (version, _): (u32, usize) = bincode::serde::decode_from_slice(bytes, cfg)
            .context("checkpoint bytes do not decode (no format version)")?;
        let (c, used) = match version {
            FORMAT_VERSION => bincode::serde::decode_from_slice::<Checkpoint, _>(bytes, cfg)
                .context("checkpoint bytes do not decode")?,
            1 => {
                let (v1, used): (CheckpointV1, usize) =
                    bincode::serde::decode_from_slice(bytes, cfg)
                        .context("format-1 checkpoint bytes do not decode")?;
                let c = Checkpoint {
                    format_version: 1,
                    encoding: v1.encoding,
                    provenance: v1.provenance,
                    scene: v1.scene.upgrade(),
                };
                (c, used)
            }
            v => bail!("checkpoint format version {v} is not supported (this build reads 1 and {FORMAT_VERSION})"),
        };
        if used != bytes.len() {
            bail!("checkpoint has {} trailing bytes", bytes.len() - used);
        }
        Ok(c)
    }

    /// Fields of today's model this checkpoint's format did not store (they
    /// were derived when it was read).
    pub fn derived_fields(&self) -> &'static [&'static str] {
        if self.format_version == 1 {
            super::legacy::DERIVED_IN_FORMAT_1
        } else {
            &[]
        }
    }

    /// The content id of encoded bytes.
    pub fn id_of(bytes: &[u8]) -> String {
        use sha2::{Digest, Sha256};
        hex::encode(Sha256::digest(bytes))
    }
}
