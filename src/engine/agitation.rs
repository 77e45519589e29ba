//! Random agitation (emulated temperature) of the surface-tensed disks,
//! thesis p2 §3.3; the scheme is documented on `model::Agitation`.

use crate::model::{Agitation, Scene};
use nalgebra::Vector2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

const CHUNK: usize = 4096;

/// Seed bytes for the agitation draws: the user seed plus a purpose tag, so
/// these streams never coincide with other uses of the same seed.
fn seed_bytes(seed: u64) -> [u8; 32] {
    let mut s = [0u8; 32];
    s[..8].copy_from_slice(&seed.to_le_bytes());
    s[8..16].copy_from_slice(b"agitate\0");
    s
}

/// The generator for one (step, particle id): stream = step, and each
/// particle owns 16 words of it, so draws are independent of thread count
/// and iteration order.
fn draws(seed: &[u8; 32], step: u64, id: u32) -> ChaCha8Rng {
    let mut g = ChaCha8Rng::from_seed(*seed);
    g.set_stream(step);
    g.set_word_pos(id as u128 * 16);
    g
}

/// Mean translational kinetic energy of the agitated disks, J/m, and their count.
pub fn mean_energy(scene: &Scene, ag: &Agitation) -> (f64, usize) {
    let p = &scene.particles;
    let (mut e, mut n) = (0.0, 0usize);
    for i in 0..p.len() {
        if p.kind[i] == ag.kind && !p.fixed[i] {
            e += 0.5 * p.mass(i) * p.vel[i].norm_squared();
            n += 1;
        }
    }
    (if n > 0 { e / n as f64 } else { 0.0 }, n)
}

/// Kick agitated disks if their mean kinetic energy is below the target.
/// Returns the number of disks kicked.
pub fn agitate(scene: &mut Scene, ag: &Agitation) -> usize {
    let (mean, n) = mean_energy(scene, ag);
    if n == 0 || mean >= ag.target_energy {
        return 0;
    }
    let seed = seed_bytes(ag.seed);
    let step = scene.step;
    let p = &mut scene.particles;
    let (kind, fixed, id, radius, density) = (&p.kind, &p.fixed, &p.id, &p.radius, &p.density);
    p.vel
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, vs)| {
            let mut kicked = 0;
            for (k, v) in vs.iter_mut().enumerate() {
                let i = c * CHUNK + k;
                if kind[i] != ag.kind || fixed[i] {
                    continue;
                }
                let mut g = draws(&seed, step, id[i]);
                if g.random::<f64>() < ag.kick_probability {
                    let theta = std::f64::consts::TAU * g.random::<f64>();
                    let m = density[i] * std::f64::consts::PI * radius[i] * radius[i];
                    let speed = (2.0 * ag.target_energy / m).sqrt();
                    *v = speed * Vector2::new(theta.cos(), theta.sin());
                    kicked += 1;
                }
            }
            kicked
        })
        .collect::<Vec<usize>>()
        .iter()
        .sum()
}
