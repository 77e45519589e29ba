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

/// The generator output owned by ids 32·`block` … 32·`block` + 31 at
/// `step`: stream = step, the 128 words from word 128·`block` (two ChaCha8
/// refills of four blocks); the first 32 u64 are their kick draws, the
/// next 32 their direction draws.
fn block_words(seed: &[u8; 32], step: u64, block: u32) -> [u64; 64] {
    let mut g = ChaCha8Rng::from_seed(*seed);
    g.set_stream(step);
    g.set_word_pos(block as u128 * 128);
    let mut w = [0u64; 64];
    for x in w.iter_mut() {
        *x = g.next_u64();
    }
    w
}

/// The two uniform draws of particle `id` from its block's words — (kick?,
/// direction). They depend on (seed, step, id) only — never on thread
/// count, iteration order or which other particles exist.
fn draws_of(words: &[u64; 64], id: u32) -> (f64, f64) {
    let k = (id % IDS_PER_REFILL) as usize;
    // 53 random bits → [0, 1), as rand's f64 sampling does.
    let unit = |x: u64| (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    (unit(words[k]), unit(words[32 + k]))
}

/// The two uniform draws of particle `id` at `step`, generated on their
/// own (the reference for [`StepDraws`]).
#[cfg(test)]
fn draws(seed: &[u8; 32], step: u64, id: u32) -> (f64, f64) {
    draws_of(&block_words(seed, step, id / IDS_PER_REFILL), id)
}

/// One step's generator output for every id block among the agitated
/// disks, each block made once. (After splits a disk's index says nothing
/// of its id — children get new ids — so a cache of the last block missed
/// on most disks and the refills were a fifth of a kicked growth step.)
struct StepDraws {
    /// Per block number: its place in `words`, or `u32::MAX`.
    slot: Vec<u32>,
    words: Vec<[u64; 64]>,
}

impl StepDraws {
    fn new(seed: &[u8; 32], step: u64, ids: impl Iterator<Item = u32>) -> Self {
        let mut slot: Vec<u32> = Vec::new();
        let mut blocks = Vec::new();
        for id in ids {
            let b = (id / IDS_PER_REFILL) as usize;
            if b >= slot.len() {
                slot.resize(b + 1, u32::MAX);
            }
            if slot[b] == u32::MAX {
                slot[b] = blocks.len() as u32;
                blocks.push(b as u32);
            }
        }
        let words = blocks
            .par_iter()
            .map(|&b| block_words(seed, step, b))
            .collect();
        StepDraws { slot, words }
    }

    /// The draws of `id` (one of the ids it was made for).
    fn of(&self, id: u32) -> (f64, f64) {
        let j = self.slot[(id / IDS_PER_REFILL) as usize] as usize;
        draws_of(&self.words[j], id)
    }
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
    let agitated = |i: &usize| kind[*i] == ag.kind && !fixed[*i];
    let table = StepDraws::new(&seed, step, (0..id.len()).filter(agitated).map(|i| id[i]));
    p.vel
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(c, vs)| {
            let mut kicked = 0;
            for (k, v) in vs.iter_mut().enumerate() {
                let i = c * CHUNK + k;
                if !agitated(&i) {
                    continue;
                }
                let (kick, direction) = table.of(id[i]);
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
        // Particle 37 at step 9 gets the same pair from a table made for
        // any set of ids, in any order.
        for ids in [vec![37, 36], vec![100, 5000, 37], vec![37]] {
            let t = StepDraws::new(&seed, 9, ids.into_iter());
            assert_eq!(t.of(37), draws(&seed, 9, 37));
        }
        // Other ids, steps and seeds get other draws, all in [0, 1).
        assert_ne!(draws(&seed, 9, 37), draws(&seed, 9, 38));
        assert_ne!(draws(&seed, 9, 37), draws(&seed, 10, 37));
        assert_ne!(draws(&seed, 9, 37), draws(&seed_bytes(6), 9, 37));
        let t = StepDraws::new(&seed, 3, (0..200).rev());
        for id in 0..200 {
            let (a, b) = t.of(id);
            assert_eq!((a, b), draws(&seed, 3, id));
            assert!((0.0..1.0).contains(&a) && (0.0..1.0).contains(&b));
        }
    }
}
