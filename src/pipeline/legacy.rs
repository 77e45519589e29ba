//! Readers of the older checkpoint formats, each upgraded to today's model
//! exactly as its engine behaved, so `inspect` and `diff` work across
//! versions and an old state continues with the same physics:
//!
//! - **format 3** (up to issue 17's law table): kinds were a fixed enum
//!   (sediment, hydrate, methane), each particle had a material, and the
//!   linear law took its springs from the two materials. Each (material,
//!   kind) in use becomes a kind of today's, in material order, named
//!   after its role (`hydrate-2` for a second hydrate material), with the
//!   material as its springs; each pair gets the law its roles had, with
//!   the linear contact's springs the two materials' in series — the
//!   springs the old engine used. Fixes name the new kinds. (Two materials
//!   of one surface-tensed role become two kinds with Mie 7-6 between
//!   them, which today's engine refuses to step, naming both: it reads
//!   for `inspect` and `diff`.)
//! - **format 2** (up to issue 17's fixes): agitation as a per-kind list
//!   and the servo as a field of each wall; both become fixes
//!   (`model::fixes`): the agitations in their (kind) order, then the
//!   servos in wall order.
//! - **format 1** (up to the grow stage): one optional surface tension and
//!   one optional agitation, no interaction table or id high-water mark:
//!   every pair of the kinds present meets by linear contact, except the
//!   pairs of the surface-tensed kind (Mie 7-6); `next_id` = largest id + 1.

use crate::engine::laws::PassThrough;
use crate::engine::mie_7_6::MieLaw;
use crate::model::{
    Agitation, Axis, Bond, Clump, ContactStore, Fix, InteractionTable, Kind, KindId, Material,
    PairLaw, Particles, RngState, Role, Scene, Servo, Settings, Side, SurfaceTension, Wall,
    WallServo, WallSet,
};
use nalgebra::Vector2;
use serde::Deserialize;

/// Fields today's model has and format 1 lacked (derived when reading it).
pub const DERIVED_IN_FORMAT_1: &[&str] = &["interactions", "next_id", "fixes", "kinds"];
/// … and format 2 (its agitation and wall servos become fixes).
pub const DERIVED_IN_FORMAT_2: &[&str] = &["fixes", "kinds"];
/// … and format 3 (its materials and kind enum become kinds).
pub const DERIVED_IN_FORMAT_3: &[&str] = &["kinds"];

/// The kind enum of formats 1–3, in its index order (what a `KindId` in a
/// fix or surface tension of those formats decodes to).
const OLD_KINDS: [Role; 3] = [Role::Sediment, Role::Hydrate, Role::Methane];

/// Particles of formats 1–3: a kind enum and a material per particle.
#[derive(Deserialize)]
pub struct ParticlesV3 {
    id: Vec<u32>,
    pos: Vec<Vector2<f64>>,
    vel: Vec<Vector2<f64>>,
    rot: Vec<f64>,
    omega: Vec<f64>,
    radius: Vec<f64>,
    density: Vec<f64>,
    material: Vec<u32>,
    kind: Vec<Role>,
    fixed: Vec<bool>,
    clump: Vec<Option<u32>>,
}

#[derive(Deserialize)]
enum PairLawV3 {
    LinearContact,
    Mie76 {
        gamma: f64,
        correction: f64,
        cutoff: Option<f64>,
    },
    None,
}

#[derive(Deserialize)]
struct InteractionV3 {
    a: Role,
    b: Role,
    law: PairLawV3,
}

/// The interaction table of formats 2 and 3: laws between kind enums.
#[derive(Deserialize, Default)]
pub struct InteractionTableV3 {
    entries: Vec<InteractionV3>,
}

impl InteractionTableV3 {
    fn law(&self, a: Role, b: Role) -> Option<&PairLawV3> {
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.entries
            .iter()
            .find(|e| e.a == a && e.b == b)
            .map(|e| &e.law)
    }
}

#[derive(Deserialize)]
pub struct SceneV3 {
    particles: ParticlesV3,
    materials: Vec<Material>,
    walls: WallSet,
    contacts: ContactStore,
    settings: Settings,
    time: f64,
    step: u64,
    rng: RngState,
    interactions: InteractionTableV3,
    fixes: Vec<Fix>,
    clumps: Vec<Clump>,
    bonds: Vec<Bond>,
    next_id: u32,
}

