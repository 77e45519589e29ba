//! Checkpoints of format 1 (before the interaction table, issue 10 A6) and
//! format 2 (before fixes, issue 17) stay readable: the committed fixtures
//! — the smoke `plates` pipeline's prepared sample written by the format-1
//! code, and the smoke `pore_growth` grow stage (agitated hydrate, two
//! servo walls) written by the format-2 code — decode through the legacy
//! reader to exactly the simulated state the golden digests of those
//! stages recorded (the `pore_growth` pipeline has since moved to the fluid
//! hydrate: its state then is remade from the pipeline as it was,
//! `tests/fixtures/pore_growth_lockstep.toml`), and `inspect` and `diff` work across the formats; so
//! does a format-3 checkpoint (before kinds were data).

mod common;

use clathrate::analysis::state_digest::state_digest;
use clathrate::model::{KindId, PairLaw, Role};
use clathrate::pipeline::Checkpoint;

const ID: &str = "7d5013d1e1a26e4add30b6f86e8680a1895b66b41050ea8cfdb50a4d1edcf442";

fn fixture() -> String {
    format!("tests/fixtures/format1/{ID}.ckpt")
}

#[test]
fn a_format_1_checkpoint_reads_to_the_same_simulated_state() {
    let bytes = std::fs::read(common::root().join(fixture())).unwrap();
    assert_eq!(Checkpoint::id_of(&bytes), ID);
    let c = Checkpoint::decode(&bytes).unwrap();
    assert_eq!(c.format_version, 1);
    assert_eq!(
        c.derived_fields(),
        &["interactions", "next_id", "fixes", "kinds"]
    );
    let s = &c.scene;
    // One material of sediment: one kind, its springs the material's, and
    // the pair's linear contact those in series.
    assert_eq!(s.kinds.len(), 1);
    assert_eq!(s.kinds[0].role, Role::Sediment);
    assert_eq!(
        s.interactions.law(KindId(0), KindId(0)),
        Some(&PairLaw::linear_between(&s.kinds[0], &s.kinds[0]))
    );
    assert!(s.check_interactions().is_ok());
    assert_eq!(s.next_id, s.particles.id.iter().max().unwrap() + 1);
    let golden =
        std::fs::read_to_string(common::root().join("tests/golden/state_digests.txt")).unwrap();
    let want = golden
        .lines()
        .find(|l| l.starts_with("plates prepare "))
        .unwrap()
        .rsplit(' ')
        .next()
        .unwrap()
        .to_string();
    assert_eq!(state_digest(s), want);
}

#[test]
fn inspect_and_diff_work_across_formats() {
    let o = common::cli(&["inspect", &fixture()]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(common::stdout(&o).contains(
        "format       1 (read by the legacy reader; interactions, next_id, fixes, kinds derived)"
    ));
    // The same sample written by today's code.
    let dir = tempfile::tempdir().unwrap();
    let path = common::root().join("pipeline/plates.toml");
    let r = common::run(&path, dir.path(), None, &[], Some("prepare"));
    let now = dir.path().join(format!("checkpoints/{}.ckpt", r[0].id));
    let o = common::cli(&["diff", &fixture(), now.to_str().unwrap()]);
    let out = common::stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("format_version: 1 -> 4; format 1 lacks interactions, next_id, fixes, kinds"),
        "{out}"
    );
    // Only the format and provenance differ: no particle moved.
    assert!(!out.contains("interactions: ["), "{out}");
    assert!(!out.contains("displacement"), "{out}");
}

/// Golden digests of the stages the fixtures hold, stored before growth
/// per disk (issue 18): today's code makes them with `rate_dispersion` = 0.
const PORE_GROWTH_GROW_LOCKSTEP: &str =
    "3a3fa03a0c44889a9e0ed528ee652c57d40ec20162e0248ff24509b2f7dab1a5";
const FABRIC_GROW_1_LOCKSTEP: &str =
    "d33b1f98a258c32b952c09f33baa194e14705a884cd9d23cc80786b7d057bb4e";

const ID2: &str = "859c5d22451450ee81bce70497f16486e1623906ea94e756c11be8d12efc66e6";

