//! In-stage snapshots: a long stage saves its whole state at safe points
//! of its loop, so a run that is killed, or told to stop after a wall time
//! (`--stop-after`, a batch queue's limit), continues from its last
//! snapshot instead of from the stage's start (as LAMMPS' restart files and
//! `timer timeout` do).
//!
//! A safe point follows an output record, where the stage's own counters
//! are reset: the snapshot is the scene as it is in memory (not
//! canonicalised, so every bit of it survives), the steps the loop has
//! taken, the stage's own loop counters (the compress stage's load level
//! and converged-step count), and the journal of the telemetry written so
//! far. The forces are
//! a pure function of the scene (fixed-point Mie sums, contact history in
//! the scene), and a fresh workspace builds its lists afresh, so the resumed
//! run ends with the same checkpoint and the same telemetry bytes as the
//! run that was never interrupted (`tests/resume_in_stage.rs`).
//!
//! When to save is wall-clock time (every `every`, default 5 minutes);
//! it changes no result, only how much work an interruption loses.
//!
//! The file is `partial/<key>.snap` in the cache, written atomically: a
//! sha256 of the payload, then the payload (bincode of the format, the
//! stage run's cache key and code fingerprint, the loop's steps, the scene
//! and the telemetry journal). One that does not verify — damaged, of
//! another key or another build — is reported and ignored (the stage starts
//! from its beginning); the runner removes the snapshot once the stage's
//! checkpoint is stored.

use crate::error::Error;
use crate::model::Scene;
use crate::telemetry::{TelemetryJournal, TelemetryWriter};
use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Bumped when the snapshot layout changes (an older one is then ignored).
const FORMAT: u32 = 2;

/// When a run saves in-stage snapshots and when it stops.
#[derive(Clone, Debug, PartialEq)]
pub struct SnapshotPolicy {
    /// Wall time between snapshots; `None` = never save one.
    pub every: Option<Duration>,
    /// Stop at the first safe point after this instant (the run's start
    /// plus `--stop-after`), with a snapshot (a [`Error::Paused`] error);
    /// `None` = run to the end.
    pub stop_at: Option<Instant>,
}

impl SnapshotPolicy {
    /// No snapshots and no stop.
    pub fn never() -> Self {
        SnapshotPolicy {
            every: None,
            stop_at: None,
        }
    }
}

impl Default for SnapshotPolicy {
    fn default() -> Self {
        SnapshotPolicy {
            every: Some(Duration::from_secs(300)),
            stop_at: None,
        }
    }
}

/// Where one stage run keeps its snapshot: the file and the cache key it
/// belongs to.
#[derive(Clone, Debug)]
pub struct SnapshotFile {
    pub path: PathBuf,
    pub key: String,
    pub code_fingerprint: String,
}

/// What a stage continues from.
pub struct Resumed {
    /// Loop steps already taken.
    pub loop_steps: u64,
    /// The stage's own counters at the safe point (stage-defined).
    pub counters: Vec<u64>,
    pub scene: Scene,
    pub telemetry: TelemetryJournal,
}

impl Resumed {
    /// A snapshot a stage continues from must be of its own scene (same
    /// kinds) and carry the `counters` loop counters the stage saves.
    pub fn check(&self, scene: &Scene, counters: usize) -> Result<()> {
        if self.scene.kinds != scene.kinds {
            bail!("the in-stage snapshot's scene is not this stage's (its kinds differ)");
        }
        if self.counters.len() != counters {
            bail!(
                "the in-stage snapshot holds {} loop counters, this stage saves {counters}",
                self.counters.len()
            );
        }
        Ok(())
    }
}

#[derive(Serialize)]
struct PayloadRef<'a> {
    format: u32,
    key: &'a str,
    code_fingerprint: &'a str,
    loop_steps: u64,
    counters: &'a [u64],
    scene: &'a Scene,
    telemetry: &'a TelemetryJournal,
}

#[derive(Deserialize)]
struct Payload {
    format: u32,
    key: String,
    code_fingerprint: String,
    loop_steps: u64,
    counters: Vec<u64>,
    scene: Scene,
    telemetry: TelemetryJournal,
}

/// A stage run's snapshots: handed to the stage by the runner (or
/// [`InStage::none`] when a stage is called directly).
pub struct InStage {
    file: Option<SnapshotFile>,
    policy: SnapshotPolicy,
    started: Instant,
    last_save: Instant,
}

