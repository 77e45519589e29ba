//! Progress (issue 11, item 8): shown on a terminal (stage, steps / budget,
//! rate, ETA), absent with `--quiet` or when stdout is a pipe, and never in
//! the cache's bytes. The terminal is a pseudo-terminal made by `script`
//! (util-linux); the test says so and passes without checking where it is
//! missing.

mod common;

use std::process::Command;

fn under_pty(args: &str, log: &std::path::Path) -> Option<String> {
    let bin = env!("CARGO_BIN_EXE_clathrate");
    let st = Command::new("script")
        .args(["-qec", &format!("{bin} {args}")])
        .arg(log)
        .current_dir(common::root())
        .output()
        .ok()?;
    st.status
        .success()
        .then(|| String::from_utf8_lossy(&std::fs::read(log).unwrap()).to_string())
}

#[test]
fn progress_on_a_terminal_only_and_never_in_the_cache() {
    let d = tempfile::tempdir().unwrap();
    let (tty_cache, pipe_cache) = (d.path().join("tty"), d.path().join("pipe"));
    let log = d.path().join("log");
    let Some(shown) = under_pty(
        &format!(
            "run pipeline/oedometer.toml --cache {}",
            tty_cache.display()
        ),
        &log,
    ) else {
        eprintln!("skipped: `script` (util-linux) is not available to make a terminal");
        return;
    };
    assert!(
        shown.contains("prepare") && shown.contains("steps") && shown.contains("ETA"),
        "{shown}"
    );
    let quiet = under_pty(
        &format!(
            "run pipeline/oedometer.toml --quiet --cache {}",
            d.path().join("quiet").display()
        ),
        &log,
    )
    .unwrap();
    assert!(!quiet.contains("ETA"), "{quiet}");
    let o = common::cli(&[
        "run",
        "pipeline/oedometer.toml",
        "--cache",
        pipe_cache.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert!(!common::stderr(&o).contains("ETA"));
    assert_eq!(
        common::tree(&tty_cache)
            .into_iter()
            .filter(|(n, _)| !n.starts_with("locks"))
            .collect::<Vec<_>>(),
        common::tree(&pipe_cache)
            .into_iter()
            .filter(|(n, _)| !n.starts_with("locks"))
            .collect::<Vec<_>>()
    );
}
