//! `figures --jobs N` (issue 11, item 9): independent figures and the
//! members of a sweep run N at a time on one cache; the cache and the
//! figures are byte-identical to `--jobs 1`.

mod common;

type Files = Vec<(String, Vec<u8>)>;

fn figures(jobs: &str) -> (Files, Files) {
    let d = tempfile::tempdir().unwrap();
    let (cache, out) = (d.path().join("cache"), d.path().join("fig"));
    let o = common::cli(&[
        "figures",
        "--only",
        "p3-f4",
        "--only",
        "c-compress",
        "--jobs",
        jobs,
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert_eq!(
        common::stdout(&o),
        "figure p3-f4\nfigure c-compress\n",
        "catalogue order"
    );
    (common::tree(&cache), common::tree(&out))
}

#[test]
fn two_jobs_give_the_bytes_of_one() {
    let (c1, f1) = figures("1");
    let (c2, f2) = figures("2");
    assert!(!f1.is_empty());
    assert_eq!(c1.len(), c2.len());
    for (a, b) in c1.iter().zip(&c2) {
        assert_eq!(a.0, b.0);
        assert!(a.1 == b.1, "{} differs", a.0);
    }
    for (a, b) in f1.iter().zip(&f2) {
        assert_eq!(a.0, b.0);
        assert!(a.1 == b.1, "{} differs", a.0);
    }
    let o = common::cli(&["figures", "--jobs", "0"]);
    assert!(!o.status.success() && common::stderr(&o).contains("--jobs 0"));
}