fn fixture2() -> String {
    format!("tests/fixtures/format2/{ID2}.ckpt")
}

/// An upgraded old state `old` and the same stage run today, `now`: the
/// same kinds, laws and fixes. The simulated state itself is not compared
/// with today's run: since the Mie pass sums fixed-point forces (issue
/// 19) a hydrate stage moves by that rounding (its stored digest is
/// checked against the constant above). The upgraded state, written as a
/// format-4 checkpoint and read back, has the same digest, and 50 steps of
/// each give the same state (which differs from the start).
fn same_and_continues_alike(old: &clathrate::model::Scene, now: &Checkpoint) {
    assert_eq!(now.format_version, 4);
    assert_eq!(now.scene.kinds, old.kinds);
    assert_eq!(now.scene.interactions, old.interactions);
    assert_eq!(now.scene.fixes, old.fixes);
    let rewritten =
        Checkpoint::decode(&Checkpoint::new(now.provenance.clone(), old.clone()).encode())
            .expect("a format-4 checkpoint of the upgraded state reads back");
    assert_eq!(rewritten.format_version, 4);
    assert_eq!(state_digest(&rewritten.scene), state_digest(old));
    let (mut a, mut b) = (old.clone(), rewritten.scene.clone());
    let (mut wa, mut wb) = (
        clathrate::engine::Workspace::default(),
        clathrate::engine::Workspace::default(),
    );
    let dt = clathrate::engine::time_step(&a).unwrap();
    for _ in 0..50 {
        clathrate::engine::step(&mut a, &mut wa, dt).unwrap();
        clathrate::engine::step(&mut b, &mut wb, dt).unwrap();
    }
    assert_eq!(state_digest(&a), state_digest(&b));
    assert_ne!(
        state_digest(&a),
        state_digest(old),
        "the steps moved something"
    );
}

#[test]
fn a_format_2_checkpoint_reads_to_the_same_state_with_its_fixes_and_continues_alike() {
    use clathrate::model::{walls, Fix};
    let bytes = std::fs::read(common::root().join(fixture2())).unwrap();
    assert_eq!(Checkpoint::id_of(&bytes), ID2);
    let c = Checkpoint::decode(&bytes).unwrap();
    assert_eq!(c.format_version, 2);
    assert_eq!(c.derived_fields(), &["fixes", "kinds"]);
    let s = &c.scene;
    // The golden digest of that stage when the fixture was written (growth
    // in lock-step then: `rate_dispersion` = 0 now).
    assert_eq!(state_digest(s), PORE_GROWTH_GROW_LOCKSTEP);
    // Agitation first, then the servos in wall order.
    let tags: Vec<&str> = s.fixes.iter().map(Fix::tag).collect();
    assert_eq!(tags, ["agitation", "servo", "servo"]);
    // Sediment and hydrate materials: two kinds; the agitation names the
    // hydrate's.
    let names: Vec<&str> = s.kinds.iter().map(|k| k.name.as_str()).collect();
    assert_eq!(names, ["sediment", "hydrate"]);
    assert!(s.agitation_of(KindId(1)).is_some());
    assert!(s.servo_of(walls::RIGHT).is_some() && s.servo_of(walls::TOP).is_some());
    assert!(s.servo_of(walls::LEFT).is_none());

    // Today's code with lock-step growth makes the same state (as a
    // format-4 checkpoint), with the same kinds and laws; both continue
    // bit-identically.
    let dir = tempfile::tempdir().unwrap();
    let path = common::root().join("tests/fixtures/pore_growth_lockstep.toml");
    let r = common::run(&path, dir.path(), None, &[], None);
    let now = common::load(dir.path(), &r[2].id);
    same_and_continues_alike(s, &now);

    let o = common::cli(&["inspect", &fixture2()]);
    let out = common::stdout(&o);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(
        out.contains("format       2 (read by the legacy reader; fixes, kinds derived)"),
        "{out}"
    );
    assert!(out.contains("fixes        agitation of hydrate"), "{out}");
    assert!(out.contains("servo on the top wall"), "{out}");
    let fresh = dir.path().join(format!("checkpoints/{}.ckpt", r[2].id));
    let o = common::cli(&["diff", &fixture2(), fresh.to_str().unwrap()]);
    let out = common::stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("format_version: 2 -> 4; format 2 lacks fixes, kinds"),
        "{out}"
    );
    // The upgraded fixes are the ones today's code makes.
    assert!(!out.contains("fixes: ["), "{out}");
    // Particles moved by the fixed-point Mie rounding (issue 19): the
    // diff reports displacements, which are not compared here.
}

