//! Issue 12 at smoke scale: the branched oedometer pipeline (early and
//! late growth share the cached trunk), the fabric pipeline, byte-identical
//! reruns and 1 vs 2 threads, and the `after` key's errors.

mod common;

use clathrate::model::Role;
use clathrate::pipeline::{PipelineSpec, Scale};
use common::{load, root, run, tree};

fn oedometer_hydrate() -> std::path::PathBuf {
    root().join("pipeline/oedometer_hydrate.toml")
}

fn fabric() -> std::path::PathBuf {
    root().join("pipeline/fabric.toml")
}

fn fabric_thesis() -> std::path::PathBuf {
    root().join("pipeline/fabric_thesis.toml")
}

fn id<'a>(r: &'a [clathrate::pipeline::StageResult], label: &str) -> &'a str {
    &r.iter().find(|s| s.label == label).expect(label).id
}

fn hydrate_area(c: &clathrate::pipeline::Checkpoint) -> f64 {
    let p = &c.scene.particles;
    (0..p.len())
        .filter(|&i| c.scene.role_of(i) == Role::Hydrate)
        .map(|i| std::f64::consts::PI * p.radius[i] * p.radius[i])
        .sum()
}

#[test]
fn oedometer_branches_share_the_trunk_and_end_with_the_same_hydrate() {
    let dir = tempfile::tempdir().unwrap();
    let all = run(&oedometer_hydrate(), dir.path(), Some(2), &[], None);
    // The late branch's first load continues from `nucleate`, the
    // reference from `settle` (not from the stage before them in the file).
    let parent = |label: &str| {
        load(dir.path(), id(&all, label))
            .provenance
            .parent
            .expect("has a parent")
    };
    assert_eq!(parent("late_load_1"), id(&all, "nucleate"));
    assert_eq!(parent("early_grow_1"), id(&all, "nucleate"));
    assert_eq!(parent("reference_load_1"), id(&all, "settle"));
    assert_eq!(parent("late_grow_1"), id(&all, "late_load_4"));
    assert_eq!(parent("early_load_1"), id(&all, "early_relax"));
    // Same hydrate amount at the end of both branches (each grow stage stops
    // at its target area; the loads do not change it).
    let early = hydrate_area(&load(dir.path(), id(&all, "early_load_4")));
    let late = hydrate_area(&load(dir.path(), id(&all, "late_relax")));
    assert!(
        early > 0.0 && (early - late).abs() < 0.01 * early,
        "{early} vs {late}"
    );
    let reference = load(dir.path(), id(&all, "reference_load_4"));
    assert_eq!(hydrate_area(&reference), 0.0);

    // Running one branch alone (--until) reuses every cached trunk stage
    // and runs only that branch's ancestors.
    let late = run(
        &oedometer_hydrate(),
        dir.path(),
        Some(1),
        &[],
        Some("late_relax"),
    );
    assert!(late.iter().all(|s| s.hit), "{late:?}");
    assert!(!late.iter().any(|s| s.label.starts_with("early")));
    assert_eq!(late.first().unwrap().label, "prepare");

    // `status` follows the tree: with late_grow_4 changed, that stage and
    // the one after it (late_relax, its descendant) miss — blamed on the
    // changed params and on the miss above — and nothing else does.
    let mut o = clathrate::pipeline::RunOptions::new(dir.path(), clathrate::pipeline::Scale::Smoke);
    o.sets = vec!["late_grow_4.seed=2".into()];
    let st = clathrate::pipeline::status::status(&oedometer_hydrate(), &o).unwrap();
    for s in &st {
        let miss = s.label == "late_grow_4" || s.label == "late_relax";
        assert_eq!(s.hit.is_none(), miss, "{}: {}", s.label, s.reason);
    }
    let relax = st.iter().find(|s| s.label == "late_relax").unwrap();
    assert!(relax.reason.contains("late_grow_4"), "{}", relax.reason);

    // A changed late growth reruns the late growth only: the trunk, both
    // loads and the early branch hit.
    let changed = run(
        &oedometer_hydrate(),
        dir.path(),
        Some(2),
        &["late_grow_4.seed=2"],
        None,
    );
    for s in &changed {
        let rerun = s.label == "late_grow_4" || s.label == "late_relax";
        assert_eq!(s.hit, !rerun, "{}", s.label);
    }
}

