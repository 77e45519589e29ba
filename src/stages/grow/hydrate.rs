//! The hydrate kind in a scene: its springs, Mie law, contact with the
//! other kinds and agitation (`install_hydrate`), and measures of it.

use super::GrowParams;
use crate::engine::mie_7_6::OVERLAP_STIFFNESS_FACTOR;
use crate::model::{
    Agitation, Kind, KindId, Material, PairLaw, Role, Scene, StochasticRescale, SurfaceTension,
    Thermostat,
};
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

/// Indices of the grains (every disk whose kind is not hydrate).
pub fn grains(scene: &Scene) -> Vec<usize> {
    let hydrate = scene.has_role(Role::Hydrate);
    (0..hydrate.len()).filter(|&i| !hydrate[i]).collect()
}

/// Hydrate area of a scene, m² per metre depth.
pub fn hydrate_area(scene: &Scene) -> f64 {
    let p = &scene.particles;
    let hydrate = scene.has_role(Role::Hydrate);
    (0..p.len())
        .filter(|&i| hydrate[i])
        .map(|i| PI * p.radius[i] * p.radius[i])
        .sum()
}

/// The kind the grow stage's hydrate disks are (the scene's `hydrate`).
pub fn hydrate_kind(scene: &Scene) -> Option<KindId> {
    scene
        .kinds
        .iter()
        .position(|k| k.name == HYDRATE && k.role == Role::Hydrate)
        .map(|k| KindId(k as u32))
}

/// Name of the grow stage's hydrate kind.
pub const HYDRATE: &str = "hydrate";

/// Add the hydrate kind to the scene, or retune it: its springs, its Mie
/// law, linear contact with every other kind, agitation (idempotent, so a
/// continued growth with the same parameters finds the same set-up; a
/// stage with other springs retunes every hydrate disk, as one with
/// another γ does). Returns (the kind, max radius of a disk in the
/// emptiest place).
pub fn install_hydrate(scene: &mut Scene, p: &GrowParams) -> Result<(KindId, f64)> {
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
        density: p.simulated_density(),
    };
    let (kind, retuned) = match hydrate_kind(scene) {
        Some(k) => {
            let changed = scene.kinds[k.index()].material != mat;
            scene.kinds[k.index()].material = mat;
            (k, changed)
        }
        None => (scene.add_kind(Kind::of_role(Role::Hydrate, mat))?, true),
    };
    scene.set_surface_tension(SurfaceTension {
        kind,
        gamma: p.gamma,
        correction: p.correction,
        cutoff: p.cutoff,
    })?;
    // Hydrate meets every other kind by plain contact, the two kinds'
    // springs in series (recomputed when the hydrate's springs change).
    for other in (0..scene.kinds.len() as u32).map(KindId) {
        if other != kind && (retuned || scene.interactions.law(other, kind).is_none()) {
            let law =
                PairLaw::linear_between(&scene.kinds[other.index()], &scene.kinds[kind.index()]);
            scene.set_law(other, kind, law)?;
        }
    }
    let target_energy = p.kinetic_energy * g_eff * 2.0 * MEAN_RADIUS_RATIO * r_max;
    match p.thermostat {
        Thermostat::Kicks => scene.set_agitation(Agitation {
            kind,
            target_energy,
            kick_probability: p.kick_probability,
            damping: p.hydrate_damping,
            seed: p.seed,
        }),
        Thermostat::Rescale => scene.set_rescale(StochasticRescale {
            kind,
            target_energy,
            relaxation_steps: p.rescale_steps,
            seed: p.seed,
        }),
    }
    Ok((kind, r_max))
}
