//! The summary figures `inspect` prints and `diff` compares.

use super::stress::{contact_stress, wall_stress};
use crate::model::Scene;
use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub step: u64,
    pub time: f64,
    pub particles: usize,
    /// Particle count per kind, in kind order.
    pub per_kind: BTreeMap<String, usize>,
    pub box_width: f64,
    pub box_height: f64,
    pub porosity: f64,
    pub void_ratio: f64,
    /// [σxx, σxy, σyy] from the walls, Pa.
    pub wall_stress: [f64; 3],
    /// [σxx, σxy, σyy] from the contacts (Love–Weber), Pa.
    pub contact_stress: [f64; 3],
    pub pair_contacts: usize,
    pub wall_contacts: usize,
    /// Z = (2 C_pp + C_pw) / N.
    pub coordination: f64,
    pub kinetic_energy: f64,
}

impl Summary {
    pub fn of(scene: &Scene) -> Self {
        let p = &scene.particles;
        let mut per_kind = BTreeMap::new();
        for (k, kind) in scene.kinds.iter().enumerate() {
            let c = p.kind.iter().filter(|x| x.index() == k).count();
            if c > 0 {
                per_kind.insert(kind.name.clone(), c);
            }
        }
        let ws = wall_stress(scene);
        let cs = contact_stress(scene);
        let (npp, npw) = (scene.contacts.pairs.len(), scene.contacts.walls.len());
        Summary {
            step: scene.step,
            time: scene.time,
            particles: p.len(),
            per_kind,
            box_width: scene.walls.width(),
            box_height: scene.walls.height(),
            porosity: scene.porosity(),
            void_ratio: scene.void_ratio(),
            wall_stress: [ws[(0, 0)], ws[(0, 1)], ws[(1, 1)]],
            contact_stress: [cs[(0, 0)], cs[(0, 1)], cs[(1, 1)]],
            pair_contacts: npp,
            wall_contacts: npw,
            coordination: if p.is_empty() {
                0.0
            } else {
                (2 * npp + npw) as f64 / p.len() as f64
            },
            kinetic_energy: p.kinetic_energy(),
        }
    }
}
