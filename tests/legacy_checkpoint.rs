//! Checkpoints of format 1 (before the interaction table, issue 10 A6) stay
//! readable: the committed fixture — the smoke `plates` pipeline's prepared
//! sample, written by the format-1 code — decodes through the legacy
//! reader to exactly the simulated state the golden digest of that stage
//! records, and `inspect` and `diff` work across the two formats.

mod common;

use clathrate::analysis::state_digest::state_digest;
use clathrate::model::{PairLaw, ParticleKind};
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
    assert_eq!(c.derived_fields(), &["interactions", "next_id"]);
    let s = &c.scene;
    assert_eq!(
        s.interactions
            .law(ParticleKind::Sediment, ParticleKind::Sediment),
        Some(&PairLaw::LinearContact)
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
    assert!(common::stdout(&o)
        .contains("format       1 (read by the legacy reader; interactions, next_id derived)"));
    // The same sample written by today's code.
    let dir = tempfile::tempdir().unwrap();
    let path = common::root().join("pipeline/plates.toml");
    let r = common::run(&path, dir.path(), None, &[], Some("prepare"));
    let now = dir.path().join(format!("checkpoints/{}.ckpt", r[0].id));
    let o = common::cli(&["diff", &fixture(), now.to_str().unwrap()]);
    let out = common::stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}");
    assert!(
        out.contains("format_version: 1 -> 2; format 1 lacks interactions, next_id"),
        "{out}"
    );
    // Only the format and provenance differ: no particle moved.
    assert!(!out.contains("interactions: ["), "{out}");
    assert!(!out.contains("displacement"), "{out}");
}
