//! Placing the hydrate nuclei "in the mid of the pore" (thesis p1 §2.2.1):
//! one in the largest pore near a point, or n in distinct random pores
//! drawn from a counter-based stream.

use super::hydrate::grains;
use super::GrowParams;
use crate::engine::pores::{clearance, largest_pore_near};
use crate::model::topology::NewParticle;
use crate::model::{KindId, Scene};
use anyhow::{bail, Result};
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Seed bytes of the nucleation draws.
fn nucleation_point(seed: u64, k: u64) -> Vector2<f64> {
    let mut s = [0u8; 32];
    s[..8].copy_from_slice(&seed.to_le_bytes());
    s[8..16].copy_from_slice(b"nucleate");
    let mut g = ChaCha8Rng::from_seed(s);
    g.set_stream(k);
    let unit = |x: u64| (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    Vector2::new(unit(g.next_u64()), unit(g.next_u64()))
}

/// The box-relative point (fractions) as coordinates.
fn in_box(scene: &Scene, f: Vector2<f64>) -> Vector2<f64> {
    let w = &scene.walls.walls;
    let (x0, y0) = (w[0].position, w[2].position);
    Vector2::new(
        x0 + f.x * scene.walls.width(),
        y0 + f.y * scene.walls.height(),
    )
}

/// A placed nucleus: id, position, radius and the radius of its pore.
pub struct Nucleus {
    pub id: u32,
    pub pos: Vector2<f64>,
    pub radius: f64,
    pub pore: f64,
}

/// Place the nuclei.
pub fn nucleate(
    scene: &mut Scene,
    p: &GrowParams,
    kind: KindId,
    r_max: f64,
) -> Result<Vec<Nucleus>> {
    let parts = &scene.particles;
    let grain_max = grains(scene)
        .into_iter()
        .map(|i| parts.radius[i])
        .fold(0.0_f64, f64::max);
    // Search one largest grain radius around the point (the pore it is in
    // or next to); without grains, the point itself.
    let search = if grain_max > 0.0 { grain_max } else { 0.0 };
    let r_seed = p.seed_radius * r_max;
    let mut placed: Vec<Nucleus> = Vec::new();
    let attempts = 100 * p.nuclei as u64;
    let mut k = 0u64;
    while (placed.len() as u32) < p.nuclei {
        if k >= attempts.max(1) {
            bail!(
                "placed {} of {} nuclei in {attempts} draws: too few free pores of radius ≥ {:.3e} m (lower `nuclei` or `seed_radius`)",
                placed.len(),
                p.nuclei,
                r_seed
            );
        }
        let f = if p.nuclei == 1 {
            Vector2::new(p.near[0], p.near[1])
        } else {
            nucleation_point(p.seed, k)
        };
        k += 1;
        let target = in_box(scene, f);
        let s = &*scene;
        let (q, pore) = if search > 0.0 {
            largest_pore_near(s, target, search, |i| s.particles.kind[i] == kind)
        } else {
            let c = clearance(s, target, |_| false);
            (target, c)
        };
        let taken = placed.iter().any(|n| (n.pos - q).norm() < n.pore.max(pore));
        if pore <= r_seed || taken {
            if p.nuclei == 1 {
                bail!(
                    "the largest pore near `near` = {:?} has radius {:.3e} m, too small for a nucleus of {:.3e} m (`seed_radius` × max radius)",
                    p.near,
                    pore,
                    r_seed
                );
            }
            continue;
        }
        let i = scene.insert_particle(NewParticle {
            pos: q,
            vel: Vector2::zeros(),
            omega: 0.0,
            radius: r_seed,
            density: p.simulated_density(),
            kind,
        })?;
        placed.push(Nucleus {
            id: scene.particles.id[i],
            pos: q,
            radius: r_seed,
            pore,
        });
    }
    Ok(placed)
}
