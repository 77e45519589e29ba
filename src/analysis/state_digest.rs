//! A digest of the *simulated* state only — positions, velocities, spins,
//! rotations, radii, densities, contact history, bonds, clumps, walls with
//! their servo state, clock — encoded field by field, independent of the
//! checkpoint format and of provenance. Refactors of the engine or of the
//! checkpoint layout must leave it unchanged (`tests/golden_digests.rs`
//! keeps one per smoke pipeline stage).

use crate::model::Scene;
use sha2::{Digest, Sha256};

/// Hex sha256 of the simulated state of `scene`.
pub fn state_digest(scene: &Scene) -> String {
    let mut h = Sha256::new();
    let mut f = |x: f64| h.update(x.to_bits().to_le_bytes());
    let p = &scene.particles;
    f(p.len() as f64);
    for i in 0..p.len() {
        f(p.id[i] as f64);
        f(p.pos[i].x);
        f(p.pos[i].y);
        f(p.vel[i].x);
        f(p.vel[i].y);
        f(p.rot[i]);
        f(p.omega[i]);
        f(p.radius[i]);
        f(p.density[i]);
        // The kind index: the material index of formats 1–3, which it
        // equals in every stored pipeline (each kind held one material).
        f(p.kind[i].0 as f64);
        f(if p.fixed[i] { 1.0 } else { 0.0 });
        f(p.clump[i].map_or(-1.0, |c| c as f64));
    }
    f(scene.contacts.pairs.len() as f64);
    for c in &scene.contacts.pairs {
        f(c.i as f64);
        f(c.j as f64);
        f(c.fs);
        f(c.fn_);
    }
    f(scene.contacts.walls.len() as f64);
    for c in &scene.contacts.walls {
        f(c.i as f64);
        f(c.w as f64);
        f(c.fs);
        f(c.fn_);
    }
    f(scene.bonds.len() as f64);
    for b in &scene.bonds {
        f(b.i as f64);
        f(b.j as f64);
        f(b.fs);
        f(b.fn_);
        f(b.rest_length);
    }
    f(scene.clumps.len() as f64);
    for c in &scene.clumps {
        f(c.members.len() as f64);
        f(c.com.x);
        f(c.com.y);
        f(c.vel.x);
        f(c.vel.y);
        f(c.angle);
        f(c.omega);
    }
    f(scene.walls.walls.len() as f64);
    for (k, w) in scene.walls.walls.iter().enumerate() {
        f(w.position);
        f(w.velocity);
        f(w.tangential_velocity);
        match scene.servo_of(k) {
            Some(s) => {
                f(s.target_stress);
                f(s.gain);
                f(s.max_speed);
            }
            None => f(-1.0),
        }
    }
    f(scene.time);
    f(scene.step as f64);
    hex::encode(h.finalize())
}
