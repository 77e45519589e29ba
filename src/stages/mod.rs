//! Stages: pure functions `(input scene, typed params) -> output scene`, with
//! telemetry as a side output. One file per stage; `StageParams` is the
//! registry the pipeline runner dispatches through.

pub mod bond;
pub mod compress;
pub mod cycle;
pub mod grow;
pub mod plates;
pub mod prepare;
pub mod shear;

use crate::model::Scene;
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Result};
use serde::Serialize;

pub use bond::BondParams;
pub use compress::CompressParams;
pub use grow::GrowParams;
pub use plates::PlatesParams;
pub use prepare::PrepareParams;
pub use shear::ShearParams;

use crate::experiments::du_nouy::{self, DuNouyParams};
use crate::experiments::random_ensemble::{self, RandomEnsembleParams};
use crate::experiments::shells::{self, ShellsParams};

/// Stage kinds this build knows: the sediment stages in pipeline order, then
/// the paper-p2 experiments.
pub const STAGE_KINDS: &[&str] = &[
    "prepare",
    "plates",
    "compress",
    "bond",
    "grow",
    "shear",
    "shells",
    "random_ensemble",
    "du_nouy",
];

/// Typed, validated parameters of one stage run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub enum StageParams {
    Prepare(PrepareParams),
    Plates(PlatesParams),
    Compress(CompressParams),
    Bond(BondParams),
    Grow(GrowParams),
    Shear(ShearParams),
    Shells(ShellsParams),
    RandomEnsemble(RandomEnsembleParams),
    DuNouy(DuNouyParams),
}

impl StageParams {
    /// Typed parameters from a merged TOML table. Unknown keys and wrong
    /// types are errors (serde `deny_unknown_fields`).
    pub fn parse(kind: &str, table: toml::Table) -> Result<Self> {
        let v = toml::Value::Table(table);
        Ok(match kind {
            "prepare" => StageParams::Prepare(v.try_into()?),
            "plates" => StageParams::Plates(v.try_into()?),
            "compress" => StageParams::Compress(v.try_into()?),
            "bond" => StageParams::Bond(v.try_into()?),
            "grow" => StageParams::Grow(v.try_into()?),
            "shear" => StageParams::Shear(v.try_into()?),
            "shells" => StageParams::Shells(v.try_into()?),
            "random_ensemble" => StageParams::RandomEnsemble(v.try_into()?),
            "du_nouy" => StageParams::DuNouy(v.try_into()?),
            other => bail!(
                "unknown stage kind `{other}` (known: {})",
                STAGE_KINDS.join(", ")
            ),
        })
    }

    pub fn kind(&self) -> &'static str {
        match self {
            StageParams::Prepare(_) => "prepare",
            StageParams::Plates(_) => "plates",
            StageParams::Compress(_) => "compress",
            StageParams::Bond(_) => "bond",
            StageParams::Grow(_) => "grow",
            StageParams::Shear(_) => "shear",
            StageParams::Shells(_) => "shells",
            StageParams::RandomEnsemble(_) => "random_ensemble",
            StageParams::DuNouy(_) => "du_nouy",
        }
    }

    /// Range checks, before any stepping. Errors name the key and value.
    pub fn validate(&self) -> Result<()> {
        match self {
            StageParams::Prepare(p) => p.validate(),
            StageParams::Plates(p) => p.validate(),
            StageParams::Compress(p) => p.validate(),
            StageParams::Bond(p) => p.validate(),
            StageParams::Grow(p) => p.validate(),
            StageParams::Shear(p) => p.validate(),
            StageParams::Shells(p) => p.validate(),
            StageParams::RandomEnsemble(p) => p.validate(),
            StageParams::DuNouy(p) => p.validate(),
        }
    }

    /// Whether the stage continues from an input checkpoint.
    pub fn needs_input(&self) -> bool {
        matches!(
            self,
            StageParams::Compress(_)
                | StageParams::Plates(_)
                | StageParams::Bond(_)
                | StageParams::Grow(_)
                | StageParams::Shear(_)
        )
    }

    /// Exact, canonical encoding of the typed params (floats bit-exact),
    /// the bytes that go into the cache key.
    pub fn canonical_bytes(&self) -> Vec<u8> {
        bincode::serde::encode_to_vec(self, bincode::config::standard()).expect("params encode")
    }

    /// Human-readable canonical form stored in provenance.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("params to json")
    }

    pub fn run(&self, input: Option<&Scene>, tel: &mut TelemetryWriter) -> Result<Scene> {
        match (self, input) {
            (StageParams::Prepare(p), _) => prepare::run(p, tel),
            (StageParams::Plates(p), Some(s)) => plates::run(s, p, tel),
            (StageParams::Compress(p), Some(s)) => compress::run(s, p, tel),
            (StageParams::Bond(p), Some(s)) => bond::run(s, p, tel),
            (StageParams::Grow(p), Some(s)) => grow::run(s, p, tel),
            (StageParams::Shear(p), Some(s)) => shear::run(s, p, tel),
            (StageParams::Shells(p), _) => shells::run(p, tel),
            (StageParams::RandomEnsemble(p), _) => random_ensemble::run(p, tel),
            (StageParams::DuNouy(p), _) => du_nouy::run(p, tel),
            (s, None) => bail!("stage `{}` needs an input checkpoint", s.kind()),
        }
    }
}

/// Shared range checks used by the stage `validate` functions.
pub mod check {
    use anyhow::{bail, Result};

    pub fn finite(key: &str, v: f64) -> Result<()> {
        if !v.is_finite() {
            bail!("`{key}` = {v} is not a finite number");
        }
        Ok(())
    }

    pub fn positive(key: &str, v: f64) -> Result<()> {
        finite(key, v)?;
        if v <= 0.0 {
            bail!("`{key}` = {v} must be > 0");
        }
        Ok(())
    }

    pub fn non_negative(key: &str, v: f64) -> Result<()> {
        finite(key, v)?;
        if v < 0.0 {
            bail!("`{key}` = {v} must be ≥ 0");
        }
        Ok(())
    }

    /// lo ≤ v < hi.
    pub fn in_range(key: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
        finite(key, v)?;
        if !(lo..hi).contains(&v) {
            bail!("`{key}` = {v} is out of range [{lo}, {hi})");
        }
        Ok(())
    }
}
