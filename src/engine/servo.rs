//! Servo-controlled walls (PFC style, Itasca 2002).
//!
//! The wall speed that would correct a stress error Δσ within one step is
//! Δσ L / (Σk Δt), where Σk is the summed normal stiffness of the contacts on
//! the wall and L its length. A relaxation factor α < 1 keeps the loop stable:
//! v = α L (σ_target − σ_measured) / (Σk Δt), capped at ±v_max. With no
//! contact on the wall it approaches at v_max.

use crate::model::Wall;

/// Inward speed (m/s, positive = towards the sample) for one servo wall.
pub fn servo_speed(
    wall: &Wall,
    measured_stress: f64,
    stiffness_sum: f64,
    length: f64,
    dt: f64,
) -> f64 {
    let Some(s) = &wall.servo else { return 0.0 };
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
