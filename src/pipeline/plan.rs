//! `clathrate plan`: the stage runs of a pipeline (and of a sweep over
//! some of its params) as a job graph for an existing workflow engine,
//! Snakemake, so a user who outgrows one machine runs the same plan on a
//! cluster (Snakemake's SLURM executor) with every node sharing the cache.
//!
//! Checkpoint ids are known only after a stage has run, so each job is
//! named by its **chain key**, computable before anything runs: sha256 of
//! the scheme, the parent's chain key, the stage kind, the stage's
//! canonical params and the code fingerprint. Members of a sweep that share
//! their first stages share those jobs. A job runs `clathrate run
//! PIPELINE --until LABEL` with the member's `--set`s (its earlier stages
//! are cache hits by then) and writes `plan/<chain key>.done` holding the
//! run's output lines, so the checkpoint ids are those of a plain `run`.

use super::runner::{load_spec, RunOptions};
use super::spec::Scale;
use super::{sha256_hex, CODE_FINGERPRINT};
use anyhow::Result;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

const CHAIN_SCHEME: &[u8] = b"clathrate-chain-key-v1";

/// One job: a stage run of one sweep member.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Job {
    pub chain_key: String,
    pub parent: Option<String>,
    pub label: String,
    pub sets: Vec<String>,
}

/// Every combination of the sweep's values (`STAGE.KEY=v1,v2,...`), each
/// as a list of `--set`s after the fixed `sets`.
pub fn members(sets: &[String], sweeps: &[String]) -> Result<Vec<Vec<String>>> {
    let mut out = vec![sets.to_vec()];
    for s in sweeps {
        let Some((key, values)) = s.split_once('=') else {
            return Err(crate::error::bad_input(format!(
                "--sweep `{s}`: expected STAGE.KEY=V1,V2,..."
            )));
        };
        let values: Vec<&str> = values
            .split(',')
            .map(str::trim)
            .filter(|v| !v.is_empty())
            .collect();
        if values.is_empty() {
            return Err(crate::error::bad_input(format!("--sweep `{s}`: no values")));
        }
        out = out
            .into_iter()
            .flat_map(|m| {
                values.iter().map(move |v| {
                    let mut m = m.clone();
                    m.push(format!("{key}={v}"));
                    m
                })
            })
            .collect();
    }
    Ok(out)
}

/// The jobs of every member, deduplicated by chain key, in a stable order
/// (members in sweep order, stages in pipeline order).
pub fn jobs(path: &Path, scale: Scale, members: &[Vec<String>]) -> Result<Vec<Job>> {
    let mut seen = BTreeMap::new();
    let mut out = Vec::new();
    for m in members {
        let mut opts = RunOptions::new("", scale);
        opts.sets = m.clone();
        let spec = load_spec(path, &opts)?;
        let mut keys: Vec<String> = Vec::new();
        for (i, stage) in spec.stages.iter().enumerate() {
            let parent = spec.input_of(i).map(|j| keys[j].clone());
            let key = sha256_hex(&[
                CHAIN_SCHEME,
                parent.as_deref().unwrap_or("").as_bytes(),
                stage.params.kind().as_bytes(),
                &stage.params.canonical_bytes(),
                CODE_FINGERPRINT.as_bytes(),
            ]);
            if seen.insert(key.clone(), ()).is_none() {
                out.push(Job {
                    chain_key: key.clone(),
                    parent: parent.clone(),
                    label: stage.label.clone(),
                    sets: m.clone(),
                });
            }
            keys.push(key);
        }
    }
    Ok(out)
}

/// Quote for a shell command inside a Python string in the Snakefile;
/// braces doubled, since Snakemake formats `shell:` strings (`{output}`)
/// and a literal `{x}` in a path, label or value would be a placeholder.
fn shell_quote(s: &str) -> String {
    let s = s.replace('{', "{{").replace('}', "}}");
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// A Snakefile running `jobs` with `clathrate` (the binary's path as
/// given), `cache` shared by every job.
pub fn snakefile(
    jobs: &[Job],
    clathrate: &str,
    pipeline: &Path,
    scale: Scale,
    cache: &str,
) -> String {
    let scale = match scale {
        Scale::Smoke => "smoke",
        Scale::Full => "full",
    };
    let mut s = String::from(
        "# Written by `clathrate plan --snakemake`: one job per stage run, named by\n\
         # its chain key (computable before it runs); run with `snakemake --cores N`\n\
         # or a cluster executor, every node sharing the cache directory.\n\n",
    );
    let leaves: Vec<&Job> = jobs
        .iter()
        .filter(|j| {
            !jobs
                .iter()
                .any(|o| o.parent.as_deref() == Some(j.chain_key.as_str()))
        })
        .collect();
    s.push_str("rule all:\n    input:\n");
    for j in &leaves {
        let _ = writeln!(s, "        \"plan/{}.done\",", j.chain_key);
    }
    for j in jobs {
        let mut cmd = format!(
            "{} run {} --scale {scale} --until {} --cache {} --quiet",
            shell_quote(clathrate),
            shell_quote(&pipeline.to_string_lossy()),
            shell_quote(&j.label),
            shell_quote(cache)
        );
        for set in &j.sets {
            let _ = write!(cmd, " --set {}", shell_quote(set));
        }
        let _ = write!(cmd, " > {{output}}.tmp && mv {{output}}.tmp {{output}}");
        let _ = writeln!(s, "\nrule stage_{}:", &j.chain_key[..16]);
        if let Some(p) = &j.parent {
            let _ = writeln!(s, "    input: \"plan/{p}.done\"");
        }
        let _ = writeln!(s, "    output: \"plan/{}.done\"", j.chain_key);
        let _ = writeln!(s, "    shell: {}", python_string(&cmd));
    }
    s
}

/// A Python string literal (Snakemake files are Python).
fn python_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '"' => out.push_str("\\\""),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sweeps_are_the_cartesian_product_in_order() {
        let m = members(&["a.x=1".into()], &["b.y=1,2".into(), "c.z=3,4".into()]).unwrap();
        assert_eq!(m.len(), 4);
        assert_eq!(m[0], vec!["a.x=1", "b.y=1", "c.z=3"]);
        assert_eq!(m[3], vec!["a.x=1", "b.y=2", "c.z=4"]);
        assert!(members(&[], &["b.y".into()]).is_err());
    }

    #[test]
    fn strings_are_quoted_for_shell_and_python() {
        assert_eq!(shell_quote("it's"), "'it'\\''s'");
        assert_eq!(shell_quote("c{x}"), "'c{{x}}'");
        assert_eq!(python_string("a\"b\\c"), "\"a\\\"b\\\\c\"");
    }
}