/// A checkpoint holding a fix this build does not know (a newer build's)
/// is refused with the fix's tag named, not misread.
#[test]
fn an_unknown_fix_in_a_checkpoint_is_a_named_error() {
    let bytes = std::fs::read(common::root().join(fixture2())).unwrap();
    let c = Checkpoint::decode(&bytes).unwrap();
    let mut native = Checkpoint::new(c.provenance.clone(), c.scene.clone()).encode();
    let tag = b"agitation";
    let at = native
        .windows(tag.len())
        .position(|w| w == tag)
        .expect("the tag is in the bytes");
    native[at..at + tag.len()].copy_from_slice(b"buoyancy_");
    let e = format!("{:#}", Checkpoint::decode(&native).unwrap_err());
    assert!(
        e.contains(
            "the checkpoint holds the fix `buoyancy_` (version 1), which this build does not know"
        ),
        "{e}"
    );
}

const ID3: &str = "468d0d7dd183e4409461371c05b42b04118b408727d2a81142e7ffec84b6cedc";

fn fixture3() -> String {
    format!("tests/fixtures/format3/{ID3}.ckpt")
}

/// Format 3 (before kinds were data): the smoke `fabric` pipeline's first
/// grow stage — bonded clay plates (rigid clumps) with agitated hydrate —
/// written by the format-3 code. Its materials and kind enum become kinds
/// with the laws of their pairs, which are the ones today's code makes,
/// and both continue bit-identically.
#[test]
fn a_format_3_checkpoint_reads_to_the_same_state_kinds_and_laws_and_continues_alike() {
    let bytes = std::fs::read(common::root().join(fixture3())).unwrap();
    assert_eq!(Checkpoint::id_of(&bytes), ID3);
    let c = Checkpoint::decode(&bytes).unwrap();
    assert_eq!(c.format_version, 3);
    assert_eq!(c.derived_fields(), &["kinds"]);
    let s = &c.scene;
    assert_eq!(state_digest(s), FABRIC_GROW_1_LOCKSTEP);
    let names: Vec<&str> = s.kinds.iter().map(|k| k.name.as_str()).collect();
    assert_eq!(names, ["sediment", "hydrate"]);
    assert!(!s.clumps.is_empty() && !s.bonds.is_empty());
    assert!(s.agitation_of(KindId(1)).is_some());

    let dir = tempfile::tempdir().unwrap();
    let path = common::root().join("pipeline/fabric.toml");
    let r = common::run(
        &path,
        dir.path(),
        None,
        &["grow_1.rate_dispersion=0"],
        Some("grow_1"),
    );
    let now = common::load(dir.path(), &r.last().unwrap().id);
    same_and_continues_alike(s, &now);

    let o = common::cli(&["inspect", &fixture3()]);
    let out = common::stdout(&o);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(
        out.contains("format       3 (read by the legacy reader; kinds derived)"),
        "{out}"
    );
    assert!(
        out.contains("kinds        sediment (sediment; kn "),
        "{out}"
    );
    let fresh = dir
        .path()
        .join(format!("checkpoints/{}.ckpt", r.last().unwrap().id));
    let o = common::cli(&["diff", &fixture3(), fresh.to_str().unwrap()]);
    let out = common::stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("format_version: 3 -> 4; format 3 lacks kinds"),
        "{out}"
    );
    assert!(!out.contains("kinds: ["), "{out}");
    assert!(!out.contains("interactions: ["), "{out}");
    // Particles moved by the fixed-point Mie rounding (issue 19): the
    // diff reports displacements, which are not compared here.
}
