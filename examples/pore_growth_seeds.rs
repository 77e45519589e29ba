//! The coarse / fine contrast of p1-f4 / p1-f5 over several seeds (packing
//! and growth draws), with mean ± sd per sediment and the difference.
//! Usage: cargo run --release --example pore_growth_seeds -- [SCALE] [SEEDS] [FACTORS]
//! e.g. `-- full 1,2,3,4 1,0.2` (cache data/cache, pipelines pipeline/).
use clathrate::analysis::statistics::mean_sd;
use clathrate::figures::{hydrate_growth::grown_with, FigureContext};
use clathrate::pipeline::Scale;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let scale = match a.get(1).map(String::as_str) {
        Some("full") => Scale::Full,
        _ => Scale::Smoke,
    };
    let list = |i: usize, d: &str| -> Vec<f64> {
        a.get(i)
            .map_or(d, |s| s.as_str())
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect()
    };
    let seeds = list(2, "1,2,3");
    let factors = list(3, "1,0.2");
    let ctx = FigureContext::new(
        scale,
        "figures".into(),
        "data/cache".into(),
        "pipeline".into(),
    );
    println!("factor seed  disks  compactness  aspect  displacement/r  outward/r");
    for &f in &factors {
        let mut rows = Vec::new();
        for &s in &seeds {
            let g = grown_with(&ctx, f, s as u64)?;
            println!(
                "{f:6} {s:4} {:6} {:12.3} {:7.3} {:15.4} {:10.4}",
                g.shape.disks,
                g.shape.compactness,
                g.shape.aspect_ratio,
                g.motion.displacement,
                g.motion.radial
            );
            rows.push([
                g.shape.compactness,
                g.shape.aspect_ratio,
                g.motion.displacement,
                g.motion.radial,
            ]);
        }
        let col = |k: usize| mean_sd(&rows.iter().map(|r| r[k]).collect::<Vec<_>>());
        let fmt = |(m, s): (f64, f64)| format!("{m:.3} ± {s:.3}");
        println!(
            "factor {f}: compactness {}, aspect {}, displacement {}, outward {} ({} seeds)",
            fmt(col(0)),
            fmt(col(1)),
            fmt(col(2)),
            fmt(col(3)),
            rows.len()
        );
    }
    Ok(())
}
