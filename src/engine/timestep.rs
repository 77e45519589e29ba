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

/// √(m/k) minimised over all free particles, s. `None` for a scene with no
/// free particle (nothing to integrate).
pub fn critical_dt(scene: &Scene) -> Option<f64> {
    let p = &scene.particles;
    let nk = scene.kinds.len();
    // The smallest radius of each kind present (∞ for a kind absent).
    let mut r_min = vec![f64::INFINITY; nk];
    for i in 0..p.len() {
        let k = p.kind[i].index();
        r_min[k] = r_min[k].min(p.radius[i]);
    }
    // Per kind, the laws it meets with the kinds present.
    let laws: Vec<Vec<(&crate::model::PairLaw, f64)>> = (0..nk)
        .map(|a| {
            (0..nk)
                .filter(|&b| r_min[b].is_finite())
                .filter_map(|b| {
                    scene
                        .interactions
                        .law(KindId(a as u32), KindId(b as u32))
                        .map(|l| (l, r_min[b]))
                })
                .collect()
        })
        .collect();
    // The smallest m/k, in parallel (a minimum is exact in any order),
    // then one square root (monotone, so the root of the minimum is the
    // minimum of the roots, bit for bit).
    (0..p.len())
        .into_par_iter()
        .with_min_len(4096)
        .filter(|&i| !p.fixed[i])
        .map(|i| {
            let kind = scene.kind_of(i);
            let own = &kind.material;
            let mut k = own.kn.max(own.ks);
            for (law, r_partner) in &laws[p.kind[i].index()] {
                k = k.max(law.law().timestep_stiffness(own, p.radius[i], *r_partner));
            }
            p.mass(i) / k
        })
        .reduce_with(f64::min)
        .map(f64::sqrt)
}

/// The time step a stage uses: safety × critical estimate.
pub fn time_step(scene: &Scene) -> Option<f64> {
    critical_dt(scene).map(|dt| dt * scene.settings.dt_safety)
}
