//! Issue 10 A5: a stage-scoped knob stays in its stage. Before the fix,
//! `--set compress.dt_safety=0.1` in `plates.toml` also changed the time
//! step (and `compress.damping` the damping) of the later shear stage,
//! because compress wrote them into the scene's settings.

mod common;

#[test]
fn compress_time_step_and_damping_do_not_leak_into_later_stages() {
    let dir = tempfile::tempdir().unwrap();
    let path = common::root().join("pipeline/plates.toml");
    let sets = ["compress.dt_safety=0.1", "compress.damping=0.8"];
    let r = common::run(&path, dir.path(), None, &sets, Some("bond"));
    let prepared = common::load(dir.path(), &r[0].id).scene.settings;
    for stage in &r[1..] {
        let s = common::load(dir.path(), &stage.id).scene.settings;
        assert_eq!(
            s, prepared,
            "stage {} carries changed settings",
            stage.label
        );
    }
}
