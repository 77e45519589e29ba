//! How fast does a `tension` drop round up? The drop is stretched by
//! `STRETCH` along x (and 1/STRETCH along y, same area) before its first
//! step; its n = 2 shape mode c (`tension::shape_mode2`) is printed every
//! `EVERY` steps, with the equipartition value √⟨c²⟩ = √(2 k_B T / 3π γ R)
//! for comparison. Usage: cargo run --release --example drop_relaxation --
//! RADIUS_RMAX SEED STRETCH STEPS EVERY [PARAMS_JSON]  (e.g. '{"thermostat":"rescale"}')
use clathrate::engine::{step, time_step, Workspace};
use clathrate::experiments::phase::sample;
use clathrate::experiments::tension::{drop, shape_mode2, TensionParams};
use clathrate::model::KindId;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let r_set: f64 = a[1].parse()?;
    let seed: u64 = a[2].parse()?;
    let stretch: f64 = a[3].parse()?;
    let steps: usize = a[4].parse()?;
    let every: usize = a[5].parse()?;
    let p: TensionParams = serde_json::from_str(a.get(6).map_or("{}", |s| s.as_str()))?;
    let mut s = drop(&p, r_set, seed)?;
    let c = s.particles.pos.iter().sum::<nalgebra::Vector2<f64>>() / s.particles.len() as f64;
    for q in s.particles.pos.iter_mut() {
        let e = *q - c;
        *q = c + nalgebra::Vector2::new(e.x * stretch, e.y / stretch);
    }
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    ws.skip_scalars = true;
    let kt = 0.94 * p.gamma * p.r_max;
    let eq = (2.0 * kt / (3.0 * std::f64::consts::PI * p.gamma * r_set * p.r_max)).sqrt();
    println!("steps  c   (equipartition sqrt<c^2> = {eq:.4}, from k_B T = 0.94 gamma r_max)");
    for k in 0..=steps {
        if k % every == 0 {
            let ph = sample(&s.particles, KindId(0));
            let m = shape_mode2(&ph.moments(&s.particles).1);
            let e = s
                .particles
                .vel
                .iter()
                .enumerate()
                .map(|(i, v)| 0.5 * s.particles.mass(i) * v.norm_squared())
                .sum::<f64>()
                / s.particles.len() as f64;
            println!(
                "{k:7}  {:.4}  kT/(γ r_max) {:.3}",
                m.norm(),
                e / (p.gamma * p.r_max)
            );
        }
        step(&mut s, &mut ws, dt)?;
    }
    Ok(())
}
