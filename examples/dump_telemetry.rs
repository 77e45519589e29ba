//! Print the scalar telemetry of a cached checkpoint as CSV lines.
//! Usage: cargo run --release --example dump_telemetry -- CACHE ID [EVERY]
fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let cache = clathrate::pipeline::Cache::new(&a[1]);
    let every: usize = a.get(3).map(|s| s.parse().unwrap()).unwrap_or(100);
    let recs = clathrate::telemetry::read_scalars(&cache.telemetry(&a[2])?)?;
    println!("step,ke,ufr,left,right,bottom,top,porosity,pairs,walls");
    for (k, r) in recs.iter().enumerate() {
        if k % every == 0 || k + 1 == recs.len() {
            println!(
                "{},{:.3e},{:.3e},{:.4e},{:.4e},{:.4e},{:.4e},{:.4},{},{}",
                r.step,
                r.kinetic_energy,
                r.unbalanced_ratio,
                r.stress_left,
                r.stress_right,
                r.stress_bottom,
                r.stress_top,
                r.porosity,
                r.pair_contacts,
                r.wall_contacts
            );
        }
    }
    for e in clathrate::telemetry::read_events(&cache.telemetry(&a[2])?)? {
        println!("event {e}");
    }
    Ok(())
}
