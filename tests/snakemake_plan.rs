//! `clathrate plan --snakemake` (issue 11, item 9): the stage runs of a
//! sweep as a Snakefile, run for real by Snakemake from PyPI (a virtual
//! environment the test makes under `target/`, reused later; without
//! Python or PyPI the test says so and passes unchecked). Its jobs end at
//! the checkpoint ids of plain `clathrate run`s, and members sharing their
//! first stages share those jobs.

mod common;

use std::path::PathBuf;
use std::process::Command;

fn snakemake() -> Option<PathBuf> {
    common::python_tool("py-snakemake", "snakemake", "snakemake", &["--version"])
}

/// Run `dir/Snakefile` with Snakemake on `cores`, asserting success;
/// false (the reason printed) where Snakemake cannot be installed.
fn run_snakefile(dir: &std::path::Path, cores: &str) -> bool {
    let Some(smk) = snakemake() else { return false };
    let o = Command::new(smk)
        .args(["--cores", cores, "-q", "-s", "Snakefile"])
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}\n{}",
        common::stdout(&o),
        common::stderr(&o)
    );
    true
}

#[test]
fn snakemake_runs_the_plan_to_the_ids_of_plain_runs() {
    let d = tempfile::tempdir().unwrap();
    let pipeline = common::oedometer();
    let o = common::cli(&[
        "plan",
        pipeline.to_str().unwrap(),
        "--sweep",
        "compress.stress=5e4,1e5",
        "--snakemake",
        d.path().join("Snakefile").to_str().unwrap(),
        "--cache",
        "cache",
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    // One shared prepare, two compress runs.
    assert!(
        common::stdout(&o).ends_with("Snakefile: 3 jobs for 2 members\n"),
        "{}",
        common::stdout(&o)
    );
    let text = std::fs::read_to_string(d.path().join("Snakefile")).unwrap();
    assert_eq!(text.matches("\nrule stage_").count(), 3);

    if !run_snakefile(d.path(), "2") {
        return;
    }

    let mut done: Vec<String> = common::names(&d.path().join("plan"))
        .into_iter()
        .map(|n| std::fs::read_to_string(d.path().join("plan").join(n)).unwrap())
        .filter(|t| t.lines().count() == 2)
        .collect();
    done.sort();
    let mut plain: Vec<String> = ["5e4", "1e5"]
        .iter()
        .map(|s| {
            let r = common::run(
                &pipeline,
                &d.path().join("plain"),
                None,
                &[&format!("compress.stress={s}")],
                None,
            );
            r.iter()
                .map(|x| format!("{} {}\n", x.label, x.id))
                .collect()
        })
        .collect();
    plain.sort();
    let strip = |t: &String| -> String {
        t.lines()
            .map(|l| {
                let w: Vec<&str> = l.split_whitespace().collect();
                format!("{} {}\n", w[0], w[2])
            })
            .collect()
    };
    let done: Vec<String> = done.iter().map(strip).collect();
    assert_eq!(done, plain);
}

fn plan(dir: &std::path::Path, target: &str, cache: &str) -> std::process::Output {
    let pipeline = common::oedometer();
    Command::new(env!("CARGO_BIN_EXE_clathrate"))
        .args([
            "plan",
            pipeline.to_str().unwrap(),
            "--snakemake",
            target,
            "--cache",
            cache,
        ])
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Issue 22 (A): braces in a path or value are literal in the Snakefile
/// (Snakemake formats `shell:` strings), checked by running Snakemake.
#[test]
fn braces_in_the_cache_path_reach_the_jobs_literally() {
    let d = tempfile::tempdir().unwrap();
    let o = plan(d.path(), "Snakefile", "c{1}");
    assert!(o.status.success(), "{}", common::stderr(&o));
    let text = std::fs::read_to_string(d.path().join("Snakefile")).unwrap();
    assert!(text.contains("'c{{1}}'"), "{text}");
    if !run_snakefile(d.path(), "1") {
        return;
    }
    assert!(!common::names(&d.path().join("c{1}").join("checkpoints")).is_empty());
}

/// Issue 22 (A): a symbolic link is written through (the link stays), a
/// device is refused by name, `-` is standard output.
#[test]
fn the_snakefile_goes_through_links_never_over_devices() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("real.smk"), "old").unwrap();
    std::os::unix::fs::symlink("real.smk", d.path().join("link.smk")).unwrap();
    let o = plan(d.path(), "link.smk", "cache");
    assert!(o.status.success(), "{}", common::stderr(&o));
    let link = std::fs::symlink_metadata(d.path().join("link.smk")).unwrap();
    assert!(link.file_type().is_symlink());
    let text = std::fs::read_to_string(d.path().join("real.smk")).unwrap();
    assert!(text.contains("rule all:"), "{text}");

    let o = plan(d.path(), "/dev/null", "cache");
    assert_eq!(o.status.code(), Some(2), "{}", common::stderr(&o));
    assert!(
        common::stderr(&o).contains("not a regular file"),
        "{}",
        common::stderr(&o)
    );

    let o = plan(d.path(), "-", "cache");
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(common::stdout(&o).starts_with("# Written by `clathrate plan"));
}
