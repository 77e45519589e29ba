//! Print the records of one telemetry channel of a cached checkpoint.
//! Usage: cargo run --release --example dump_records -- CACHE ID TOPIC
fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let cache = clathrate::pipeline::Cache::new(&a[1]);
    let recs: Vec<serde_json::Value> =
        clathrate::telemetry::read_records(&cache.telemetry(&a[2])?, &a[3])?;
    for r in recs {
        println!("{r}");
    }
    Ok(())
}
