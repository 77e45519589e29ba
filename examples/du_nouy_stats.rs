//! Summary of a du Noüy run: mean surface energy over the hold phase.
//! Usage: cargo run --release --example du_nouy_stats -- CACHE ID BOTTOM_LAYERS
use clathrate::experiments::du_nouy::{ProbeLayers, TOPIC};
fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let cache = clathrate::pipeline::Cache::new(&a[1]);
    let bottom: usize = a[3].parse()?;
    let recs: Vec<ProbeLayers> =
        clathrate::telemetry::read_records(&cache.telemetry(&a[2])?, TOPIC)?;
    for phase in ["equilibrate", "pull", "hold"] {
        let v: Vec<&ProbeLayers> = recs.iter().filter(|r| r.phase == phase).collect();
        let n = v.len() as f64;
        let ga = v.iter().map(|r| r.surface_energy(bottom).0).sum::<f64>() / n;
        let gt = v.iter().map(|r| r.surface_energy(bottom).1).sum::<f64>() / n;
        let ke = v.iter().map(|r| r.kinetic_energy).sum::<f64>() / n;
        println!("{phase:12} n={n} gamma_attr={ga:.5} gamma_total={gt:.5} ke={ke:.3e}");
    }
    let phase = std::env::args().nth(4).unwrap_or_else(|| "hold".into());
    let h: Vec<&ProbeLayers> = recs
        .iter()
        .filter(|r| r.phase == phase)
        .skip(2000)
        .collect();
    use clathrate::analysis::statistics::*;
    let g: Vec<f64> = h.iter().map(|r| r.surface_energy(bottom).0).collect();
    let (m, sd) = mean_sd(&g);
    let (tau, half) = exp_fit_half_life(&autocorrelation(&g, 200));
    let ma = moving_average(&g, 500);
    let (mm, msd) = mean_sd(&ma);
    println!("{phase} attractive (after 2000): mean {m:.5} sd {sd:.5} tau {tau:.1} T_half {half:.1} steps; MA500 mean {mm:.5} sd {msd:.5}");
    // Time-averaged force per probe layer, bottom first.
    let per_layer = |f: fn(&ProbeLayers) -> &Vec<f64>| -> Vec<String> {
        let mut mean = vec![0.0; f(h[0]).len()];
        for r in &h {
            for (k, v) in f(r).iter().enumerate() {
                mean[k] += v / h.len() as f64;
            }
        }
        mean.iter().map(|x| format!("{x:.4}")).collect()
    };
    println!(
        "per-layer mean attractive Fy: {:?}",
        per_layer(|r| &r.attractive)
    );
    println!("per-layer mean total Fy: {:?}", per_layer(|r| &r.total));
    Ok(())
}
