//! `clathrate export --vtk` (issue 11, item 10): the plates sample after
//! bonding (clumps, bonds, contacts) written as VTK PolyData and read back
//! by an independent reader, VTK's own Python package from PyPI, in a
//! virtual environment the test creates under `target/` (reused on later
//! runs). Without Python or PyPI the test says so and passes unchecked.

mod common;

use std::path::PathBuf;
use std::process::Command;

/// A Python with `vtk` importable, or `None` (with the reason printed).
fn python_with_vtk() -> Option<PathBuf> {
    common::python_tool("py-vtk", "vtk", "python", &["-c", "import vtk"])
}

const READ_BACK: &str = r#"
import sys, vtk
def read(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    return r.GetOutput()
p = read(sys.argv[1])
c = read(sys.argv[2])
pd = p.GetPointData()
def col(data, name):
    a = data.GetArray(name)
    return [a.GetTuple(k) for k in range(a.GetNumberOfTuples())]
radius = [t[0] for t in col(pd, "radius")]
body = [int(t[0]) for t in col(pd, "body")]
kind = [int(t[0]) for t in col(pd, "kind")]
vel = col(pd, "velocity")
force = col(pd, "force")
bonded = [int(t[0]) for t in col(c.GetCellData(), "bonded")]
fn = [t[0] for t in col(c.GetCellData(), "normal_force")]
print(p.GetNumberOfPoints(), p.GetNumberOfVerts(), c.GetNumberOfLines(), sum(bonded),
      repr(sum(radius)), max(body), sum(kind), repr(sum(v[0] for v in vel)),
      repr(sum(f[0] for f in force)), repr(sum(fn)))
"#;

#[test]
fn exported_sample_reads_back_in_vtk() {
    let d = tempfile::tempdir().unwrap();
    let cache = d.path().join("cache");
    let r = common::run(
        &common::root().join("pipeline/plates.toml"),
        &cache,
        None,
        &[],
        Some("bond"),
    );
    let id = &r.last().unwrap().id;
    let out = d.path().join("vtk");
    let o = common::cli(&[
        "export",
        id,
        "--vtk",
        out.to_str().unwrap(),
        "--cache",
        cache.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let stem = &id[..12];
    let (parts, contacts, csv) = (
        out.join(format!("{stem}-particles.vtp")),
        out.join(format!("{stem}-contacts.vtp")),
        out.join(format!("{stem}-telemetry.csv")),
    );
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    let s = common::load(&cache, id).scene;
    let records = clathrate::telemetry::read_scalars(
        &clathrate::pipeline::Cache::new(&cache)
            .telemetry(id)
            .unwrap(),
    )
    .unwrap();
    assert_eq!(rows, records.len() + 1, "a CSV row per record and a header");
    telemetry_missing_or_absent(&cache, id, d.path());

    let Some(py) = python_with_vtk() else { return };
    let o = Command::new(py)
        .args(["-c", READ_BACK])
        .arg(&parts)
        .arg(&contacts)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", common::stderr(&o));
    let got: Vec<String> = common::stdout(&o)
        .split_whitespace()
        .map(str::to_string)
        .collect();
    let p = &s.particles;
    let pairs: std::collections::BTreeSet<(u32, u32)> = s
        .contacts
        .pairs
        .iter()
        .map(|c| (c.i, c.j))
        .chain(s.bonds.iter().map(|b| (b.i, b.j)))
        .collect();
    assert!(!s.bonds.is_empty() && !s.clumps.is_empty());
    assert_eq!(got[0], p.len().to_string());
    assert_eq!(got[1], p.len().to_string());
    assert_eq!(got[2], pairs.len().to_string());
    assert_eq!(got[3], s.bonds.len().to_string());
    let close = |a: &str, b: f64| {
        let a: f64 = a.parse().unwrap();
        (a - b).abs() <= 1e-9 * b.abs().max(1e-30)
    };
    assert!(
        close(&got[4], p.radius.iter().sum()),
        "radius sum {}",
        got[4]
    );
    assert_eq!(got[5], (s.clumps.len() - 1).to_string());
    assert_eq!(got[6], "0", "all sediment");
    let vx: f64 = p.vel.iter().map(|v| v.x).sum();
    assert!(
        (got[7].parse::<f64>().unwrap() - vx).abs()
            <= 1e-12 * p.vel.iter().map(|v| v.x.abs()).sum::<f64>()
    );
    let fx: f64 = clathrate::export::contact_forces(&s)
        .iter()
        .map(|f| f.x)
        .sum();
    assert!(
        (got[8].parse::<f64>().unwrap() - fx).abs() <= 1e-9 * (1.0 + fx.abs()),
        "{} vs {fx}",
        got[8]
    );
}

/// Issue 22 (A): a cached checkpoint whose telemetry was deleted is a
/// named cache error (exit 4), not a header-only CSV; the same checkpoint
/// as a file given with a cache that does not hold it exports particles and contacts, says that
/// it has no telemetry and writes no empty CSV.
fn telemetry_missing_or_absent(cache: &std::path::Path, id: &str, tmp: &std::path::Path) {
    let c = clathrate::pipeline::Cache::new(cache);
    let outside = tmp.join("sample.ckpt");
    std::fs::copy(c.checkpoint_path(id), &outside).unwrap();
    std::fs::remove_file(c.telemetry_path(id)).unwrap();
    let out = tmp.join("vtk-missing");
    let args = |what: &str, cache: &std::path::Path| {
        vec![
            "export".to_string(),
            what.to_string(),
            "--vtk".into(),
            out.to_str().unwrap().into(),
            "--cache".into(),
            cache.to_str().unwrap().into(),
        ]
    };
    let a = args(id, cache);
    let o = common::cli(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let e = common::stderr(&o);
    assert_eq!(o.status.code(), Some(4), "{e}");
    assert!(e.contains("telemetry") && e.contains("missing"), "{e}");
    // Outside any cache: an empty one (the file's id is cached in `cache`).
    let a = args(outside.to_str().unwrap(), &tmp.join("empty-cache"));
    let o = common::cli(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let e = common::stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(e.contains("no telemetry"), "{e}");
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|f| f.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    assert!(names.iter().all(|n| n.ends_with(".vtp")), "{names:?}");
}
