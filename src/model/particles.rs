//! Disks stored as a struct of arrays: each field one contiguous vector, so
//! force and integration passes stream through memory.

use super::KindId;
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// Stable identity across stages (never reused), used to match particles
    /// between checkpoints.
    pub id: Vec<u32>,
    /// Centre position, m.
    pub pos: Vec<Vector2<f64>>,
    /// Velocity at the last half step, m/s.
    pub vel: Vec<Vector2<f64>>,
    /// Rotation angle, rad.
    pub rot: Vec<f64>,
    /// Angular velocity, rad/s.
    pub omega: Vec<f64>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Density, kg/m³.
    pub density: Vec<f64>,
    /// Index into `Scene::kinds`: the kind, and with it the springs and
    /// the laws the particle meets others by.
    pub kind: Vec<KindId>,
    /// Fixed particles are not integrated (they still exert forces).
    pub fixed: Vec<bool>,
    /// Index into `Scene::clumps` for members of a rigid clump.
    pub clump: Vec<Option<u32>>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        id: u32,
        pos: Vector2<f64>,
        vel: Vector2<f64>,
        omega: f64,
        radius: f64,
        density: f64,
        kind: KindId,
    ) {
        self.id.push(id);
        self.pos.push(pos);
        self.vel.push(vel);
        self.rot.push(0.0);
        self.omega.push(omega);
        self.radius.push(radius);
        self.density.push(density);
        self.kind.push(kind);
        self.fixed.push(false);
        self.clump.push(None);
    }

    /// Mass per metre of depth, kg/m.
    #[inline]
    pub fn mass(&self, i: usize) -> f64 {
        self.density[i] * PI * self.radius[i] * self.radius[i]
    }

    /// Moment of inertia of a disk, m r²/2.
    #[inline]
    pub fn inertia(&self, i: usize) -> f64 {
        0.5 * self.mass(i) * self.radius[i] * self.radius[i]
    }

    pub fn solid_area(&self) -> f64 {
        self.radius.iter().map(|r| PI * r * r).sum()
    }

    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                0.5 * self.mass(i) * self.vel[i].norm_squared()
                    + 0.5 * self.inertia(i) * self.omega[i] * self.omega[i]
            })
            .sum()
    }

    pub fn next_id(&self) -> u32 {
        self.id.iter().max().map_or(0, |m| m + 1)
    }
}
