//! Law of motion: central differences with PFC local damping.
//!
//! v(t+Δt/2) = v(t−Δt/2) + (F + F_d) Δt / m, x(t+Δt) = x(t) + v(t+Δt/2) Δt,
//! with the local damping force F_d = −α |F| sign(v) applied per degree of
//! freedom (x, y, rotation). Damping opposes the motion, so in a collision it
//! adds to the spring force while the contact loads and subtracts while it
//! unloads; for a two-disk impact this gives the restitution coefficient
//! e = √((1−α)/(1+α)) (see the collision test).

use nalgebra::Vector2;

/// One degree of freedom: new velocity from force `f`, mass `m`.
#[inline]
pub fn damped_velocity(v: f64, f: f64, m: f64, alpha: f64, dt: f64) -> f64 {
    // sign(0) = 0: a body at rest receives the undamped force.
    let s = if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    };
    v + (f - alpha * f.abs() * s) * dt / m
}

/// Advance one free disk; returns its new velocity and angular velocity.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn advance(
    vel: Vector2<f64>,
    omega: f64,
    force: Vector2<f64>,
    torque: f64,
    mass: f64,
    inertia: f64,
    alpha: f64,
    dt: f64,
) -> (Vector2<f64>, f64) {
    (
        Vector2::new(
            damped_velocity(vel.x, force.x, mass, alpha, dt),
            damped_velocity(vel.y, force.y, mass, alpha, dt),
        ),
        damped_velocity(omega, torque, inertia, alpha, dt),
    )
}
