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

/// Per region (0 bulk, 1 interface, 2 vapour): kinetic energy about the
/// body's velocity, disk count and radius sum, over 20 000 steps after
/// 20 000 of warm-up, every 100. `zones` gives the body's velocity and a
/// region per disk for the current state.
fn regions(
    mut s: Scene,
    zones: impl Fn(&Scene) -> (Vector2<f64>, Vec<usize>),
) -> anyhow::Result<[(f64, f64, f64); 3]> {
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    let mut acc = [(0.0, 0.0, 0.0); 3];
    for k in 0..40_000 {
        step(&mut s, &mut ws, dt)?;
        if k >= 20_000 && k % 100 == 0 {
            let (u, region) = zones(&s);
            let p = &s.particles;
            for (i, &r) in region.iter().enumerate() {
                acc[r].0 += 0.5 * p.mass(i) * (p.vel[i] - u).norm_squared();
                acc[r].1 += 1.0;
                acc[r].2 += p.radius[i];
            }
        }
    }
    Ok(acc)
}

/// The zone of a distance `d` from the body's middle: bulk below `inner`,
/// interface below `outer`, vapour beyond.
fn zone(d: f64, inner: f64, outer: f64) -> usize {
    if d < inner {
        0
    } else if d < outer {
        1
    } else {
        2
    }
}

fn report(label: &str, acc: &[(f64, f64, f64); 3], target: f64, r_max: f64) {
    for (k, n) in ["bulk", "interface", "vapour"].iter().enumerate() {
        println!(
            "{label} {n:9}: {:.3} of the target, mean radius {:.4} r_max ({} samples)",
            acc[k].0 / acc[k].1 / target,
            acc[k].2 / acc[k].1 / r_max,
            acc[k].1
        );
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
    let t = p.slab_thickness * p.r_max;
    let acc = regions(slab(&p, seed)?, |s| {
        let all: Vec<usize> = (0..s.particles.len()).collect();
        let yc = s.particles.pos.iter().map(|q| q.y).sum::<f64>() / all.len() as f64;
        let region = s
            .particles
            .pos
            .iter()
            .map(|q| zone((q.y - yc).abs(), 0.25 * t, 0.5 * t + 4.0 * p.r_max))
            .collect();
        (mean_velocity(s, &all), region)
    })?;
    report("slab ", &acc, target, p.r_max);
    for r_set in [10.0, 20.0] {
        let r = r_set * p.r_max;
        let acc = regions(drop(&p, r_set, seed)?, |s| {
            let phase = sample(&s.particles, KindId(0));
            let c = phase.moments(&s.particles).0;
            let region = s
                .particles
                .pos
                .iter()
                .map(|q| zone((q - c).norm(), 0.5 * r, r + 4.0 * p.r_max))
                .collect();
            (mean_velocity(s, &phase.body), region)
        })?;
        report(&format!("drop {r_set}"), &acc, target, p.r_max);
    }
    Ok(())
}
