//! Critical time step of the explicit central-difference scheme.
//!
//! A single mass m on a spring k is stable for Δt < 2 √(m/k). A disk in a
//! packing sees several contacts at once and rotates as well (I = m r²/2), so
//! we take the conservative estimate Δt_crit = min_i √(m_i / k_i), with k_i the
//! stiffest spring the particle can meet: its kind's own normal or shear
//! stiffness (a wall contact is that in series with the wall's, so never
//! stiffer), and the stiffest spring each law of its kind's pairs with the
//! kinds present puts on it (`Law::timestep_stiffness`: for the linear
//! contact the pair's springs, for the Mie 7-6 law the overlap spring
//! 4·42γ/σ at the smallest σ it can form, r_i + the partner kind's
//! smallest radius). The result is multiplied by a safety factor (default
//! 0.2, `Settings`).

use crate::model::{KindId, Scene};
use rayon::prelude::*;

/// Particles per parallel task of the estimate.
const CHUNK: usize = 4096;

/// √(m/k) minimised over all free particles, s. `None` for a scene with no
/// free particle (nothing to integrate).
///
/// It runs before every step of a stage whose radii change, so it is kept
/// cheap: the stiffness of the laws that ignore the radii (and the kind's
/// own springs) is taken once per kind, and only the rest per disk, with
/// the laws dispatched statically. A maximum is exact in any order, so
/// this is the same number as folding every law per disk.
pub fn critical_dt(scene: &Scene) -> Option<f64> {
    let p = &scene.particles;
    let nk = scene.kinds.len();
    // The smallest radius of each kind present (∞ for a kind absent); a
    // minimum is exact in any order, so the chunks run in parallel.
    let r_min = p
        .radius
        .par_chunks(CHUNK)
        .zip(p.kind.par_chunks(CHUNK))
        .map(|(radius, kind)| {
            let mut m = vec![f64::INFINITY; nk];
            for (r, k) in radius.iter().zip(kind) {
                let slot = &mut m[k.index()];
                *slot = slot.min(*r);
            }
            m
        })
        .reduce_with(|mut a, b| {
            for (x, y) in a.iter_mut().zip(b) {
                *x = x.min(y);
            }
            a
        })
        .unwrap_or_else(|| vec![f64::INFINITY; nk]);
    // Per kind: the stiffness that does not depend on the radii, and the
    // laws (with the partner kind's smallest radius) that do.
    let per_kind: Vec<(f64, Vec<(&crate::model::PairLaw, f64)>)> = (0..nk)
        .map(|a| {
            let own = &scene.kinds[a].material;
            let mut k = own.kn.max(own.ks);
            let mut by_radius = Vec::new();
            for b in (0..nk).filter(|&b| r_min[b].is_finite()) {
                let Some(law) = scene.interactions.law(KindId(a as u32), KindId(b as u32)) else {
                    continue;
                };
                if law.law().timestep_stiffness_is_radius_free() {
                    k = k.max(law.timestep_stiffness(own, 0.0, r_min[b]));
                } else {
                    by_radius.push((law, r_min[b]));
                }
            }
            (k, by_radius)
        })
        .collect();
    // The smallest m/k, in parallel (a minimum is exact in any order),
    // then one square root (monotone, so the root of the minimum is the
    // minimum of the roots, bit for bit).
    // Plain loops over fixed chunks: the per-item plumbing of a parallel
    // iterator cost more than the arithmetic. NaN is the identity of
    // `f64::min` (which ignores it), so this is the minimum of the free
    // particles' values whatever the chunking; `None` when none is free.
    let (lowest, any_free) = (0..p.len().div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let (mut lowest, mut any_free) = (f64::NAN, false);
            for i in c * CHUNK..p.len().min((c + 1) * CHUNK) {
                if p.fixed[i] {
                    continue;
                }
                let a = p.kind[i].index();
                let (mut k, by_radius) = (per_kind[a].0, &per_kind[a].1);
                let own = &scene.kinds[a].material;
                for (law, r_partner) in by_radius {
                    k = k.max(law.timestep_stiffness(own, p.radius[i], *r_partner));
                }
                lowest = lowest.min(p.mass(i) / k);
                any_free = true;
            }
            (lowest, any_free)
        })
        .reduce(|| (f64::NAN, false), |a, b| (a.0.min(b.0), a.1 | b.1));
    any_free.then(|| lowest.sqrt())
}

/// The time step a stage uses: safety × critical estimate.
pub fn time_step(scene: &Scene) -> Option<f64> {
    critical_dt(scene).map(|dt| dt * scene.settings.dt_safety)
}
