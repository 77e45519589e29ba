//! Time the Mie kernel alone: 10 000 agitated disks, one cutoff.
//! Usage: cargo run --release --example bench_mie -- [CUTOFF] [STEPS] [THREADS]
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let cutoff: f64 = a.get(1).map_or(6.0, |s| s.parse().expect("cutoff"));
    let steps: u64 = a.get(2).map_or(100, |s| s.parse().expect("steps"));
    let threads: usize = a.get(3).map_or(1, |s| s.parse().expect("threads"));
    let r = clathrate::bench::mie(10_000, steps, threads, Some(cutoff));
    println!(
        "{} {} disks, {} threads: {:.3e} particle-steps/s, {:.1} pairs/disk, {:.2} ns/pair",
        r.scene,
        r.particles,
        r.threads,
        r.particle_steps_per_s,
        r.contacts_per_particle,
        r.ns_per_contact
    );
}
