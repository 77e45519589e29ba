//! Kinds of particle as data (LAMMPS atom types): a scene holds any number
//! of kinds, each with a name, a role and its own contact springs, and
//! every particle names its kind by index. The laws between kinds live in
//! the interaction table (`model::interactions`); the role says only what a
//! kind represents, for the stages and analyses that look for "the grains"
//! or "the hydrate".

use super::Material;
use serde::{Deserialize, Serialize};

/// Index into `Scene::kinds`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct KindId(pub u32);

impl KindId {
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// What the particles of a kind represent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Role {
    /// Sediment grains (single disks or clump members).
    Sediment,
    /// Gas hydrate disks (surface-tensed, grown and split).
    Hydrate,
    /// Methane (gas bubbles of the decay stage).
    Methane,
}

impl Role {
    pub fn name(self) -> &'static str {
        match self {
            Role::Sediment => "sediment",
            Role::Hydrate => "hydrate",
            Role::Methane => "methane",
        }
    }
}

/// One kind of particle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Kind {
    /// Unique within the scene; named in messages, `inspect` and `diff`.
    pub name: String,
    pub role: Role,
    /// The kind's own springs (PFC per-body properties): the default linear
    /// contact of a pair is these in series with the partner's, a wall
    /// contact these in series with the wall's, and they bound the time
    /// step. `density` is the density new particles of the kind get.
    pub material: Material,
}

impl Kind {
    /// A kind named after its role.
    pub fn of_role(role: Role, material: Material) -> Self {
        Kind {
            name: role.name().to_string(),
            role,
            material,
        }
    }
}
