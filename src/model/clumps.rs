//! Rigid clumps: aligned member disks that move as one body (clay plates,
//! thesis p3 §4.1). Contacts act on the members and are summed onto the
//! clump; members of one clump never contact each other.

use super::Particles;
use nalgebra::{Rotation2, Vector2};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Clump {
    /// Member particle indices, ascending.
    pub members: Vec<u32>,
    /// Member centres relative to the centre of mass in the body frame
    /// (the frame at `angle` = 0).
    pub offsets: Vec<Vector2<f64>>,
    /// Centre of mass, m.
    pub com: Vector2<f64>,
    /// Velocity of the centre of mass (at the last half step), m/s.
    pub vel: Vector2<f64>,
    /// Rotation of the body frame, rad.
    pub angle: f64,
    pub omega: f64,
    /// Mass, kg/m, and moment of inertia about the centre of mass, kg m.
    pub mass: f64,
    pub inertia: f64,
}

impl Clump {
    /// A clump of `members` as they lie now (body frame = current frame),
    /// at rest. Mass, centre and inertia follow from the member disks
    /// (overlaps between members are counted twice — members of a plate
    /// only touch).
    pub fn from_members(p: &Particles, mut members: Vec<u32>) -> Self {
        members.sort_unstable();
        let mass: f64 = members.iter().map(|&i| p.mass(i as usize)).sum();
        let com = members
            .iter()
            .map(|&i| p.mass(i as usize) * p.pos[i as usize])
            .fold(Vector2::zeros(), |a, b| a + b)
            / mass;
        let inertia = members
            .iter()
            .map(|&i| {
                p.inertia(i as usize)
                    + p.mass(i as usize) * (p.pos[i as usize] - com).norm_squared()
            })
            .sum();
        let offsets = members.iter().map(|&i| p.pos[i as usize] - com).collect();
        Clump {
            members,
            offsets,
            com,
            vel: Vector2::zeros(),
            angle: 0.0,
            omega: 0.0,
            mass,
            inertia,
        }
    }

    /// World position of member `k`.
    pub fn member_position(&self, k: usize) -> Vector2<f64> {
        self.com + Rotation2::new(self.angle) * self.offsets[k]
    }

    /// Kinetic energy of the rigid body, J/m.
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.mass * self.vel.norm_squared() + 0.5 * self.inertia * self.omega * self.omega
    }
}
