//! `clathrate status` (issue 11, item 11): hit or miss per stage and, for a
//! miss, the params that differ from the nearest cached run; exit 0 when
//! all is cached, 1 when a stage would run; nothing is run or written.

mod common;

use common::{cli, stdout};

#[test]
fn status_names_what_differs_and_runs_nothing() {
    let d = tempfile::tempdir().unwrap();
    let cache = d.path().join("cache");
    let c = cache.to_str().unwrap();
    let oed = "pipeline/oedometer.toml";
    let o = cli(&["status", oed, "--cache", c]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stdout(&o),
        "prepare miss: no cached `prepare` run\ncompress miss: its input stage `prepare` is a miss\n"
    );
    assert!(
        !cache.join("checkpoints").exists(),
        "status wrote into the cache"
    );

    let ran = common::run(&common::oedometer(), &cache, None, &[], None);
    let o = cli(&["status", oed, "--cache", c]);
    assert_eq!(o.status.code(), Some(0), "{}", common::stderr(&o));
    assert_eq!(
        stdout(&o),
        format!("prepare hit {}\ncompress hit {}\n", ran[0].id, ran[1].id)
    );

    let o = cli(&["status", oed, "--set", "compress.stress=2e5", "--cache", c]);
    assert_eq!(o.status.code(), Some(1));
    let s = stdout(&o);
    assert!(
        s.contains(&format!(
            "compress miss: nearest cached run {} differs in params `stress` (100000.0 → 200000.0)",
            &ran[1].id[..12]
        )),
        "{s}"
    );
    let o = cli(&["status", oed, "--set", "prepare.seed=7", "--cache", c]);
    let s = stdout(&o);
    assert!(
        s.contains("prepare miss: nearest cached run") && s.contains("`seed` (2007 → 7)"),
        "{s}"
    );
    assert!(
        s.contains("compress miss: its input stage `prepare` is a miss"),
        "{s}"
    );
    assert_eq!(common::names(&cache.join("checkpoints")).len(), 2);
}
