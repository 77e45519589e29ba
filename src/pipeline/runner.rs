//! Runs a pipeline: for each stage compute its cache key
//! sha256(scheme, stage kind, canonical params, input id, code fingerprint),
//! reuse the cached checkpoint on a hit, otherwise run the stage and store
//! checkpoint + telemetry atomically. Changing stage k's params changes its
//! key and, through the input id, the keys of every later stage only.

use super::cache::Cache;
use super::checkpoint::{Checkpoint, Provenance};
use super::spec::{Override, PipelineSpec, Scale};
use super::{sha256_hex, CODE_FINGERPRINT};
use crate::budget::{self, Limits};
use crate::error::bad_input;
use crate::registry::StageParams;
use crate::stages::resume::{InStage, SnapshotFile, SnapshotPolicy};
use crate::telemetry::TelemetryWriter;
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// Version of the cache-key scheme itself (v2: the params bytes are the
/// stage's own struct, not the registry enum with its variant index).
const KEY_SCHEME: &[u8] = b"clathrate-cache-key-v2";

#[derive(Clone, Debug)]
pub struct RunOptions {
    pub scale: Scale,
    pub sets: Vec<String>,
    pub until: Option<String>,
    pub cache: PathBuf,
    /// Worker threads; `None` = rayon's default.
    pub threads: Option<usize>,
    /// Particle, memory and step limits checked before any stage steps.
    pub limits: Limits,
    /// When a long stage saves in-stage snapshots, and when it pauses.
    pub snapshots: SnapshotPolicy,
}

