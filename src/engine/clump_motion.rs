//! Law of motion of rigid clumps: the forces and torques on the members are
//! summed about the centre of mass (in member order), the body is advanced
//! with the same damped central differences as a disk (local damping per
//! degree of freedom), and the members are placed rigidly:
//! x_k = x_c + R(θ) d_k, v_k = v_c + ω × (x_k − x_c), ω_k = ω.

use super::integrate::damped_velocity;
use crate::model::Scene;
use nalgebra::{Rotation2, Vector2};

/// Sums of one step over all clumps (kinetic energy, Σ|F| and count).
#[derive(Default)]
pub struct ClumpSums {
    pub kinetic: f64,
    pub unbalanced: f64,
    pub count: u32,
}

/// Advance every clump by `dt` from the member forces and torques.
pub fn advance_clumps(
    scene: &mut Scene,
    force: &[Vector2<f64>],
    torque: &[f64],
    dt: f64,
) -> ClumpSums {
    let alpha = scene.settings.damping;
    let g = scene.settings.gravity;
    let mut sums = ClumpSums::default();
    let p = &mut scene.particles;
    for c in scene.clumps.iter_mut() {
        let (mut f, mut t) = (c.mass * g, 0.0);
        for &i in &c.members {
            let i = i as usize;
            let arm = p.pos[i] - c.com;
            f += force[i];
            t += arm.x * force[i].y - arm.y * force[i].x + torque[i];
        }
        c.vel = Vector2::new(
            damped_velocity(c.vel.x, f.x, c.mass, alpha, dt),
            damped_velocity(c.vel.y, f.y, c.mass, alpha, dt),
        );
        c.omega = damped_velocity(c.omega, t, c.inertia, alpha, dt);
        c.com += c.vel * dt;
        c.angle += c.omega * dt;
        let rot = Rotation2::new(c.angle);
        for (k, &i) in c.members.iter().enumerate() {
            let i = i as usize;
            let arm = rot * c.offsets[k];
            p.pos[i] = c.com + arm;
            p.vel[i] = c.vel + c.omega * Vector2::new(-arm.y, arm.x);
            p.omega[i] = c.omega;
            p.rot[i] = c.angle;
        }
        sums.kinetic += c.kinetic_energy();
        sums.unbalanced += f.norm();
        sums.count += 1;
    }
    sums
}