impl InStage {
    /// No snapshots, no stop: the stage runs through.
    pub fn none() -> Self {
        InStage::new(None, SnapshotPolicy::never())
    }

    pub fn new(file: Option<SnapshotFile>, policy: SnapshotPolicy) -> Self {
        let now = Instant::now();
        InStage {
            file,
            policy,
            started: now,
            last_save: now,
        }
    }

    /// The saved state to continue from, if there is one that verifies; a
    /// file that does not is reported on stderr and ignored.
    pub fn resume(&self) -> Option<Resumed> {
        let f = self.file.as_ref()?;
        let bytes = std::fs::read(&f.path).ok()?;
        match decode(&bytes, f) {
            Ok(r) => {
                crate::warn!(
                    "note: continuing from the in-stage snapshot {} (loop step {}, scene step {})",
                    f.path.display(),
                    r.loop_steps,
                    r.scene.step
                );
                Some(r)
            }
            Err(e) => {
                crate::warn!(
                    "warning: ignoring the in-stage snapshot {}, running the stage from its start: {e:#}",
                    f.path.display()
                );
                None
            }
        }
    }

    /// A safe point of the stage's loop after `loop_steps` steps: save a
    /// snapshot with the stage's `counters` (asked for only then) when one
    /// is due, and stop (a [`Error::Paused`] error) when the run's wall
    /// time is up.
    pub fn safe_point(
        &mut self,
        loop_steps: u64,
        counters: impl FnOnce() -> Vec<u64>,
        scene: &Scene,
        tel: &TelemetryWriter,
    ) -> Result<()> {
        let Some(f) = &self.file else {
            return Ok(());
        };
        let now = Instant::now();
        let stop = self.policy.stop_at.is_some_and(|t| now >= t);
        let due = self
            .policy
            .every
            .is_some_and(|d| now.duration_since(self.last_save) >= d);
        if !(stop || due) {
            return Ok(());
        }
        let counters = counters();
        let payload = PayloadRef {
            format: FORMAT,
            key: &f.key,
            code_fingerprint: &f.code_fingerprint,
            loop_steps,
            counters: &counters,
            scene,
            telemetry: tel.journal(),
        };
        let body = bincode::serde::encode_to_vec(&payload, bincode::config::standard())
            .context("encoding the in-stage snapshot")?;
        let mut bytes = Sha256::digest(&body).to_vec();
        bytes.extend_from_slice(&body);
        crate::pipeline::cache::atomic_write(&f.path, &bytes)?;
        self.last_save = Instant::now();
        if stop {
            return Err(Error::Paused(format!(
                "paused (--stop-after reached, the stage ran {:.0} s) at loop step {loop_steps} (scene step {}), saved in {}: run the same command again to continue from there",
                now.duration_since(self.started).as_secs_f64(),
                scene.step,
                f.path.display()
            ))
            .into());
        }
        Ok(())
    }
}

/// The loop step and scene step a verified snapshot at `f` was saved at
/// (`clathrate status`); an error says why it would be ignored.
pub fn saved_at(f: &SnapshotFile) -> Result<(u64, u64)> {
    let bytes = std::fs::read(&f.path).with_context(|| format!("reading {}", f.path.display()))?;
    let r = decode(&bytes, f)?;
    Ok((r.loop_steps, r.scene.step))
}

fn decode(bytes: &[u8], f: &SnapshotFile) -> Result<Resumed> {
    if bytes.len() < 32 {
        bail!("{} bytes, shorter than its digest", bytes.len());
    }
    let (digest, body) = bytes.split_at(32);
    if Sha256::digest(body).as_slice() != digest {
        bail!("its bytes do not hash to the digest it starts with (damaged)");
    }
    let (p, used): (Payload, usize) =
        bincode::serde::decode_from_slice(body, bincode::config::standard())
            .context("its payload does not decode")?;
    if used != body.len() {
        bail!("{} trailing bytes", body.len() - used);
    }
    if p.format != FORMAT {
        bail!("snapshot format {} (this build writes {FORMAT})", p.format);
    }
    if p.key != f.key || p.code_fingerprint != f.code_fingerprint {
        bail!("it belongs to another stage run (cache key or code differs)");
    }
    Ok(Resumed {
        loop_steps: p.loop_steps,
        counters: p.counters,
        scene: p.scene,
        telemetry: p.telemetry,
    })
}
