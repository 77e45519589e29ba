//! Critical time step of the explicit central-difference scheme.
//!
//! A single mass m on a spring k is stable for Δt < 2 √(m/k). A disk in a
//! packing sees several contacts at once and rotates as well (I = m r²/2), so
//! we take the conservative estimate Δt_crit = min_i √(m_i / k_i), with k_i the
//! stiffest spring the particle can meet: its material's normal or shear
//! stiffness, a wall's, and for surface-tensed disks the Mie overlap spring
//! 4·42γ/σ at the smallest σ it can form (r_i + the smallest member radius).
//! The result is multiplied by a safety factor (default 0.2, `Settings`).
//! The series combination of two particle springs is softer than either, so
//! using the single-particle stiffness keeps the estimate on the safe side.

use super::mie_7_6::OVERLAP_STIFFNESS_FACTOR;
use crate::model::Scene;

/// √(m/k) minimised over all free particles, s. `None` for a scene with no
/// free particle (nothing to integrate).
pub fn critical_dt(scene: &Scene) -> Option<f64> {
    let p = &scene.particles;
    // Per surface-tensed kind: its overlap-spring constant and smallest disk.
    let mut mie = [None; crate::model::interactions::KINDS.len()];
    for st in scene.surface_tensions() {
        let r_min = (0..p.len())
            .filter(|&i| p.kind[i] == st.kind)
            .map(|i| p.radius[i])
            .fold(f64::INFINITY, f64::min);
        mie[st.kind.index()] = Some((
            OVERLAP_STIFFNESS_FACTOR * 42.0 * st.effective_gamma(),
            r_min,
        ));
    }
    (0..p.len())
        .filter(|&i| !p.fixed[i])
        .map(|i| {
            let m = &scene.materials[p.material[i] as usize];
            // A wall spring acts in series with the particle's, so it is
            // never stiffer than the particle's own: it does not enter.
            let mut k = m.kn.max(m.ks);
            if let Some((k_sigma, r_min)) = mie[p.kind[i].index()] {
                k = k.max(k_sigma / (p.radius[i] + r_min));
            }
            (p.mass(i) / k).sqrt()
        })
        .reduce(f64::min)
}

/// The time step a stage uses: safety × critical estimate.
pub fn time_step(scene: &Scene) -> Option<f64> {
    critical_dt(scene).map(|dt| dt * scene.settings.dt_safety)
}
