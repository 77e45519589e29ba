//! What the hydrate's thermostat costs per step: a cached grown state
//! stepped under the thesis' kicks (kick probability and damping of the
//! grow defaults) and under stochastic velocity rescaling, in interleaved
//! rounds (best block counts), so the ratio is measured in one run. (No
//! "thermostat off" case: the scene's own damping would then freeze the
//! fluid, and a still fluid rebuilds no lists — not the same work.)
//! Usage: cargo run --release --example thermostat_cost -- CACHE ID [STEPS] [ROUNDS]
use clathrate::engine::{step, time_step, Workspace};
use clathrate::model::{Agitation, Fix, Scene};
use std::time::Instant;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let (cache, id) = (a.first().expect("CACHE"), a.get(1).expect("checkpoint ID"));
    let steps: u64 = a.get(2).map_or(Ok(2000), |s| s.parse())?;
    let rounds: usize = a.get(3).map_or(Ok(3), |s| s.parse())?;
    let base = clathrate::pipeline::Cache::new(cache).load(id)?.scene;
    let rescale = base
        .fixes
        .iter()
        .find_map(|f| match f {
            Fix::Rescale(r) => Some(r.clone()),
            _ => None,
        })
        .expect("a checkpoint grown under `thermostat = \"rescale\"`");
    let kicks = Agitation {
        kind: rescale.kind,
        target_energy: rescale.target_energy,
        kick_probability: 0.02,
        damping: 0.02,
        seed: rescale.seed,
    };
    let with = |name: &str| -> Scene {
        let mut s = base.clone();
        match name {
            "kicks" => s.set_agitation(kicks.clone()),
            _ => s.set_rescale(rescale.clone()),
        }
        s
    };
    let cases = ["rescale", "kicks"];
    let mut best = [f64::MAX; 2];
    for _ in 0..rounds {
        for (k, name) in cases.iter().enumerate() {
            let mut s = with(name);
            let dt = time_step(&s).expect("free particles");
            let mut ws = Workspace::default();
            let t0 = Instant::now();
            for _ in 0..steps {
                step(&mut s, &mut ws, dt)?;
            }
            best[k] = best[k].min(t0.elapsed().as_secs_f64());
        }
    }
    let n = base.particles.len() as f64;
    println!(
        "{} particles, {steps} steps per block, best of {rounds} interleaved rounds",
        base.particles.len()
    );
    for (k, name) in cases.iter().enumerate() {
        println!(
            "{name:8} {:10.3e} particle-steps/s  {:5.3} x the rescaled step time",
            n * steps as f64 / best[k],
            best[k] / best[0]
        );
    }
    Ok(())
}
