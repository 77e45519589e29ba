//! Pipeline files, cache keys, the checkpoint store, the runner and diff.

pub mod cache;
pub mod checkpoint;
pub mod diff;
pub mod legacy;
pub mod plan;
pub mod runner;
pub mod spec;
pub mod status;

pub use cache::Cache;
pub use checkpoint::{Checkpoint, Provenance};
pub use runner::{run_pipeline, RunOptions, StageResult};
pub use spec::{PipelineSpec, Scale};

/// Hash of the simulating sources (every file under `src/` but the
/// non-simulating ones of `crate::code_fingerprint`) and Cargo.lock,
/// computed at build time. Figure-only or CLI-only edits leave it
/// unchanged, so they never invalidate the cache.
pub const CODE_FINGERPRINT: &str = env!("CLATHRATE_CODE_FINGERPRINT");

/// Lower-case hex sha256.
pub fn sha256_hex(parts: &[&[u8]]) -> String {
    use sha2::{Digest, Sha256};
    let mut h = Sha256::new();
    for p in parts {
        // Length-prefix every part so concatenations cannot collide.
        h.update((p.len() as u64).to_le_bytes());
        h.update(p);
    }
    hex::encode(h.finalize())
}
