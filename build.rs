//! Computes the code fingerprint (`src/code_fingerprint.rs`: every source
//! file under `src/` but the non-simulating ones, and Cargo.lock). Figures,
//! CLI, bench and analysis code are left out on purpose: editing them must
//! not invalidate cached checkpoints.

#[path = "src/code_fingerprint.rs"]
#[allow(dead_code)]
mod code_fingerprint;

use std::path::Path;

fn main() {
    // Any change under src/ reruns this script (a new file included); the
    // fingerprint itself ignores the non-simulating files.
    println!("cargo:rerun-if-changed=src");
    for extra in code_fingerprint::EXTRA_HASHED {
        println!("cargo:rerun-if-changed={extra}");
    }
    let fp = code_fingerprint::fingerprint(Path::new(".")).expect("read the source tree");
    println!("cargo:rustc-env=CLATHRATE_CODE_FINGERPRINT={fp}");
}
