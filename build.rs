//! Computes the code fingerprint: sha256 over the simulation sources and
//! Cargo.lock (paths and contents, in sorted order). Figures, CLI, bench and
//! analysis code are left out on purpose: editing them must not invalidate
//! cached checkpoints.

use sha2::{Digest, Sha256};
use std::fs;
use std::path::{Path, PathBuf};

const HASHED: &[&str] = &[
    "src/model",
    "src/engine",
    "src/experiments",
    "src/stages",
    "src/telemetry",
    "src/pipeline/checkpoint.rs",
    "src/pipeline/runner.rs",
    "Cargo.lock",
];

fn collect(p: &Path, out: &mut Vec<PathBuf>) {
    if p.is_dir() {
        let mut entries: Vec<PathBuf> = fs::read_dir(p)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for e in entries {
            collect(&e, out);
        }
    } else if p.is_file() {
        out.push(p.to_path_buf());
    }
}

fn main() {
    let mut files = Vec::new();
    for h in HASHED {
        println!("cargo:rerun-if-changed={h}");
        collect(Path::new(h), &mut files);
    }
    let mut hasher = Sha256::new();
    for f in &files {
        let rel = f.to_string_lossy().replace('\\', "/");
        hasher.update((rel.len() as u64).to_le_bytes());
        hasher.update(rel.as_bytes());
        let data = fs::read(f).unwrap();
        hasher.update((data.len() as u64).to_le_bytes());
        hasher.update(&data);
    }
    let digest = hex::encode(hasher.finalize());
    println!(
        "cargo:rustc-env=CLATHRATE_CODE_FINGERPRINT={}",
        &digest[..16]
    );
}
