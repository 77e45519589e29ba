//! Kinetic temperature and composition of the `tension` bodies by region:
//! mean kinetic energy per disk (about the body's mean velocity) in the
//! bulk, the interface zone and the vapour, in units of the agitation's
//! target, and the mean disk radius there, in r_max.
//! Usage: cargo run --release --example tension_temperature -- [AGITATION] [SEED]
use clathrate::engine::{step, time_step, Workspace};
use clathrate::experiments::phase::sample;
use clathrate::experiments::pressure_tensor::mean_velocity;
use clathrate::experiments::tension::{drop, slab, TensionParams};
use clathrate::model::{KindId, Scene};
use nalgebra::Vector2;

fn energies(
    s: &Scene,
    region: impl Fn(usize) -> usize,
    u: Vector2<f64>,
    acc: &mut [(f64, f64, f64)],
) {
    let p = &s.particles;
    for i in 0..p.len() {
        let c = p.vel[i] - u;
        let k = region(i);
        acc[k].0 += 0.5 * p.mass(i) * c.norm_squared();
        acc[k].1 += 1.0;
        acc[k].2 += p.radius[i];
    }
}

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let mut p: TensionParams = serde_json::from_str("{}")?;
    if let Some(x) = a.get(1) {
        p.agitation = x.parse()?;
    }
    let seed: u64 = a.get(2).map_or(Ok(11), |x| x.parse())?;
    let target = p.agitation * p.law().well_depth();
    let names = ["bulk", "interface", "vapour"];
    // Slab.
    let mut s = slab(&p, seed)?;
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    let t = p.slab_thickness * p.r_max;
    let mut acc = [(0.0, 0.0, 0.0); 3];
    for k in 0..40_000 {
        step(&mut s, &mut ws, dt)?;
        if k >= 20_000 && k % 100 == 0 {
            let all: Vec<usize> = (0..s.particles.len()).collect();
            let u = mean_velocity(&s, &all);
            let yc = s.particles.pos.iter().map(|q| q.y).sum::<f64>() / all.len() as f64;
            let pos = s.particles.pos.clone();
            energies(
                &s,
                |i| {
                    let y = (pos[i].y - yc).abs();
                    if y < 0.25 * t {
                        0
                    } else if y < 0.5 * t + 4.0 * p.r_max {
                        1
                    } else {
                        2
                    }
                },
                u,
                &mut acc,
            );
        }
    }
    for (k, n) in names.iter().enumerate() {
        println!(
            "slab  {n:9}: {:.3} of the target, mean radius {:.4} r_max ({} samples)",
            acc[k].0 / acc[k].1 / target,
            acc[k].2 / acc[k].1 / p.r_max,
            acc[k].1
        );
    }
    for r_set in [10.0, 20.0] {
        let mut s = drop(&p, r_set, seed)?;
        let dt = time_step(&s).unwrap();
        let mut ws = Workspace::default();
        let mut acc = [(0.0, 0.0, 0.0); 3];
        for k in 0..40_000 {
            step(&mut s, &mut ws, dt)?;
            if k >= 20_000 && k % 100 == 0 {
                let phase = sample(&s.particles, KindId(0));
                let c = phase.moments(&s.particles).0;
                let body = phase.body;
                let u = mean_velocity(&s, &body);
                let r = r_set * p.r_max;
                let pos = s.particles.pos.clone();
                energies(
                    &s,
                    |i| {
                        let d = (pos[i] - c).norm();
                        if d < 0.5 * r {
                            0
                        } else if d < r + 4.0 * p.r_max {
                            1
                        } else {
                            2
                        }
                    },
                    u,
                    &mut acc,
                );
            }
        }
        for (k, n) in names.iter().enumerate() {
            println!(
                "drop {r_set} {n:9}: {:.3} of the target, mean radius {:.4} r_max ({} samples)",
                acc[k].0 / acc[k].1 / target,
                acc[k].2 / acc[k].1 / p.r_max,
                acc[k].1
            );
        }
    }
    Ok(())
}
