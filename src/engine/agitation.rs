//! Random agitation (emulated temperature) of the surface-tensed disks,
//! thesis p2 §3.3; the scheme is documented on `model::Agitation`.

use super::fixes::FixSlots;
use crate::model::{Agitation, KindId, Scene};
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Disks per parallel task (small: a pore's hydrate is a few thousand disks).
const CHUNK: usize = 1024;

/// Seed bytes for the agitation draws: the user seed plus a purpose tag, so
/// these streams never coincide with other uses of the same seed.
fn seed_bytes(seed: u64) -> [u8; 32] {
    let mut s = [0u8; 32];
    s[..8].copy_from_slice(&seed.to_le_bytes());
    s[8..16].copy_from_slice(b"agitate\0");
    s
}

/// Particle ids sharing one batch of generator output: 32 ids × two u64.
const IDS_PER_REFILL: u32 = 32;

/// The two uniform draws of particle `id` at `step` — (kick?, direction).
/// Stream = step; ids 32k … 32k + 31 own the 128 words from word 128·k
/// (two ChaCha8 refills of four blocks): the first 32 u64 are their kick
/// draws, the next 32 their direction draws. The draws depend on (seed,
/// step, id) only — never on thread count, iteration order or which other
/// particles exist. `cache` keeps the last batch, since neighbouring
/// indices mostly have neighbouring ids (one generator set-up per 32 disks
/// instead of one per disk).
fn draws(seed: &[u8; 32], step: u64, id: u32, cache: &mut Option<(u32, [u64; 64])>) -> (f64, f64) {
    let block = id / IDS_PER_REFILL;
    let words = match cache {
        Some((b, w)) if *b == block => w,
        _ => {
            let mut g = ChaCha8Rng::from_seed(*seed);
            g.set_stream(step);
            g.set_word_pos(block as u128 * 128);
            let mut w = [0u64; 64];
            for x in w.iter_mut() {
                *x = g.next_u64();
            }
            &mut cache.insert((block, w)).1
        }
    };
    let k = (id % IDS_PER_REFILL) as usize;
    // 53 random bits → [0, 1), as rand's f64 sampling does.
    let unit = |x: u64| (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    (unit(words[k]), unit(words[32 + k]))
}

/// Mean translational kinetic energy of the agitated disks, J/m, and their count.
/// Summed over fixed chunks of [`CHUNK`] particles, in chunk order: the
/// same bits on any thread count.
pub fn mean_energy(scene: &Scene, ag: &Agitation) -> (f64, usize) {
    let p = &scene.particles;
    let parts: Vec<(f64, usize)> = (0..p.len().div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let (mut e, mut n) = (0.0, 0usize);
            for i in c * CHUNK..p.len().min((c + 1) * CHUNK) {
                if p.kind[i] == ag.kind && !p.fixed[i] {
                    e += 0.5 * p.mass(i) * p.vel[i].norm_squared();
                    n += 1;
                }
            }
            (e, n)
        })
        .collect();
    let (mut e, mut n) = (0.0, 0usize);
    for (pe, pn) in parts {
        e += pe;
        n += pn;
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
            let mut cache = None;
            for (k, v) in vs.iter_mut().enumerate() {
                let i = c * CHUNK + k;
                if kind[i] != ag.kind || fixed[i] {
                    continue;
                }
                let (kick, direction) = draws(&seed, step, id[i], &mut cache);
                if kick < ag.kick_probability {
                    let theta = std::f64::consts::TAU * direction;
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

/// The agitation fix: its disks keep their own (slight) damping, and are
/// kicked after motion.
impl FixSlots for Agitation {
    fn own_damping(&self) -> Option<(KindId, f64)> {
        Some((self.kind, self.damping))
    }
    fn after_motion(&self, scene: &mut Scene) {
        agitate(scene, self);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_depend_on_seed_step_and_id_only() {
        let seed = seed_bytes(5);
        let fresh = |step, id| draws(&seed, step, id, &mut None);
        // Whatever was drawn before (a warm cache of the same batch, of
        // another batch), particle 37 at step 9 gets the same pair.
        let mut warm = None;
        draws(&seed, 9, 36, &mut warm);
        assert_eq!(draws(&seed, 9, 37, &mut warm), fresh(9, 37));
        let mut other = None;
        draws(&seed, 9, 100, &mut other);
        assert_eq!(draws(&seed, 9, 37, &mut other), fresh(9, 37));
        // Other ids, steps and seeds get other draws, all in [0, 1).
        assert_ne!(fresh(9, 37), fresh(9, 38));
        assert_ne!(fresh(9, 37), fresh(10, 37));
        assert_ne!(fresh(9, 37), draws(&seed_bytes(6), 9, 37, &mut None));
        for id in 0..200 {
            let (a, b) = fresh(3, id);
            assert!((0.0..1.0).contains(&a) && (0.0..1.0).contains(&b));
        }
    }
}
