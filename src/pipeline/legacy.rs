//! Reader of checkpoint format 1 (clathrate up to the grow stage): the
//! scene had one optional surface tension and one optional agitation and
//! no interaction table or id high-water mark. A format-1 checkpoint is
//! read into today's model with those derived exactly as format 1's engine
//! behaved: every pair of the kinds present by linear contact, except the
//! pairs of the surface-tensed kind (Mie 7-6); `next_id` = largest id + 1. So `inspect`
//! and `diff` work across versions, and a format-1 state continues with
//! the same physics.

use crate::model::{
    Agitation, Bond, Clump, ContactStore, InteractionTable, Material, ParticleKind, Particles,
    RngState, Scene, Settings, SurfaceTension, WallSet,
};
use serde::Deserialize;

/// Fields today's model has and format 1 lacked (derived when reading it).
pub const DERIVED_IN_FORMAT_1: &[&str] = &["interactions", "next_id"];

#[derive(Deserialize)]
pub struct SceneV1 {
    pub particles: Particles,
    pub materials: Vec<Material>,
    pub walls: WallSet,
    pub contacts: ContactStore,
    pub settings: Settings,
    pub time: f64,
    pub step: u64,
    pub rng: RngState,
    pub surface: Option<SurfaceTension>,
    pub agitation: Option<Agitation>,
    pub clumps: Vec<Clump>,
    pub bonds: Vec<Bond>,
}

impl SceneV1 {
    pub fn upgrade(self) -> Scene {
        // The kinds present (and the surface-tensed one) meet as format 1's
        // engine had them meet; a stage adding a kind adds its laws.
        let mut kinds: Vec<ParticleKind> = self.particles.kind.clone();
        kinds.extend(self.surface.iter().map(|s| s.kind));
        kinds.sort();
        kinds.dedup();
        let mut interactions = InteractionTable::linear_between(&kinds);
        if let Some(st) = &self.surface {
            interactions.set(st.kind, st.kind, st.law());
        }
        let next_id = self.particles.next_id();
        Scene {
            particles: self.particles,
            materials: self.materials,
            walls: self.walls,
            contacts: self.contacts,
            settings: self.settings,
            time: self.time,
            step: self.step,
            rng: self.rng,
            interactions,
            agitation: self.agitation.into_iter().collect(),
            clumps: self.clumps,
            bonds: self.bonds,
            next_id,
        }
    }
}
