//! Print the hydrate fabric (fitted ellipse of the closed body) of cached
//! checkpoints.
//! Usage: cargo run --release --example fabric_of -- CACHE ID... [--pixel M] [--closing PX]
use clathrate::analysis::fabric::fabric_of;
use clathrate::model::Role;

fn main() -> anyhow::Result<()> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut opt = |name: &str, default: f64| -> f64 {
        match args.iter().position(|a| a == name) {
            Some(i) => {
                let v = args[i + 1].parse().expect("number");
                args.drain(i..i + 2);
                v
            }
            None => default,
        }
    };
    let h = opt("--pixel", 1e-7);
    let closing = opt("--closing", 3.0) as u8;
    let cache = clathrate::pipeline::Cache::new(&args[0]);
    println!("id,a_m,b_m,R,angle_deg,area_m2");
    for id in &args[1..] {
        let s = cache.load(id)?.scene;
        match fabric_of(&s, Role::Hydrate, h, closing) {
            Some(f) => println!(
                "{},{:.4e},{:.4e},{:.3},{:.1},{:.4e}",
                &id[..12.min(id.len())],
                f.a,
                f.b,
                f.ratio,
                f.angle_deg,
                f.area
            ),
            None => println!("{},no hydrate", &id[..12.min(id.len())]),
        }
    }
    Ok(())
}
