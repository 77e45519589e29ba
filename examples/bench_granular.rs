//! Time the granular kernel alone: the dense packing of `make bench`.
//! Usage: cargo run --release --example bench_granular -- [DISKS] [STEPS] [THREADS]
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(1).map_or(10_000, |s| s.parse().expect("disks"));
    let steps: u64 = a.get(2).map_or(200, |s| s.parse().expect("steps"));
    let threads: usize = a.get(3).map_or(1, |s| s.parse().expect("threads"));
    let r = clathrate::bench::granular(n, steps, threads);
    println!(
        "{} {} disks, {} threads: {:.3e} particle-steps/s, {:.2} contacts/disk, {:.2} ns/contact",
        r.scene,
        r.particles,
        r.threads,
        r.particle_steps_per_s,
        r.contacts_per_particle,
        r.ns_per_contact
    );
}
