//! The hydrate kind in a scene: its material, Mie law, contact with
//! grains and agitation (`install_hydrate`), and measures of it.

use super::GrowParams;
use crate::engine::mie_7_6::OVERLAP_STIFFNESS_FACTOR;
use crate::model::{Agitation, Material, PairLaw, ParticleKind, Scene, SurfaceTension};
use anyhow::{bail, Result};
use std::f64::consts::PI;

/// Mean radius of a growing hydrate disk in units of its maximum: disks
/// live between a fresh child (0.4641) and the split (1). The agitation's
/// well depth γ_eff · 2r is taken at this radius, so the hydrate is the
/// du Noüy fluid at its mean disk size.
pub const MEAN_RADIUS_RATIO: f64 = 0.5 * (1.0 + 0.464_101_615_137_754_6);

/// A scene with no particles in a rigid square box of side `side` (walls
/// 1e9 N/m, overlap bound 1.0): where a free hydrate cluster grows in zero
/// gravity (set `max_radius`); used by `tests/grow.rs` and
/// `examples/free_cluster`.
pub fn empty_box(side: f64) -> Scene {
    Scene::new(
        crate::model::Particles::default(),
        vec![],
        crate::model::WallSet::rectangle(side, side, 1e9, 0.0, 0.0),
        crate::model::Settings {
            max_overlap_ratio: 1.0,
            ..crate::model::Settings::default()
        },
        1,
    )
}

/// Indices of the grains (every disk that is not hydrate).
pub fn grains(scene: &Scene) -> Vec<usize> {
    let k = &scene.particles.kind;
    (0..k.len())
        .filter(|&i| k[i] != ParticleKind::Hydrate)
        .collect()
}

/// Hydrate area of a scene, m² per metre depth.
pub fn hydrate_area(scene: &Scene) -> f64 {
    let p = &scene.particles;
    (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Hydrate)
        .map(|i| PI * p.radius[i] * p.radius[i])
        .sum()
}

/// Add the hydrate kind to the scene: material, surface tension and
/// agitation (idempotent, so a continued growth finds the same set-up).
/// Returns (material index, max radius of a disk in the emptiest place).
pub fn install_hydrate(scene: &mut Scene, p: &GrowParams) -> Result<(u32, f64)> {
    let g_eff = p.gamma_eff();
    let parts = &scene.particles;
    let grain = grains(scene);
    let grain_min = grain
        .iter()
        .map(|&i| parts.radius[i])
        .fold(f64::INFINITY, f64::min);
    let r_max = match (p.max_radius, grain_min.is_finite()) {
        (Some(r), _) => r,
        (None, true) => grain_min / p.split_ratio,
        (None, false) => {
            bail!("a scene without grains needs `max_radius` (m) for the hydrate disks")
        }
    };
    let k = p.stiffness.unwrap_or_else(|| {
        let mie = OVERLAP_STIFFNESS_FACTOR * 42.0 * g_eff / (2.0 * r_max);
        // A grain pressing with the force it carries at the sample stress,
        // F ≈ σ · 2 r̄ (per metre depth), indents a disk of r_max by at most
        // a tenth of its radius. A rigid plate carries the force of its
        // whole length: its member radius times its member count.
        let body_radius = |i: usize| match parts.clump[i] {
            Some(c) => parts.radius[i] * scene.clumps[c as usize].members.len() as f64,
            None => parts.radius[i],
        };
        let r_mean = grain.iter().map(|&i| body_radius(i)).sum::<f64>() / grain.len().max(1) as f64;
        let stress = p.stress.unwrap_or(0.0).max(
            (0..scene.walls.walls.len())
                .filter_map(|w| scene.servo_of(w).map(|s| s.target_stress))
                .fold(0.0, f64::max),
        );
        mie.max(stress * 2.0 * r_mean / (0.1 * r_max))
    });
    let mat = Material {
        kn: k,
        ks: k,
        friction: p.friction,
        density: p.density,
    };
    let index = match scene.materials.iter().position(|m| *m == mat) {
        Some(i) => i,
        None => {
            scene.materials.push(mat);
            scene.materials.len() - 1
        }
    };
    scene.set_surface_tension(SurfaceTension {
        kind: ParticleKind::Hydrate,
        gamma: p.gamma,
        correction: p.correction,
        cutoff: p.cutoff,
    });
    // Hydrate meets grains by plain contact (unless the input says else).
    if scene
        .interactions
        .law(ParticleKind::Sediment, ParticleKind::Hydrate)
        .is_none()
    {
        scene.interactions.set(
            ParticleKind::Sediment,
            ParticleKind::Hydrate,
            PairLaw::LinearContact,
        );
    }
    scene.set_agitation(Agitation {
        kind: ParticleKind::Hydrate,
        target_energy: p.kinetic_energy * g_eff * 2.0 * MEAN_RADIUS_RATIO * r_max,
        kick_probability: p.kick_probability,
        damping: p.hydrate_damping,
        seed: p.seed,
    });
    Ok((index as u32, r_max))
}