#[test]
fn both_hydrate_pipelines_rerun_byte_identically_on_1_and_2_threads() {
    for path in [oedometer_hydrate(), fabric(), fabric_thesis()] {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let ra = run(&path, a.path(), Some(1), &[], None);
        let rb = run(&path, b.path(), Some(2), &[], None);
        assert_eq!(ra, rb, "{}", path.display());
        let files = |d: &std::path::Path| {
            tree(&d.join("checkpoints"))
                .into_iter()
                .chain(tree(&d.join("telemetry")))
                .collect::<Vec<_>>()
        };
        assert!(files(a.path()) == files(b.path()), "{}", path.display());
        // A rerun is all hits, same ids.
        let again = run(&path, a.path(), Some(2), &[], None);
        assert!(again.iter().all(|s| s.hit));
        assert_eq!(
            again.iter().map(|s| &s.id).collect::<Vec<_>>(),
            ra.iter().map(|s| &s.id).collect::<Vec<_>>()
        );
    }
}

#[test]
fn fabric_growth_reaches_each_recorded_area_with_a_fixed_disk_size() {
    let dir = tempfile::tempdir().unwrap();
    let all = run(&fabric(), dir.path(), Some(2), &["plates.length=5"], None);
    let spec = PipelineSpec::load(&fabric(), Scale::Smoke, &[]).unwrap();
    let mut last = 0.0;
    for s in spec.stages.iter().filter(|s| s.label.starts_with("grow_")) {
        let c = load(dir.path(), id(&all, &s.label));
        let box_area = c.scene.box_area();
        let clathrate::registry::StageParams::Grow(g) = &s.params else {
            panic!("grow stage")
        };
        let f = hydrate_area(&c) / box_area;
        assert!(f >= g.target_area_fraction && f > last, "{}: {f}", s.label);
        last = f;
        // Disk size from `max_radius`, not from the 5-member plates' grains.
        let p = &c.scene.particles;
        let rmax = (0..p.len())
            .filter(|&i| c.scene.role_of(i) == Role::Hydrate)
            .map(|i| p.radius[i])
            .fold(0.0, f64::max);
        assert!(
            rmax <= 3.0e-7 * (1.0 + 1e-6) && rmax > 0.4 * 3.0e-7,
            "{rmax}"
        );
    }
}

#[test]
fn after_must_name_an_earlier_stage_that_gives_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let write = |body: &str| {
        let p = dir.path().join("p.toml");
        std::fs::write(&p, format!("name = \"t\"\n{body}")).unwrap();
        p
    };
    let prepare = "[[stage]]\nname = \"prepare\"\n[stage.params]\nwidth = 1e-3\nheight = 1e-3\nr_min = 4e-5\nr_max = 5e-5\n[stage.params.material]\nkn = 1e8\nks = 1e8\nfriction = 0.5\ndensity = 2650.0\n[stage.params.wall]\nkn = 1e8\n";
    let err = |p: &std::path::Path| {
        format!(
            "{:#}",
            PipelineSpec::load(p, Scale::Smoke, &[]).unwrap_err()
        )
    };
    let later = write(&format!(
        "{prepare}[[stage]]\nname = \"a\"\nkind = \"cycle\"\nafter = \"b\"\n[stage.params]\nsteps = 1\n[[stage]]\nname = \"b\"\nkind = \"cycle\"\n[stage.params]\nsteps = 1\n"
    ));
    let m = err(&later);
    assert!(
        m.contains("`a`")
            && m.contains("\"b\"")
            && m.contains("not an earlier stage")
            && m.contains("p.toml:"),
        "{m}"
    );
    let no_input = write(&format!(
        "{prepare}{}",
        prepare.replace(
            "name = \"prepare\"",
            "name = \"again\"\nkind = \"prepare\"\nafter = \"prepare\""
        )
    ));
    let m = err(&no_input);
    assert!(m.contains("takes no input"), "{m}");
    let ok = write(&format!(
        "{prepare}[[stage]]\nname = \"a\"\nkind = \"cycle\"\n[stage.params]\nsteps = 1\n[[stage]]\nname = \"b\"\nkind = \"cycle\"\nafter = \"prepare\"\n[stage.params]\nsteps = 2\n"
    ));
    let spec = PipelineSpec::load(&ok, Scale::Smoke, &[]).unwrap();
    assert_eq!(spec.input_of(2), Some(0));
    assert_eq!(spec.input_of(1), Some(0));
    assert_eq!(spec.input_of(0), None);
}

#[test]
fn the_cluster_plan_follows_the_branches() {
    let jobs =
        clathrate::pipeline::plan::jobs(&oedometer_hydrate(), Scale::Smoke, &[vec![]]).unwrap();
    let key = |label: &str| {
        jobs.iter()
            .find(|j| j.label == label)
            .map(|j| j.chain_key.clone())
            .expect(label)
    };
    let parent = |label: &str| {
        jobs.iter()
            .find(|j| j.label == label)
            .and_then(|j| j.parent.clone())
            .expect(label)
    };
    assert_eq!(parent("late_load_1"), key("nucleate"));
    assert_eq!(parent("early_grow_1"), key("nucleate"));
    assert_eq!(parent("reference_load_1"), key("settle"));
    let spec = PipelineSpec::load(&oedometer_hydrate(), Scale::Smoke, &[]).unwrap();
    assert_eq!(
        jobs.len(),
        spec.stages.len(),
        "one job per stage, the trunk once"
    );
}