impl SceneV3 {
    pub fn upgrade(self) -> Scene {
        let old = self.particles;
        // One kind per (material, role) in use, in that order.
        let mut used: Vec<(u32, Role)> = old
            .material
            .iter()
            .copied()
            .zip(old.kind.iter().copied())
            .collect();
        used.sort();
        used.dedup();
        let kinds: Vec<Kind> = used
            .iter()
            .map(|&(m, role)| {
                let nth = used.iter().filter(|u| u.1 == role && u.0 < m).count();
                Kind {
                    name: match nth {
                        0 => role.name().to_string(),
                        n => format!("{}-{}", role.name(), n + 1),
                    },
                    role,
                    material: self.materials[m as usize].clone(),
                }
            })
            .collect();
        let id_of = |m: u32, r: Role| KindId(used.binary_search(&(m, r)).expect("in use") as u32);
        let kind = old
            .material
            .iter()
            .zip(&old.kind)
            .map(|(&m, &r)| id_of(m, r))
            .collect();
        let mut interactions = InteractionTable::default();
        for (a, &(_, ra)) in used.iter().enumerate() {
            for (b, &(_, rb)) in used.iter().enumerate().skip(a) {
                let law = match self.interactions.law(ra, rb) {
                    Some(PairLawV3::LinearContact) => PairLaw::linear_between(&kinds[a], &kinds[b]),
                    Some(&PairLawV3::Mie76 {
                        gamma,
                        correction,
                        cutoff,
                    }) => PairLaw::Mie76(MieLaw {
                        gamma,
                        correction,
                        cutoff,
                    }),
                    Some(PairLawV3::None) => PairLaw::None(PassThrough),
                    None => continue,
                };
                interactions.insert_unchecked(KindId(a as u32), KindId(b as u32), law);
            }
        }
        // A fix named an old kind by its enum index: it acts on the first
        // new kind of that role (or keeps a kind id past the kinds, which
        // `inspect` shows as such, when no particle of the role is left).
        let first_of = |old: KindId| {
            let role = OLD_KINDS.get(old.index()).copied();
            used.iter()
                .position(|u| Some(u.1) == role)
                .map_or(KindId(kinds.len() as u32 + old.0), |k| KindId(k as u32))
        };
        let mut fixes = self.fixes;
        for f in fixes.iter_mut() {
            if let Some(k) = f.kind_mut() {
                *k = first_of(*k);
            }
        }
        Scene {
            particles: Particles {
                id: old.id,
                pos: old.pos,
                vel: old.vel,
                rot: old.rot,
                omega: old.omega,
                radius: old.radius,
                density: old.density,
                kind,
                fixed: old.fixed,
                clump: old.clump,
            },
            kinds,
            walls: self.walls,
            contacts: self.contacts,
            settings: self.settings,
            time: self.time,
            step: self.step,
            rng: self.rng,
            interactions,
            fixes,
            clumps: self.clumps,
            bonds: self.bonds,
            next_id: self.next_id,
        }
    }
}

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
    particles: ParticlesV3,
    materials: Vec<Material>,
    walls: WallSetV2,
    contacts: ContactStore,
    settings: Settings,
    time: f64,
    step: u64,
    rng: RngState,
    interactions: InteractionTableV3,
    /// Agitation of format 2; its `kind` decodes to the enum index.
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
        SceneV3 {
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
        .upgrade()
    }
}

#[derive(Deserialize)]
pub struct SceneV1 {
    particles: ParticlesV3,
    materials: Vec<Material>,
    walls: WallSetV2,
    contacts: ContactStore,
    settings: Settings,
    time: f64,
    step: u64,
    rng: RngState,
    /// Its `kind` decodes to the enum index.
    surface: Option<SurfaceTension>,
    agitation: Option<Agitation>,
    clumps: Vec<Clump>,
    bonds: Vec<Bond>,
}

impl SceneV1 {
    pub fn upgrade(self) -> Scene {
        // The kinds present (and the surface-tensed one) meet as format 1's
        // engine had them meet; a stage adding a kind adds its laws.
        let mut roles: Vec<Role> = self.particles.kind.clone();
        let surface_role = self
            .surface
            .as_ref()
            .and_then(|s| OLD_KINDS.get(s.kind.index()).copied());
        roles.extend(surface_role);
        roles.sort();
        roles.dedup();
        let mut entries = Vec::new();
        for (k, &a) in roles.iter().enumerate() {
            for &b in &roles[k..] {
                let law = match (&self.surface, surface_role) {
                    (Some(st), Some(r)) if a == r && b == r => PairLawV3::Mie76 {
                        gamma: st.gamma,
                        correction: st.correction,
                        cutoff: st.cutoff,
                    },
                    _ => PairLawV3::LinearContact,
                };
                entries.push(InteractionV3 { a, b, law });
            }
        }
        let next_id = self.particles.id.iter().max().map_or(0, |m| m + 1);
        SceneV2 {
            particles: self.particles,
            materials: self.materials,
            walls: self.walls,
            contacts: self.contacts,
            settings: self.settings,
            time: self.time,
            step: self.step,
            rng: self.rng,
            interactions: InteractionTableV3 { entries },
            agitation: self.agitation.into_iter().collect(),
            clumps: self.clumps,
            bonds: self.bonds,
            next_id,
        }
        .upgrade()
    }
}
