//! Print the growth telemetry of a cached grow checkpoint.
//! Usage: cargo run --release --example growth_records -- CACHE ID [EVERY]
use clathrate::stages::grow::{GrowthRecord, TOPIC};

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let cache = clathrate::pipeline::Cache::new(&a[1]);
    let every: usize = a.get(3).map(|s| s.parse().unwrap()).unwrap_or(1);
    let bytes = cache.telemetry(&a[2])?;
    let recs: Vec<GrowthRecord> = clathrate::telemetry::read_records(&bytes, TOPIC)?;
    println!("step,dt,area_fraction,disks,splits,by_rate,by_energy,by_motion,sxx,syy,porosity");
    for (k, r) in recs.iter().enumerate() {
        if k % every == 0 || k + 1 == recs.len() {
            println!(
                "{},{:.3e},{:.4e},{},{},{},{},{},{:.4e},{:.4e},{:.4}",
                r.step,
                r.dt,
                r.hydrate_fraction,
                r.hydrate_disks,
                r.splits,
                r.by_rate,
                r.by_energy,
                r.by_motion,
                r.stress_xx,
                r.stress_yy,
                r.porosity
            );
        }
    }
    let events = clathrate::telemetry::read_events(&bytes)?;
    for e in events.iter().filter(|e| e["event"] != "split").take(5) {
        println!("event {e}");
    }
    Ok(())
}
