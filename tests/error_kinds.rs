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
        &["compress"][..],
        &["compress=1"][..],
        &[".stress=1"][..],
    ] {
        let e = run_err(sets, |_| {});
        assert_eq!(kind(&e), Some(Kind::BadInput), "{sets:?}: {e:#}");
    }
    let e = run_err(&[], |o| o.until = Some("nosuchstage".into()));
    assert_eq!(kind(&e), Some(Kind::BadInput), "{e:#}");
    assert!(
        format!("{e:#}").contains("stages: prepare, compress"),
        "{e:#}"
    );
    let e = run_err(&[], |o| o.threads = Some(0));
    assert_eq!(kind(&e), Some(Kind::BadInput), "{e:#}");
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

/// The CLI's exit code tells the kinds apart (and `--help` says which is
/// which).
#[test]
fn exit_codes_name_the_kind() {
    use common::{cli, stderr};
    let d = tempfile::tempdir().unwrap();
    let c = d.path().join("cache");
    let c = c.to_str().unwrap();
    let code = |args: &[&str]| cli(args).status.code();
    let run = |extra: &[&str]| {
        let mut a = vec![
            "run",
            "pipeline/oedometer.toml",
            "--scale",
            "smoke",
            "--cache",
            c,
        ];
        a.extend_from_slice(extra);
        code(&a)
    };
    assert_eq!(run(&["--set", "compress"]), Some(2), "malformed --set");
    assert_eq!(run(&["--until", "nosuchstage"]), Some(2), "unknown --until");
    assert_eq!(run(&["--threads", "0"]), Some(2), "--threads 0");
    assert_eq!(code(&["bench", "--steps", "0"]), Some(2), "bench --steps 0");
    assert_eq!(
        code(&["bench", "--threads", "0"]),
        Some(2),
        "bench --threads 0"
    );
    let o = cli(&["bench", "--only", "skins"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "bench --only skins without a checkpoint"
    );
    assert!(stderr(&o).contains("--checkpoint"), "{}", stderr(&o));
    let o = cli(&[
        "bench",
        "--only",
        "skins",
        "--checkpoint",
        "0",
        "--skins",
        "1",
        "--cache",
        c,
    ]);
    assert_eq!(o.status.code(), Some(2), "bench --skins 1");
    assert!(stderr(&o).contains("skins `1`"), "{}", stderr(&o));
    assert_eq!(run(&["--max-steps", "10"]), Some(3), "over budget");
    assert_eq!(run(&["--set", "prepare.dt_safety=8"]), Some(5), "unstable");
    let o = cli(&["inspect", "/etc/passwd"]);
    assert_eq!(o.status.code(), Some(4), "{}", stderr(&o));
    let help = common::stdout(&cli(&["--help"]));
    for line in [
        "2  bad input",
        "3  over budget",
        "4  cache trouble",
        "5  unstable",
    ] {
        assert!(help.contains(line), "--help lacks `{line}`:\n{help}");
    }
}