fn oedometer_thesis() -> std::path::PathBuf {
    root().join("pipeline/oedometer_thesis.toml")
}

#[test]
fn the_thesis_protocol_grows_early_hydrate_at_1_kpa_and_reruns_identically() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let all = run(&oedometer_thesis(), a.path(), Some(2), &[], None);
    let parent = |label: &str| {
        load(a.path(), id(&all, label))
            .provenance
            .parent
            .expect("has a parent")
    };
    // The nuclei go into the sample settled at 1 kPa, before any load step;
    // both hydrate branches start there, the reference from the sample
    // without nuclei.
    assert_eq!(parent("settle"), id(&all, "prepare"));
    assert_eq!(parent("nucleate"), id(&all, "settle"));
    assert_eq!(parent("early_grow_1"), id(&all, "nucleate"));
    assert_eq!(parent("late_load_1"), id(&all, "nucleate"));
    assert_eq!(parent("reference_load_1"), id(&all, "settle"));
    assert_eq!(parent("late_grow_1"), id(&all, "late_load_5"));
    // The early hydrate grew at the settle's 1 kPa: the platen's servo
    // target is still 1 kPa at the end of early growth.
    let grown = load(a.path(), id(&all, "early_grow_4"));
    let targets: Vec<f64> = grown
        .scene
        .fixes
        .iter()
        .filter_map(|f| match f {
            clathrate::model::Fix::Servo(s) => Some(s.servo.target_stress),
            _ => None,
        })
        .collect();
    assert_eq!(targets, vec![1.0e3], "servo targets after early growth");
    // Same hydrate amount at the end of both branches.
    let early = hydrate_area(&load(a.path(), id(&all, "early_load_5")));
    let late = hydrate_area(&load(a.path(), id(&all, "late_grow_4")));
    assert!(
        early > 0.0 && (early - late).abs() < 0.01 * early,
        "{early} vs {late}"
    );
    assert_eq!(
        hydrate_area(&load(a.path(), id(&all, "reference_load_5"))),
        0.0
    );
    // Byte-identical on one thread.
    let one = run(&oedometer_thesis(), b.path(), Some(1), &[], None);
    assert_eq!(all, one);
    let files = |d: &std::path::Path| {
        tree(&d.join("checkpoints"))
            .into_iter()
            .chain(tree(&d.join("telemetry")))
            .collect::<Vec<_>>()
    };
    assert!(files(a.path()) == files(b.path()));
}

/// The thesis' plates (issue 20): k disks of one radius in a row, the
/// prepared disks k × the members' radius (what p3-f7/f8 set per k).
#[test]
fn thesis_fabric_plates_are_k_disks_of_one_radius_in_a_row() {
    let dir = tempfile::tempdir().unwrap();
    let (r_min, r_max) = (4.0e-6 / 3.0, 2.0e-6);
    for k in [1u32, 5] {
        let kf = k as f64;
        let sets = [
            format!("prepare.r_min={:e}", r_min * kf),
            format!("prepare.r_max={:e}", r_max * kf),
            format!("plates.length={k}"),
        ];
        let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
        let all = run(&fabric_thesis(), dir.path(), Some(2), &sets, Some("bond"));
        let c = load(dir.path(), id(&all, "bond"));
        let s = &c.scene;
        let p = &s.particles;
        assert!(!s.clumps.is_empty());
        for clump in &s.clumps {
            assert_eq!(clump.members.len(), k as usize);
            let m: Vec<usize> = clump.members.iter().map(|&i| i as usize).collect();
            let r = p.radius[m[0]];
            // One member radius for every k: the members' range (within
            // the 2 % the radius expansion of `prepare` may move it).
            assert!(r >= r_min * 0.98 && r <= r_max * 1.02, "{r}");
            // In a row, touching: the end members 2 (k − 1) r apart.
            let far = m
                .iter()
                .flat_map(|&i| m.iter().map(move |&j| (p.pos[i] - p.pos[j]).norm()))
                .fold(0.0, f64::max);
            assert!((far - 2.0 * (kf - 1.0) * r).abs() < 1e-9 * r, "{far} {r}");
        }
        // The calibrated bonds of the file.
        assert!(!s.bonds.is_empty());
        assert!(s.bonds.iter().all(|b| b.tensile_strength == 0.25));
    }
}
