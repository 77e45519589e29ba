//! `clathrate status PIPELINE`: for each stage, hit or miss and, for a
//! miss, why — which params, parent or code fingerprint differ from the
//! nearest cached run of the same stage kind (like `dvc status`). Nothing
//! is run or written.

use super::cache::Cache;
use super::checkpoint::{Checkpoint, Provenance};
use super::runner::{cache_key, load_spec, provenance_of, snapshot_file, RunOptions};
use crate::stages::resume::saved_at;
use anyhow::Result;
use std::path::Path;

/// One stage's line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StageStatus {
    pub label: String,
    /// `Some(id)` on a hit.
    pub hit: Option<String>,
    /// Why it is a miss (empty on a hit).
    pub reason: String,
}

impl std::fmt::Display for StageStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.hit {
            Some(id) => write!(f, "{} hit {id}", self.label),
            None => write!(f, "{} miss: {}", self.label, self.reason),
        }
    }
}

/// Leaf values of a JSON tree as (dotted path, value).
fn leaves(v: &serde_json::Value, path: String, out: &mut Vec<(String, String)>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                leaves(x, p, out);
            }
        }
        other => out.push((path, other.to_string())),
    }
}

/// The params that differ between two provenance JSONs: `key` (a → b).
fn param_diffs(cached: &str, wanted: &str) -> Vec<String> {
    let parse = |s: &str| {
        let v: serde_json::Value = serde_json::from_str(s).unwrap_or_default();
        // Drop the registry's variant wrapper ({"Prepare": {...}}).
        let inner = v
            .as_object()
            .and_then(|m| m.values().next().cloned())
            .unwrap_or(v);
        let mut out = Vec::new();
        leaves(&inner, String::new(), &mut out);
        out.into_iter()
            .collect::<std::collections::BTreeMap<_, _>>()
    };
    let (a, b) = (parse(cached), parse(wanted));
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| {
            let show = |v: Option<&String>| v.cloned().unwrap_or_else(|| "(absent)".into());
            format!("`{k}` ({} → {})", show(a.get(k)), show(b.get(k)))
        })
        .collect()
}

/// Why `wanted` is a miss, against the cached checkpoints' provenance.
fn explain(cached: &[(String, Provenance)], wanted: &Provenance) -> String {
    let same_kind: Vec<&(String, Provenance)> = cached
        .iter()
        .filter(|(_, p)| p.stage == wanted.stage)
        .collect();
    let scored = same_kind.iter().map(|(id, p)| {
        let params = param_diffs(&p.params_json, &wanted.params_json);
        let parent = p.parent != wanted.parent;
        let code = p.code_fingerprint != wanted.code_fingerprint;
        let score = params.len() + 100 * parent as usize + 10 * code as usize;
        (score, id, params, parent, code)
    });
    let Some((_, id, params, parent, code)) = scored.min_by_key(|s| (s.0, s.1.clone())) else {
        return format!("no cached `{}` run", wanted.stage);
    };
    let mut why = Vec::new();
    if !params.is_empty() {
        why.push(format!("params {}", params.join(", ")));
    }
    if parent {
        why.push(format!(
            "parent ({} → {})",
            id_short(id_parent(cached, id)),
            id_short(wanted.parent.as_deref())
        ));
    }
    if code {
        why.push("code fingerprint (built from other simulation sources)".into());
    }
    if why.is_empty() {
        return format!("the same run's checkpoint {} is cached, but its run record is missing or does not verify", &id[..12]);
    }
    format!(
        "nearest cached run {} differs in {}",
        &id[..12],
        why.join("; ")
    )
}

fn id_parent<'a>(cached: &'a [(String, Provenance)], id: &str) -> Option<&'a str> {
    cached
        .iter()
        .find(|(i, _)| i == id)
        .and_then(|(_, p)| p.parent.as_deref())
}

fn id_short(id: Option<&str>) -> String {
    id.map_or("none".into(), |s| s[..s.len().min(12)].to_string())
}

/// Provenance of every checkpoint in the cache that decodes and verifies.
fn cached_provenance(cache: &Cache) -> Vec<(String, Provenance)> {
    let Ok(rd) = std::fs::read_dir(cache.root.join("checkpoints")) else {
        return Vec::new();
    };
    let mut ids: Vec<String> = rd
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            e.file_name()
                .to_string_lossy()
                .strip_suffix(".ckpt")
                .map(str::to_string)
        })
        .collect();
    ids.sort();
    ids.into_iter()
        .filter_map(|id| {
            let bytes = cache.read_verified(&id).ok()?;
            Some((id, Checkpoint::decode(&bytes).ok()?.provenance))
        })
        .collect()
}

/// What a miss's run would continue from: its in-stage snapshot, if any.
fn snapshot_note(cache: &Cache, key: &str) -> String {
    let f = snapshot_file(cache, key);
    if !f.path.exists() {
        return String::new();
    }
    match saved_at(&f) {
        Ok((k, step)) => format!(
            "; a run continues from its in-stage snapshot at loop step {k} (scene step {step})"
        ),
        Err(e) => format!("; its in-stage snapshot would be ignored ({e:#})"),
    }
}

/// Hit or miss, and why, for every stage of `path` (up to `--until`).
pub fn status(path: &Path, opts: &RunOptions) -> Result<Vec<StageStatus>> {
    let spec = load_spec(path, opts)?;
    let cache = Cache::new(&opts.cache);
    let mut cached = None;
    let mut out = Vec::new();
    // Per stage: its cached id, or the label of the miss that blocks it.
    let mut found: Vec<Result<String, String>> = Vec::new();
    for (i, stage) in spec.stages.iter().enumerate() {
        let (input, blocked) = match spec.input_of(i).map(|j| &found[j]) {
            None => (None, None),
            Some(Ok(id)) => (Some(id.clone()), None),
            Some(Err(b)) => (None, Some(b.clone())),
        };
        let line = if let Some(b) = &blocked {
            StageStatus {
                label: stage.label.clone(),
                hit: None,
                reason: format!("its input stage `{b}` is a miss"),
            }
        } else {
            let wanted = provenance_of(&stage.params, input.clone());
            let key = cache_key(&stage.params, input.as_deref());
            // `status` runs nothing: an untrusted entry is its line's
            // reason, not a "recomputing" warning.
            match cache.check_entry(&key, &wanted)? {
                Ok(Some(id)) => StageStatus {
                    label: stage.label.clone(),
                    hit: Some(id),
                    reason: String::new(),
                },
                Err(e) => StageStatus {
                    label: stage.label.clone(),
                    hit: None,
                    reason: format!("cached entry not trusted, a run would recompute it: {e:#}"),
                },
                Ok(None) => {
                    let all = cached.get_or_insert_with(|| cached_provenance(&cache));
                    let mut reason = explain(all, &wanted);
                    reason.push_str(&snapshot_note(&cache, &key));
                    StageStatus {
                        label: stage.label.clone(),
                        hit: None,
                        reason,
                    }
                }
            }
        };
        found.push(match (&line.hit, blocked) {
            (Some(id), _) => Ok(id.clone()),
            (None, Some(b)) => Err(b),
            (None, None) => Err(stage.label.clone()),
        });
        out.push(line);
        if opts.until.as_deref() == Some(stage.label.as_str()) {
            break;
        }
    }
    Ok(out)
}
