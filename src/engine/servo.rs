//! Servo-controlled walls (PFC style, Itasca 2002).
//!
//! The wall speed that would correct a stress error Δσ within one step is
//! Δσ L / (Σk Δt), where Σk is the summed normal stiffness of the contacts on
//! the wall and L its length. A relaxation factor α < 1 keeps the loop stable:
//! v = α L (σ_target − σ_measured) / (Σk Δt), capped at ±v_max. With no
//! contact on the wall it approaches at v_max.

use super::fixes::FixSlots;
use super::step::{StepStats, MAX_WALLS};
use crate::model::{Servo, WallServo, WallSet};

/// Inward speed (m/s, positive = towards the sample) for one servo wall.
pub fn servo_speed(
    s: &Servo,
    measured_stress: f64,
    stiffness_sum: f64,
    length: f64,
    dt: f64,
) -> f64 {
    let err = s.target_stress - measured_stress;
    let v = if stiffness_sum > 0.0 {
        s.gain * length * err / (stiffness_sum * dt)
    } else if err > 0.0 {
        s.max_speed
    } else {
        0.0
    };
    v.clamp(-s.max_speed, s.max_speed)
}

/// The servo fix: the wall's speed from the stress it measured this step.
impl FixSlots for WallServo {
    fn wall_control(
        &self,
        walls: &mut WallSet,
        stats: &StepStats,
        wall_k: &[f64; MAX_WALLS],
        dt: f64,
    ) {
        let w = self.wall as usize;
        if w >= walls.walls.len() || w >= MAX_WALLS {
            return;
        }
        let len = walls.length(w);
        let v = servo_speed(&self.servo, stats.wall_stress[w], wall_k[w], len, dt);
        walls.walls[w].velocity = v * walls.walls[w].inward();
    }
}