impl RunOptions {
    pub fn new(cache: impl Into<PathBuf>, scale: Scale) -> Self {
        RunOptions {
            scale,
            sets: Vec::new(),
            until: None,
            cache: cache.into(),
            threads: None,
            limits: Limits::default(),
            snapshots: SnapshotPolicy::default(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StageResult {
    pub label: String,
    pub kind: String,
    pub hit: bool,
    pub id: String,
}

impl std::fmt::Display for StageResult {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {} {}",
            self.label,
            if self.hit { "hit" } else { "miss" },
            self.id
        )
    }
}

pub fn cache_key(params: &StageParams, input: Option<&str>) -> String {
    sha256_hex(&[
        KEY_SCHEME,
        params.kind().as_bytes(),
        &params.canonical_bytes(),
        input.unwrap_or("").as_bytes(),
        CODE_FINGERPRINT.as_bytes(),
    ])
}

/// The provenance a run of `params` on `input` records (and a hit must show).
pub fn provenance_of(params: &StageParams, input: Option<String>) -> Provenance {
    Provenance {
        stage: params.kind().to_string(),
        params_json: params.to_json(),
        parent: input,
        code_fingerprint: CODE_FINGERPRINT.to_string(),
        code_version: env!("CARGO_PKG_VERSION").to_string(),
    }
}

/// The spec with the run's overrides applied.
pub fn load_spec(path: &Path, opts: &RunOptions) -> Result<PipelineSpec> {
    let overrides = opts
        .sets
        .iter()
        .map(|s| Override::parse(s))
        .collect::<Result<Vec<_>>>()?;
    PipelineSpec::load(path, opts.scale, &overrides)
}

/// Run `path`; `report` is called after each stage (for the CLI's lines).
pub fn run_pipeline(
    path: &Path,
    opts: &RunOptions,
    mut report: impl FnMut(&StageResult) + Send,
) -> Result<Vec<StageResult>> {
    let spec = load_spec(path, opts)?;
    // With `--until`, only that stage and the stages it descends from (a
    // branched pipeline's other branches are not run).
    let wanted: Vec<bool> = match &opts.until {
        None => vec![true; spec.stages.len()],
        Some(u) => {
            let Some(last) = spec.stages.iter().position(|s| &s.label == u) else {
                return Err(bad_input(format!(
                    "--until `{u}`: no stage of that name in {} (stages: {})",
                    path.display(),
                    spec.stages
                        .iter()
                        .map(|s| s.label.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            };
            let mut w = vec![false; spec.stages.len()];
            let mut at = Some(last);
            while let Some(i) = at {
                w[i] = true;
                at = spec.input_of(i);
            }
            w
        }
    };
    // The plan's budget, before anything steps: each stage's estimate from
    // its params and the previous stage's particle count (stages that need
    // their input scene for part of it are checked again when it exists).
    let mut particles: Vec<f64> = Vec::new();
    for (i, stage) in spec.stages.iter().enumerate() {
        let n_in = spec.input_of(i).map_or(0.0, |j| particles[j]);
        let need = stage.params.need(n_in, None);
        budget::check(&stage.label, &need, &opts.limits)
            .with_context(|| format!("{}", path.display()))?;
        particles.push(need.particles);
    }
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(n) = opts.threads {
            if n == 0 {
                return Err(bad_input("--threads 0: must be ≥ 1"));
            }
            if n > budget::max_threads() {
                return Err(bad_input(format!(
                    "--threads {n} is more than {} (four per core of this machine): results are identical for any count, so more only oversubscribes",
                    budget::max_threads()
                )));
            }
            b = b.num_threads(n);
        }
        b.build().context("starting the worker threads")?
    };
    let cache = Cache::new(&opts.cache);
    let swept = super::cache::sweep_stale_temporaries(&cache.root);
    if swept > 0 {
        crate::warn!(
            "note: removed {swept} temporary file(s) left in {} by runs that died",
            cache.root.display()
        );
    }
    pool.install(|| {
        let mut results: Vec<StageResult> = Vec::new();
        let mut ids: Vec<Option<String>> = vec![None; spec.stages.len()];
        for (i, stage) in spec.stages.iter().enumerate() {
            if !wanted[i] {
                continue;
            }
            let input: Option<String> = spec.input_of(i).and_then(|j| ids[j].clone());
            let key = cache_key(&stage.params, input.as_deref());
            let provenance = provenance_of(&stage.params, input.clone());
            // A miss takes the key's lock and looks again: a concurrent run
            // may have computed the stage while this one waited.
            let mut lock = None;
            // The first look is silent: an untrusted entry is reported once,
            // by the look under the lock.
            let mut found = cache.check_entry(&key, &provenance)?.unwrap_or(None);
            if found.is_none() {
                lock = Some(cache.lock_key(&key, &stage.label)?);
                found = cache.lookup(&key, &provenance)?;
            }
            let (id, hit) = match found {
                Some(id) => (id, true),
                None => {
                    let run = StageRun {
                        path,
                        stage,
                        input: input.as_deref(),
                        limits: &opts.limits,
                        snapshots: &opts.snapshots,
                    };
                    (run.compute(&cache, &key, provenance)?, false)
                }
            };
            drop(lock);
            let r = StageResult {
                label: stage.label.clone(),
                kind: stage.params.kind().to_string(),
                hit,
                id: id.clone(),
            };
            report(&r);
            ids[i] = Some(id);
            results.push(r);
            if opts.until.as_deref() == Some(stage.label.as_str()) {
                break;
            }
        }
        Ok(results)
    })
}

/// Where the stage run with cache key `key` keeps its in-stage snapshot.
pub(crate) fn snapshot_file(cache: &Cache, key: &str) -> SnapshotFile {
    SnapshotFile {
        path: cache.snapshot_path(key),
        key: key.to_string(),
        code_fingerprint: CODE_FINGERPRINT.to_string(),
    }
}

/// One stage run that missed the cache.
struct StageRun<'a> {
    path: &'a Path,
    stage: &'a super::spec::StageSpec,
    input: Option<&'a str>,
    limits: &'a Limits,
    snapshots: &'a SnapshotPolicy,
}

impl StageRun<'_> {
    /// Load the input, check the budget against it, run the stage and
    /// store its checkpoint and telemetry under `key`; returns the id.
    fn compute(&self, cache: &Cache, key: &str, provenance: Provenance) -> Result<String> {
        let (path, stage) = (self.path, self.stage);
        let parent = match self.input {
            Some(id) => Some(cache.load(id)?),
            None => None,
        };
        // The budget again, now that the input scene exists.
        let input_scene = parent.as_ref().map(|c| &c.scene);
        let n_in = input_scene.map_or(0.0, |s| s.particles.len() as f64);
        let need = stage.params.need(n_in, input_scene);
        if input_scene.is_some() {
            budget::check(&stage.label, &need, self.limits)
                .with_context(|| format!("{}", path.display()))?;
        }
        let mut tel = TelemetryWriter::new(stage.params.kind())?;
        let file = snapshot_file(cache, key);
        let snapshot = file.path.clone();
        let mut snapshots = InStage::new(Some(file), self.snapshots.clone());
        crate::observe::begin(&stage.label, need.steps);
        let ran = stage
            .params
            .run_resumable(input_scene, &mut tel, &mut snapshots);
        crate::observe::end();
        // Context, not a new error: the cause keeps its type (an
        // `Instability` stays one for `error::kind`).
        let scene = ran.map_err(|e| {
            let what = match crate::error::kind(&e) {
                Some(crate::error::Kind::Paused) => "paused, no checkpoint written yet",
                _ => "failed, no checkpoint written",
            };
            e.context(format!(
                "{}: stage `{}` {what}",
                path.display(),
                stage.label
            ))
        })?;
        let ckpt = Checkpoint::new(provenance, scene);
        let id = cache.store(key, &ckpt.encode(), &tel.finish()?)?;
        // The checkpoint is stored: the snapshot that led to it is spent.
        if snapshot.exists() {
            std::fs::remove_file(&snapshot)
                .with_context(|| format!("removing the spent snapshot {}", snapshot.display()))?;
        }
        Ok(id)
    }
}
