//! Helpers shared by the integration tests.
#![allow(dead_code)]

use clathrate::pipeline::{run_pipeline, Cache, Checkpoint, RunOptions, Scale, StageResult};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn oedometer() -> PathBuf {
    root().join("pipeline/oedometer.toml")
}

/// Run the smoke scale of a pipeline into `cache`.
pub fn run(
    pipeline: &Path,
    cache: &Path,
    threads: Option<usize>,
    sets: &[&str],
    until: Option<&str>,
) -> Vec<StageResult> {
    let mut o = RunOptions::new(cache, Scale::Smoke);
    o.threads = threads;
    o.sets = sets.iter().map(|s| s.to_string()).collect();
    o.until = until.map(str::to_string);
    run_pipeline(pipeline, &o, |_| {}).expect("pipeline runs")
}

pub fn load(cache: &Path, id: &str) -> Checkpoint {
    Cache::new(cache).load(id).expect("checkpoint loads")
}

/// The clathrate binary with `args`, run in the crate root.
pub fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_clathrate"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("binary runs")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string()
}

/// Every file under `dir` (relative path, bytes), sorted.
pub fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<(String, Vec<u8>)>) {
        let mut es: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        es.sort();
        for e in es {
            if e.is_dir() {
                walk(base, &e, out);
            } else {
                let rel = e.strip_prefix(base).unwrap().to_string_lossy().to_string();
                out.push((rel, std::fs::read(&e).unwrap()));
            }
        }
    }
    let mut out = Vec::new();
    if dir.exists() {
        walk(dir, dir, &mut out);
    }
    out
}

/// Names of the files in a cache sub-folder, temporaries included.
pub fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.map(|e| e.unwrap().file_name().to_string_lossy().to_string())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// A Python virtual environment under `target/<name>` with `package` from
/// PyPI, made on first use and reused; `Some(bin/<exe>)` when `probe`
/// (arguments to that executable) succeeds, else `None` with the reason
/// printed (tests that need it then pass unchecked).
pub fn python_tool(name: &str, package: &str, exe: &str, probe: &[&str]) -> Option<PathBuf> {
    let venv = root().join("target").join(name);
    let bin = venv.join("bin").join(exe);
    let works = |b: &PathBuf| {
        Command::new(b)
            .args(probe)
            .output()
            .is_ok_and(|o| o.status.success())
    };
    if works(&bin) {
        return Some(bin);
    }
    let made = Command::new("python3")
        .args(["-m", "venv"])
        .arg(&venv)
        .status()
        .is_ok_and(|s| s.success())
        && Command::new(venv.join("bin/pip"))
            .args(["install", "-q", package])
            .status()
            .is_ok_and(|s| s.success());
    if made && works(&bin) {
        Some(bin)
    } else {
        eprintln!(
            "skipped: could not make a Python virtual environment with `{package}` from PyPI"
        );
        None
    }
}

/// The smoke-scale `tension` state: a 24 × 12 r_max slab, 4000 steps to
/// equilibrate and 4000 to hold in four blocks.
pub fn smoke_tension() -> clathrate::experiments::tension::TensionParams {
    let mut p: clathrate::experiments::tension::TensionParams = serde_json::from_str("{}").unwrap();
    p.slab_width = 24.0;
    p.slab_thickness = 12.0;
    p.equilibrate = 4000;
    p.hold = 4000;
    p.every = 20;
    p.blocks = 4;
    p
}
