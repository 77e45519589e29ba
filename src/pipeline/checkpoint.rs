//! Checkpoint = bincode (2.0.1, standard config) of the full state plus
//! provenance; its id is the sha256 of exactly those bytes.

use crate::model::Scene;
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

/// Bumped whenever the encoded layout changes. 2: the scene carries the
/// interaction table, per-kind agitation and the id high-water mark. 3:
/// agitation and wall servos are fixes, an ordered list of tagged,
/// versioned entries (`model::fixes`) — a new fix needs no bump. 4: kinds
/// are data (`Scene::kinds`, each with its springs), particles name their
/// kind, and the interaction table holds each law's parameters. Formats
/// 1 to 3 are still read (`pipeline::legacy`).
pub const FORMAT_VERSION: u32 = 4;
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

/// An older format's layout: the same header, the scene of `S`
/// (`legacy::SceneV1` … `legacy::SceneV3`).
#[derive(Deserialize)]
struct CheckpointOld<S> {
    #[allow(dead_code)]
    format_version: u32,
    encoding: String,
    provenance: Provenance,
    scene: S,
}

/// Decode an older format's checkpoint and upgrade its scene.
fn decode_old<S: for<'de> Deserialize<'de>>(
    bytes: &[u8],
    version: u32,
    upgrade: fn(S) -> Scene,
) -> Result<(Checkpoint, usize)> {
    let (old, used): (CheckpointOld<S>, usize) =
        bincode::serde::decode_from_slice(bytes, bincode::config::standard())
            .with_context(|| format!("format-{version} checkpoint bytes do not decode"))?;
    let c = Checkpoint {
        format_version: version,
        encoding: old.encoding,
        provenance: old.provenance,
        scene: upgrade(old.scene),
    };
    Ok((c, used))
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

    /// Decode checkpoint bytes of this format or of formats 1 to 3
    /// (upgraded by the legacy reader; `format_version` then still says
    /// which).
    pub fn decode(bytes: &[u8]) -> Result<Self> {
        let cfg = bincode::config::standard();
        let (version, _): (u32, usize) = bincode::serde::decode_from_slice(bytes, cfg)
            .context("checkpoint bytes do not decode (no format version)")?;
        let (c, used) = match version {
            FORMAT_VERSION => bincode::serde::decode_from_slice::<Checkpoint, _>(bytes, cfg)
                .context("checkpoint bytes do not decode")?,
            3 => decode_old(bytes, 3, super::legacy::SceneV3::upgrade)?,
            2 => decode_old(bytes, 2, super::legacy::SceneV2::upgrade)?,
            1 => decode_old(bytes, 1, super::legacy::SceneV1::upgrade)?,
            v => bail!("checkpoint format version {v} is not supported (this build reads 1 to {FORMAT_VERSION})"),
        };
        if used != bytes.len() {
            bail!("checkpoint has {} trailing bytes", bytes.len() - used);
        }
        Ok(c)
    }

    /// Fields of today's model this checkpoint's format did not store (they
    /// were derived when it was read).
    pub fn derived_fields(&self) -> &'static [&'static str] {
        match self.format_version {
            1 => super::legacy::DERIVED_IN_FORMAT_1,
            2 => super::legacy::DERIVED_IN_FORMAT_2,
            3 => super::legacy::DERIVED_IN_FORMAT_3,
            _ => &[],
        }
    }

    /// The content id of encoded bytes.
    pub fn id_of(bytes: &[u8]) -> String {
        use sha2::{Digest, Sha256};
        hex::encode(Sha256::digest(bytes))
    }
}
