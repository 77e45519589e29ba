//! Content-addressed store under one root (default `data/cache/`):
//!
//! ```text
//! checkpoints/<id>.ckpt   checkpoint bytes, id = sha256(bytes)
//! telemetry/<id>.mcap     telemetry of the run that produced <id>
//! runs/<key>              the id a stage run with cache key <key> produced
//! ```
//!
//! Every file is written to a temporary name and renamed into place, in the
//! order telemetry → checkpoint → run record, so an interrupted run leaves at
//! most temporaries that no reader ever opens. A checkpoint whose bytes do not
//! hash to its id is refused.

use super::checkpoint::Checkpoint;
use anyhow::{bail, Context, Result};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug)]
pub struct Cache {
    pub root: PathBuf,
}

/// Write `bytes` to `path` atomically (temp file in the same folder, fsync,
/// rename).
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().context("path has no parent folder")?;
    fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let name = path
        .file_name()
        .context("path has no file name")?
        .to_string_lossy();
    let tmp = dir.join(format!(".{name}.tmp.{}", std::process::id()));
    {
        let mut f =
            fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    fs::rename(&tmp, path).with_context(|| format!("renaming into {}", path.display()))?;
    Ok(())
}

impl Cache {
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Cache { root: root.into() }
    }

    pub fn checkpoint_path(&self, id: &str) -> PathBuf {
        self.root.join("checkpoints").join(format!("{id}.ckpt"))
    }

    pub fn telemetry_path(&self, id: &str) -> PathBuf {
        self.root.join("telemetry").join(format!("{id}.mcap"))
    }

    fn run_path(&self, key: &str) -> PathBuf {
        self.root.join("runs").join(key)
    }

    /// The checkpoint id recorded for a cache key, if its checkpoint and
    /// telemetry are present and the checkpoint verifies. A corrupt entry is
    /// reported on stderr and treated as a miss (the rerun overwrites it).
    pub fn lookup(&self, key: &str) -> Result<Option<String>> {
        let rp = self.run_path(key);
        let Ok(id) = fs::read_to_string(&rp) else {
            return Ok(None);
        };
        let id = id.trim().to_string();
        if !self.telemetry_path(&id).exists() {
            return Ok(None);
        }
        match self.read_verified(&id) {
            Ok(_) => Ok(Some(id)),
            Err(e) => {
                eprintln!("warning: ignoring cached result: {e:#}");
                Ok(None)
            }
        }
    }

    /// Checkpoint bytes for `id`, refused unless they hash to `id`.
    pub fn read_verified(&self, id: &str) -> Result<Vec<u8>> {
        read_verified_file(&self.checkpoint_path(id), id)
    }

    pub fn load(&self, id: &str) -> Result<Checkpoint> {
        let bytes = self.read_verified(id)?;
        Checkpoint::decode(&bytes).with_context(|| format!("checkpoint {id}"))
    }

    pub fn telemetry(&self, id: &str) -> Result<Vec<u8>> {
        let p = self.telemetry_path(id);
        fs::read(&p).with_context(|| format!("reading telemetry {}", p.display()))
    }

    /// Store a finished stage run; returns the checkpoint id.
    pub fn store(&self, key: &str, checkpoint: &[u8], telemetry: &[u8]) -> Result<String> {
        let id = Checkpoint::id_of(checkpoint);
        atomic_write(&self.telemetry_path(&id), telemetry)?;
        atomic_write(&self.checkpoint_path(&id), checkpoint)?;
        atomic_write(&self.run_path(key), id.as_bytes())?;
        Ok(id)
    }

    /// A checkpoint given as a file path or as an id (or unique id prefix)
    /// in this cache; returns its verified bytes and id.
    pub fn resolve(&self, what: &str) -> Result<(Vec<u8>, String)> {
        let p = Path::new(what);
        if p.is_file() {
            let id = p
                .file_stem()
                .map(|s| s.to_string_lossy().to_string())
                .context("checkpoint path has no file name")?;
            return Ok((read_verified_file(p, &id)?, id));
        }
        if what.len() < 4 || !what.chars().all(|c| c.is_ascii_hexdigit()) {
            bail!("`{what}` is neither a checkpoint file nor a checkpoint id (hex, at least 4 digits)");
        }
        let dir = self.root.join("checkpoints");
        let mut found = Vec::new();
        if let Ok(rd) = fs::read_dir(&dir) {
            for e in rd.flatten() {
                let name = e.file_name().to_string_lossy().to_string();
                if let Some(id) = name.strip_suffix(".ckpt") {
                    if id.starts_with(&what.to_ascii_lowercase()) {
                        found.push(id.to_string());
                    }
                }
            }
        }
        found.sort();
        match found.len() {
            0 => bail!("no checkpoint with id `{what}` in {}", dir.display()),
            1 => {
                let id = found.pop().unwrap();
                Ok((self.read_verified(&id)?, id))
            }
            n => bail!("id prefix `{what}` is ambiguous: {n} checkpoints match"),
        }
    }
}

fn read_verified_file(path: &Path, id: &str) -> Result<Vec<u8>> {
    let bytes = fs::read(path).with_context(|| format!("reading checkpoint {}", path.display()))?;
    let actual = Checkpoint::id_of(&bytes);
    if actual != id {
        bail!(
            "checkpoint {} is corrupt: its bytes hash to {actual}, not to its id {id}; refusing to use it",
            path.display()
        );
    }
    Ok(bytes)
}
