//! `diff A B`: what changed between two checkpoints — provenance (params,
//! parent, code fingerprint) and state (counts, matched-particle
//! displacements, porosity, stresses, contacts).

use super::checkpoint::Checkpoint;
use crate::analysis::Summary;
use std::collections::BTreeMap;

fn flatten(prefix: &str, v: &serde_json::Value, out: &mut BTreeMap<String, String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&p, x, out);
            }
        }
        // Long arrays (explicit particle lists) compare as one value.
        other => {
            out.insert(prefix.to_string(), other.to_string());
        }
    }
}

/// Lines describing every difference; empty when the checkpoints are equal.
pub fn diff(a: &Checkpoint, b: &Checkpoint) -> Vec<String> {
    let mut out = Vec::new();
    physics(a, b, &mut out);
    provenance(a, b, &mut out);
    state(&a.scene, &b.scene, &mut out);
    displacement(&a.scene, &b.scene, &mut out);
    if out.is_empty() && a != b {
        out.push("state: other fields differ (velocities, walls, contact history or RNG)".into());
    }
    out
}

/// The format, the laws and the fixes.
fn physics(a: &Checkpoint, b: &Checkpoint, out: &mut Vec<String>) {
    if a.format_version != b.format_version {
        let lacks = |c: &Checkpoint| match c.derived_fields() {
            [] => String::new(),
            f => format!(
                "; format {} lacks {} (derived for the comparison)",
                c.format_version,
                f.join(", ")
            ),
        };
        out.push(format!(
            "format_version: {} -> {}{}{}",
            a.format_version,
            b.format_version,
            lacks(a),
            lacks(b)
        ));
    }
    if a.scene.kinds != b.scene.kinds {
        let show = |c: &Checkpoint| c.scene.describe_kinds().join("; ");
        out.push(format!("kinds: [{}] -> [{}]", show(a), show(b)));
    }
    if a.scene.interactions != b.scene.interactions {
        let show = |c: &Checkpoint| c.scene.describe_laws().join("; ");
        out.push(format!("interactions: [{}] -> [{}]", show(a), show(b)));
    }
    if a.scene.fixes != b.scene.fixes {
        let show = |c: &Checkpoint| {
            c.scene
                .fixes
                .iter()
                .map(|f| f.describe(&c.scene))
                .collect::<Vec<_>>()
                .join("; ")
        };
        out.push(format!("fixes: [{}] -> [{}]", show(a), show(b)));
    }
}

/// Stage, params, parent and code.
fn provenance(a: &Checkpoint, b: &Checkpoint, out: &mut Vec<String>) {
    let (pa, pb) = (&a.provenance, &b.provenance);
    if pa.stage != pb.stage {
        out.push(format!("provenance.stage: {} -> {}", pa.stage, pb.stage));
    }
    let (mut fa, mut fb) = (BTreeMap::new(), BTreeMap::new());
    flatten(
        "",
        &serde_json::from_str(&pa.params_json).unwrap_or_default(),
        &mut fa,
    );
    flatten(
        "",
        &serde_json::from_str(&pb.params_json).unwrap_or_default(),
        &mut fb,
    );
    let keys: std::collections::BTreeSet<&String> = fa.keys().chain(fb.keys()).collect();
    for k in keys {
        let (x, y) = (fa.get(k), fb.get(k));
        if x != y {
            let show = |v: Option<&String>| v.cloned().unwrap_or_else(|| "(absent)".into());
            out.push(format!("params.{k}: {} -> {}", show(x), show(y)));
        }
    }
    if pa.parent != pb.parent {
        out.push(format!(
            "provenance.parent: {:?} -> {:?}",
            pa.parent, pb.parent
        ));
    }
    if pa.code_fingerprint != pb.code_fingerprint {
        out.push(format!(
            "provenance.code_fingerprint: {} -> {}",
            pa.code_fingerprint, pb.code_fingerprint
        ));
    }
    if pa.code_version != pb.code_version {
        out.push(format!(
            "provenance.code_version: {} -> {}",
            pa.code_version, pb.code_version
        ));
    }
}

/// Clock, porosity, stresses, coordination, energy, counts, contacts.
fn state(sa: &crate::model::Scene, sb: &crate::model::Scene, out: &mut Vec<String>) {
    let (ma, mb) = (Summary::of(sa), Summary::of(sb));
    let mut num = |name: &str, x: f64, y: f64| {
        if x.to_bits() != y.to_bits() {
            let rel = if x != 0.0 {
                (y - x) / x.abs()
            } else {
                f64::NAN
            };
            out.push(format!("{name}: {x:.9e} -> {y:.9e} (relative {rel:+.3e})"));
        }
    };
    num("time", sa.time, sb.time);
    num("step", sa.step as f64, sb.step as f64);
    num("porosity", ma.porosity, mb.porosity);
    num("void_ratio", ma.void_ratio, mb.void_ratio);
    for (k, name) in ["xx", "xy", "yy"].iter().enumerate() {
        num(
            &format!("wall_stress.{name}"),
            ma.wall_stress[k],
            mb.wall_stress[k],
        );
        num(
            &format!("contact_stress.{name}"),
            ma.contact_stress[k],
            mb.contact_stress[k],
        );
    }
    num("coordination", ma.coordination, mb.coordination);
    num("kinetic_energy", ma.kinetic_energy, mb.kinetic_energy);
    let kinds: std::collections::BTreeSet<&String> =
        ma.per_kind.keys().chain(mb.per_kind.keys()).collect();
    for k in kinds {
        let (x, y) = (
            ma.per_kind.get(k).copied().unwrap_or(0),
            mb.per_kind.get(k).copied().unwrap_or(0),
        );
        if x != y {
            out.push(format!("count.{k}: {x} -> {y}"));
        }
    }
    if ma.pair_contacts != mb.pair_contacts || ma.wall_contacts != mb.wall_contacts {
        out.push(format!(
            "contacts: {} pair + {} wall -> {} pair + {} wall",
            ma.pair_contacts, ma.wall_contacts, mb.pair_contacts, mb.wall_contacts
        ));
    }
}

/// Displacement of particles matched by id, and the unmatched ones.
fn displacement(sa: &crate::model::Scene, sb: &crate::model::Scene, out: &mut Vec<String>) {
    let index_b: BTreeMap<u32, usize> = sb
        .particles
        .id
        .iter()
        .enumerate()
        .map(|(k, &id)| (id, k))
        .collect();
    let (mut matched, mut moved, mut sum, mut max, mut worst) =
        (0usize, 0usize, 0.0, 0.0_f64, 0u32);
    for (k, id) in sa.particles.id.iter().enumerate() {
        if let Some(&j) = index_b.get(id) {
            matched += 1;
            let d = (sb.particles.pos[j] - sa.particles.pos[k]).norm();
            if d > 0.0 {
                moved += 1;
            }
            sum += d;
            if d > max {
                max = d;
                worst = *id;
            }
        }
    }
    if moved > 0 {
        out.push(format!(
            "displacement: {moved} of {matched} matched particles moved; mean {:.3e} m, max {max:.3e} m (particle {worst})",
            sum / matched as f64
        ));
    }
    let unmatched = sa.particles.len() + sb.particles.len() - 2 * matched;
    if unmatched > 0 {
        out.push(format!(
            "particles: {unmatched} present in only one checkpoint"
        ));
    }
}
