//! The code fingerprint that every cache key holds: sha256 over the paths
//! and contents of every *simulating* source file and Cargo.lock, in sorted
//! order. The file set is derived from the source tree: everything under
//! `src/` except the modules listed in [`NON_SIMULATING`] — code that reads
//! results or talks to the user and never feeds back into a state. A new
//! module is hashed unless it is added to that list on purpose, so a file
//! the stages come to depend on cannot be forgotten (the old hand list of
//! hashed folders missed `analysis::pores`, which places the nuclei).
//!
//! `build.rs` includes this file to compute the fingerprint at build time;
//! the library includes it so tests can compute the fingerprint of a
//! scratch copy of the tree and check the import rule
//! (`tests/code_fingerprint.rs`): no hashed file may use a module of
//! [`NON_SIMULATING`].
//!
//! Only `std`, `sha2` and `hex` are used: the build script has no other
//! dependency.

use sha2::{Digest, Sha256};
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// Paths under the crate root that do not simulate: the CLI, figures,
/// benchmarks, export, progress display and stdout, the read-only analyses
/// (figures, `diff`, `inspect`), and the reporting commands of the
/// pipeline. A folder stands for everything in it.
pub const NON_SIMULATING: &[&str] = &[
    "src/main.rs",
    "src/figures",
    "src/bench",
    "src/analysis",
    "src/export.rs",
    "src/progress.rs",
    "src/output.rs",
    "src/pipeline/diff.rs",
    "src/pipeline/status.rs",
    "src/pipeline/plan.rs",
];

/// Files outside `src/` that the fingerprint covers (the exact versions
/// of every dependency).
pub const EXTRA_HASHED: &[&str] = &["Cargo.lock"];

/// Whether `rel` (a path relative to the crate root, `/`-separated) is in
/// the non-simulating set.
pub fn is_non_simulating(rel: &str) -> bool {
    NON_SIMULATING
        .iter()
        .any(|n| rel == *n || rel.starts_with(&format!("{n}/")))
}

fn collect(root: &Path, dir: &Path, out: &mut Vec<String>) -> io::Result<()> {
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)?
        .map(|e| e.map(|e| e.path()))
        .collect::<io::Result<_>>()?;
    entries.sort();
    for e in entries {
        let rel = e
            .strip_prefix(root)
            .expect("under the root")
            .to_string_lossy()
            .replace('\\', "/");
        if is_non_simulating(&rel) {
            continue;
        }
        if e.is_dir() {
            collect(root, &e, out)?;
        } else if e.is_file() {
            out.push(rel);
        }
    }
    Ok(())
}

/// The hashed files, relative to `root`, in the order they are hashed:
/// `src/` (sorted, depth first) then [`EXTRA_HASHED`].
pub fn hashed_files(root: &Path) -> io::Result<Vec<String>> {
    let mut files = Vec::new();
    collect(root, &root.join("src"), &mut files)?;
    files.extend(EXTRA_HASHED.iter().map(|s| s.to_string()));
    Ok(files)
}

/// The fingerprint of the tree at `root`: the first 16 hex digits of the
/// sha256 of every hashed file's length-prefixed path and contents.
pub fn fingerprint(root: &Path) -> io::Result<String> {
    let mut hasher = Sha256::new();
    for rel in hashed_files(root)? {
        hasher.update((rel.len() as u64).to_le_bytes());
        hasher.update(rel.as_bytes());
        let data = fs::read(root.join(&rel))?;
        hasher.update((data.len() as u64).to_le_bytes());
        hasher.update(&data);
    }
    Ok(hex::encode(hasher.finalize())[..16].to_string())
}
