//! Pressure profile of one `tension` drop: the scalar pressure (trace / 2
//! of the Irving–Kirkwood tensor) over disks of growing radius about the
//! body's centre and in rings, mean over the hold, in units of γ_in / R.
//! Usage: cargo run --release --example drop_profile -- RADIUS_RMAX SEED [HOLD]
use clathrate::engine::{step, time_step, Workspace};
use clathrate::experiments::phase::sample;
use clathrate::experiments::pressure_tensor::{in_ring, mean_velocity, mie_pairs, pressure};
use clathrate::experiments::tension::{drop, TensionParams};
use clathrate::model::KindId;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let r_set: f64 = a[1].parse()?;
    let seed: u64 = a[2].parse()?;
    let hold: usize = a.get(3).map_or(Ok(60_000), |x| x.parse())?;
    let p: TensionParams = serde_json::from_str("{}")?;
    let mut s = drop(&p, r_set, seed)?;
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    ws.skip_scalars = true;
    let edges: Vec<f64> = (0..=((r_set + 6.0) as usize)).map(|k| k as f64).collect();
    let mut disk = vec![0.0; edges.len()];
    let mut ring = vec![0.0; edges.len()];
    let mut n = 0.0;
    for k in 0..(20_000 + hold) {
        step(&mut s, &mut ws, dt)?;
        if k >= 20_000 && k % 20 == 0 {
            let phase = sample(&s.particles, KindId(0));
            let c = phase.moments(&s.particles).0;
            let body = phase.body;
            let u = mean_velocity(&s, &body);
            let pairs = mie_pairs(&s, KindId(0)).unwrap();
            for (j, &e) in edges.iter().enumerate().skip(1) {
                let rho = e * p.r_max;
                disk[j] += pressure(&in_ring(&s, &pairs, u, c, 0.0, rho).0);
                ring[j] += pressure(&in_ring(&s, &pairs, u, c, rho - p.r_max, rho).0);
            }
            n += 1.0;
        }
    }
    let unit = p.gamma / (r_set * p.r_max);
    println!("r/r_max  P(disk of radius r)  P(ring r-1..r)   [gamma_in / R = {unit:.0} Pa]");
    for j in 1..edges.len() {
        println!(
            "{:5.1}  {:8.3}  {:8.3}",
            edges[j],
            disk[j] / n / unit,
            ring[j] / n / unit
        );
    }
    Ok(())
}
