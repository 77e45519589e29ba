//! Readers of the older checkpoint formats, each upgraded to today's model
//! exactly as its engine behaved, so `inspect` and `diff` work across
//! versions and an old state continues with the same physics:
//!
//! - **format 2** (up to issue 17): agitation as a per-kind list and the
//!   servo as a field of each wall; both become fixes (`model::fixes`):
//!   the agitations in their (kind) order, then the servos in wall order.
//! - **format 1** (up to the grow stage): one optional surface tension and
//!   one optional agitation, no interaction table or id high-water mark:
//!   every pair of the kinds present meets by linear contact, except the
//!   pairs of the surface-tensed kind (Mie 7-6); `next_id` = largest id + 1.

use crate::model::{
    Agitation, Axis, Bond, Clump, ContactStore, Fix, InteractionTable, Material, ParticleKind,
    Particles, RngState, Scene, Servo, Settings, Side, SurfaceTension, Wall, WallServo, WallSet,
};
use serde::Deserialize;

/// Fields today's model has and format 1 lacked (derived when reading it).
pub const DERIVED_IN_FORMAT_1: &[&str] = &["interactions", "next_id", "fixes"];
/// … and format 2 (its agitation and wall servos become fixes).
pub const DERIVED_IN_FORMAT_2: &[&str] = &["fixes"];

/// A wall of formats 1 and 2: the servo was part of it.
#[derive(Deserialize)]
pub struct WallV2 {
    name: String,
    axis: Axis,
    side: Side,
    position: f64,
    velocity: f64,
    kn: f64,
    ks: f64,
    friction: f64,
    servo: Option<Servo>,
    extent: Option<[f64; 2]>,
    tangential_velocity: f64,
}

#[derive(Deserialize)]
pub struct WallSetV2 {
    walls: Vec<WallV2>,
}

impl WallSetV2 {
    /// Today's walls and the servo fixes, in wall order.
    fn upgrade(self) -> (WallSet, Vec<Fix>) {
        let mut servos = Vec::new();
        let walls = self
            .walls
            .into_iter()
            .enumerate()
            .map(|(k, w)| {
                if let Some(servo) = w.servo {
                    servos.push(Fix::Servo(WallServo {
                        wall: k as u32,
                        servo,
                    }));
                }
                Wall {
                    name: w.name,
                    axis: w.axis,
                    side: w.side,
                    position: w.position,
                    velocity: w.velocity,
                    kn: w.kn,
                    ks: w.ks,
                    friction: w.friction,
                    extent: w.extent,
                    tangential_velocity: w.tangential_velocity,
                }
            })
            .collect();
        (WallSet { walls }, servos)
    }
}

#[derive(Deserialize)]
pub struct SceneV2 {
    particles: Particles,
    materials: Vec<Material>,
    walls: WallSetV2,
    contacts: ContactStore,
    settings: Settings,
    time: f64,
    step: u64,
    rng: RngState,
    interactions: InteractionTable,
    agitation: Vec<Agitation>,
    clumps: Vec<Clump>,
    bonds: Vec<Bond>,
    next_id: u32,
}

impl SceneV2 {
    pub fn upgrade(self) -> Scene {
        let (walls, servos) = self.walls.upgrade();
        let mut fixes: Vec<Fix> = self.agitation.into_iter().map(Fix::Agitation).collect();
        fixes.extend(servos);
        Scene {
            particles: self.particles,
            materials: self.materials,
            walls,
            contacts: self.contacts,
            settings: self.settings,
            time: self.time,
            step: self.step,
            rng: self.rng,
            interactions: self.interactions,
            fixes,
            clumps: self.clumps,
            bonds: self.bonds,
            next_id: self.next_id,
        }
    }
}

#[derive(Deserialize)]
pub struct SceneV1 {
    particles: Particles,
    materials: Vec<Material>,
    walls: WallSetV2,
    contacts: ContactStore,
    settings: Settings,
    time: f64,
    step: u64,
    rng: RngState,
    surface: Option<SurfaceTension>,
    agitation: Option<Agitation>,
    clumps: Vec<Clump>,
    bonds: Vec<Bond>,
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
        SceneV2 {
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
        .upgrade()
    }
}
