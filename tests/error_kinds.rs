//! Errors are typed (issue 11, item 6): a caller tells bad input, a budget
//! exceeded, an untrustworthy cache file and an unstable simulation apart
//! by kind, not by the words of the message.

mod common;

use clathrate::error::{kind, Kind};
use clathrate::pipeline::{run_pipeline, Cache, RunOptions, Scale};

fn run_err(sets: &[&str], tweak: impl FnOnce(&mut RunOptions)) -> anyhow::Error {
    let d = tempfile::tempdir().unwrap();
    let mut o = RunOptions::new(d.path().join("cache"), Scale::Smoke);
    o.sets = sets.iter().map(|s| s.to_string()).collect();
    tweak(&mut o);
    run_pipeline(&common::oedometer(), &o, |_| {}).expect_err("must fail")
}

#[test]
fn failures_have_kinds() {
    for sets in [
        &["compress.stress=-1"][..],
        &["compress.strss=1"][..],
        &["nosuchstage.x=1"][..],
        &["prepare.porosity=0.05", "prepare.r_min=5.5e-5"][..],
    ] {
        let e = run_err(sets, |_| {});
        assert_eq!(kind(&e), Some(Kind::BadInput), "{sets:?}: {e:#}");
    }
    let e = run_err(&[], |o| o.limits.max_steps = 10.0);
    assert_eq!(kind(&e), Some(Kind::OverBudget), "{e:#}");
    // Far beyond the critical time step the explicit scheme diverges.
    let e = run_err(&["prepare.dt_safety=8"], |_| {});
    assert_eq!(kind(&e), Some(Kind::Unstable), "{e:#}");

    let d = tempfile::tempdir().unwrap();
    let cache = d.path().join("cache");
    let r = common::run(&common::oedometer(), &cache, None, &[], None);
    let path = cache.join("checkpoints").join(format!("{}.ckpt", r[1].id));
    let mut bytes = std::fs::read(&path).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x40;
    std::fs::write(&path, &bytes).unwrap();
    let e = Cache::new(&cache).load(&r[1].id).expect_err("corrupt");
    assert_eq!(kind(&e), Some(Kind::Cache), "{e:#}");
    let e = Cache::new(&cache)
        .resolve("/etc/passwd")
        .expect_err("not a checkpoint");
    assert_eq!(kind(&e), Some(Kind::Cache), "{e:#}");
}
