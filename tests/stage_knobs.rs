//! Issue 17, item 3: a stage's integration knobs (damping, dt_safety,
//! max_overlap_ratio, mass_scale, wall control) stay in that stage. The
//! runner pushes them onto the stage's input and pops them off its output
//! (`model::integration`), so `--set STAGE.KNOB=…` on stage N changes the
//! *state* that later stages start from, but nothing else they inherit:
//! the settings, the materials, the interaction table, the agitation and
//! the wall servos of every stage from N on are byte-identical to the run
//! without the `--set`. One exception is made for what a *later* compress
//! stage derives from the state it starts from: the servo speed cap it
//! installs (max_wall_step × r_min / Δt of its input) follows that state,
//! so below such a stage the caps are compared by target and gain only.
//!
//! Before this, compress's servo speed cap was computed from its own
//! (knob-scaled) time step and stayed in the scene, so
//! `--set settle.dt_safety=…` changed a later `grow` with walls = "keep".
//!
//! `prepare`'s damping and dt_safety are not stage knobs: they *are* the
//! scene's settings, the output of that stage.

mod common;

use clathrate::model::Scene;
use clathrate::pipeline::{PipelineSpec, Scale};
use std::path::Path;

/// The bytes of what a later stage inherits besides the mechanical state;
/// without the servos' speed caps unless `caps`.
fn inherited(scene: &Scene, caps: bool) -> Vec<u8> {
    let servos: Vec<_> = (0..scene.walls.walls.len())
        .map(|w| {
            scene
                .servo_of(w)
                .map(|s| (s.target_stress, s.gain, caps.then_some(s.max_speed)))
        })
        .collect();
    let agitation: Vec<_> = scene.agitations().collect();
    let cfg = bincode::config::standard();
    let mut b = Vec::new();
    for part in [
        bincode::serde::encode_to_vec(&scene.settings, cfg).unwrap(),
        bincode::serde::encode_to_vec(&scene.kinds, cfg).unwrap(),
        bincode::serde::encode_to_vec(&scene.interactions, cfg).unwrap(),
        bincode::serde::encode_to_vec(&agitation, cfg).unwrap(),
        bincode::serde::encode_to_vec(&servos, cfg).unwrap(),
    ] {
        b.extend((part.len() as u64).to_le_bytes());
        b.extend(part);
    }
    b
}

/// Labels of `stage` and every stage that descends from it, each with
/// whether no compress stage lies between them (its servo caps are then
/// `stage`'s own or inherited from it).
fn from_on(path: &Path, stage: &str) -> Vec<(String, bool)> {
    let spec = PipelineSpec::load(path, Scale::Smoke, &[]).unwrap();
    let n = spec.stages.iter().position(|s| s.label == stage).unwrap();
    (0..spec.stages.len())
        .filter_map(|i| {
            let (mut at, mut caps) = (Some(i), true);
            while let Some(j) = at {
                if j == n {
                    return Some((spec.stages[i].label.clone(), caps));
                }
                caps &= spec.stages[j].params.kind() != "compress";
                at = spec.input_of(j);
            }
            None
        })
        .collect()
}

/// Run `path` plain and with each `--set`; every stage from the set's stage
/// on must inherit the same bytes, and its state must differ somewhere
/// (the knob did act).
fn knobs_stay_in_their_stage(path: &Path, sets: &[(&str, &str)]) {
    let d = tempfile::tempdir().unwrap();
    let cache = d.path();
    let base = common::run(path, cache, Some(2), &[], None);
    let inherited_of = |id: &str, caps| inherited(&common::load(cache, id).scene, caps);
    for (stage, knob) in sets {
        let set = format!("{stage}.{knob}");
        let runs = common::run(path, cache, Some(2), &[set.as_str()], None);
        let labels = from_on(path, stage);
        let mut moved = false;
        for (label, caps) in &labels {
            let a = base.iter().find(|r| &r.label == label).unwrap();
            let b = runs.iter().find(|r| &r.label == label).unwrap();
            assert!(
                inherited_of(&a.id, *caps) == inherited_of(&b.id, *caps),
                "--set {set}: stage `{label}` inherits changed settings, materials, laws, agitation or servos"
            );
            moved |= a.id != b.id;
        }
        assert!(moved, "--set {set} changed no state: the knob did not act");
    }
}

#[test]
fn knobs_of_compress_and_grow_stay_in_their_stage_through_the_oedometer_tree() {
    knobs_stay_in_their_stage(
        &common::root().join("pipeline/oedometer_hydrate.toml"),
        &[
            ("settle", "dt_safety=0.15"),
            ("settle", "damping=0.5"),
            ("settle", "mass_scale=4"),
            ("nucleate", "dt_safety=0.15"),
            ("nucleate", "damping=0.3"),
            ("nucleate", "max_overlap_ratio=0.45"),
            ("early_grow_2", "dt_safety=0.15"),
            ("early_relax", "mass_scale=2"),
            ("late_load_1", "dt_safety=0.15"),
        ],
    );
}

#[test]
fn knobs_of_cycle_stay_in_their_stage() {
    let d = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(common::oedometer()).unwrap()
        + r#"
[[stage]]
name = "cycle"
[stage.params]
steps = 300
[[stage]]
name = "reload"
kind = "compress"
[stage.params]
stress = 1.5e5
"#;
    let path = d.path().join("oedometer_cycle.toml");
    std::fs::write(&path, text).unwrap();
    knobs_stay_in_their_stage(
        &path,
        &[("cycle", "dt_safety=0.1"), ("cycle", "damping=0.2")],
    );
}
