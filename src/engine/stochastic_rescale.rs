//! The stochastic velocity rescaling fix (`model::StochasticRescale`):
//! Bussi, Donadio & Parrinello's canonical thermostat on one kind's disks,
//! about their mean velocity.
//!
//! With K the kinetic energy about the mean velocity u, N_f = 2 (n − 1)
//! degrees of freedom, K̄ = N_f k_B T / 2 the target and c = e^(−1/τ) per
//! step, the scaled energy is
//! K' = c K + (1 − c) K̄ (R₁² + S) / N_f + 2 √(c (1 − c) K K̄ / N_f) R₁,
//! R₁ a standard normal and S a χ² variable of N_f − 1 degrees of freedom
//! (their eq. A7), and every velocity becomes u + √(K'/K) (v − u). The
//! draws come from a ChaCha stream keyed by (seed, step), and K is summed
//! in fixed chunks in chunk order: the same bits on any thread count.

use super::fixes::FixSlots;
use crate::model::{KindId, Scene, StochasticRescale};
use nalgebra::Vector2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{ChiSquared, Distribution, StandardNormal};
use rayon::prelude::*;

/// Disks per parallel task of the sums.
const CHUNK: usize = 1024;

/// Below this share of the target a kind is cold: it is given velocities.
const COLD: f64 = 1e-6;

fn generator(seed: u64, step: u64) -> ChaCha8Rng {
    let mut s = [0u8; 32];
    s[..8].copy_from_slice(&seed.to_le_bytes());
    s[8..16].copy_from_slice(b"rescale\0");
    let mut g = ChaCha8Rng::from_seed(s);
    g.set_stream(step);
    g
}

/// Momentum, mass and the count of the free disks of `kind`, and Σ ½ m v²,
/// summed in chunk order.
fn sums(scene: &Scene, kind: KindId) -> (Vector2<f64>, f64, usize, f64) {
    let p = &scene.particles;
    let parts: Vec<(Vector2<f64>, f64, usize, f64)> = (0..p.len().div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let (mut mv, mut m, mut n, mut e) = (Vector2::zeros(), 0.0, 0usize, 0.0);
            for i in c * CHUNK..p.len().min((c + 1) * CHUNK) {
                if p.kind[i] == kind && !p.fixed[i] {
                    let mi = p.mass(i);
                    mv += p.vel[i] * mi;
                    m += mi;
                    n += 1;
                    e += 0.5 * mi * p.vel[i].norm_squared();
                }
            }
            (mv, m, n, e)
        })
        .collect();
    parts
        .into_iter()
        .fold((Vector2::zeros(), 0.0, 0, 0.0), |a, b| {
            (a.0 + b.0, a.1 + b.1, a.2 + b.2, a.3 + b.3)
        })
}

/// The scaled kinetic energy K' of eq. A7 for energy `k`, target `k_bar`,
/// `nf` degrees of freedom and relaxation time `tau` steps.
pub fn rescaled_energy(k: f64, k_bar: f64, nf: f64, tau: f64, g: &mut ChaCha8Rng) -> f64 {
    let c = (-1.0 / tau).exp();
    let r1: f64 = StandardNormal.sample(g);
    let s = if nf > 1.0 {
        ChiSquared::new(nf - 1.0).expect("nf > 1").sample(g)
    } else {
        0.0
    };
    c * k
        + (1.0 - c) * k_bar * (r1 * r1 + s) / nf
        + 2.0 * r1 * (c * (1.0 - c) * k * k_bar / nf).sqrt()
}

impl StochasticRescale {
    /// Rescale the kind's velocities about their mean (one step).
    pub fn apply(&self, scene: &mut Scene) {
        let (mv, m, n, e) = sums(scene, self.kind);
        if n < 2 || m <= 0.0 {
            return;
        }
        let u = mv / m;
        // Kinetic energy about the mean velocity.
        let k = e - 0.5 * m * u.norm_squared();
        let nf = 2.0 * (n - 1) as f64;
        let k_bar = self.target_energy * (n - 1) as f64;
        let mut g = generator(self.seed, scene.step);
        if k < COLD * k_bar {
            self.start(scene, &mut g);
            return;
        }
        let k_new = rescaled_energy(k, k_bar, nf, self.relaxation_steps, &mut g).max(0.0);
        let a = (k_new / k).sqrt();
        let (kind, fixed) = (&scene.particles.kind, &scene.particles.fixed);
        scene
            .particles
            .vel
            .par_iter_mut()
            .enumerate()
            .for_each(|(i, v)| {
                if kind[i] == self.kind && !fixed[i] {
                    *v = u + (*v - u) * a;
                }
            });
    }

    /// A cold kind's start: every free disk a velocity of random direction
    /// (drawn in particle order) and the target energy.
    fn start(&self, scene: &mut Scene, g: &mut ChaCha8Rng) {
        use rand::RngExt;
        let p = &mut scene.particles;
        for i in 0..p.len() {
            if p.kind[i] == self.kind && !p.fixed[i] {
                let theta = std::f64::consts::TAU * g.random::<f64>();
                let speed = (2.0 * self.target_energy / p.mass(i)).sqrt();
                p.vel[i] = speed * Vector2::new(theta.cos(), theta.sin());
            }
        }
    }
}

/// Its disks carry no local damping; the rescaling runs after motion.
impl FixSlots for StochasticRescale {
    fn own_damping(&self) -> Option<(KindId, f64)> {
        Some((self.kind, 0.0))
    }
    fn after_motion(&self, scene: &mut Scene) {
        self.apply(scene);
    }
}
