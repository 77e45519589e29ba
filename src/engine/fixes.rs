//! The fixes of the scene in the loop's fixed slots (LAMMPS: each fix
//! declares the hooks it uses; the order is the list order, never changed
//! at run time). The slots of one step, in order:
//!
//! 1. **after forces** — body forces (N) on top of every contact, bond and
//!    Mie force (buoyancy will sit here);
//! 2. **wall control** — wall speeds from the measured wall stresses
//!    (servo), before motion;
//! 3. **own damping** — a kind's local damping replacing the scene's
//!    (agitated disks), read by the motion phase;
//! 4. **after motion** — velocity changes after integration (agitation).
//!
//! Each fix's slots live in the engine file of its kernel (`agitation.rs`,
//! `servo.rs`); adding a fix is its payload (`model::fixes`), its slots in
//! one file, and one line in [`slots_of`].

use super::step::{StepStats, MAX_WALLS};
use crate::model::{Fix, ParticleKind, Scene, WallSet};
use nalgebra::Vector2;

/// The slots a fix may fill; each defaults to doing nothing.
pub trait FixSlots {
    /// Add body forces (N) to particles.
    fn after_forces(&self, _scene: &Scene, _force: &mut [Vector2<f64>]) {}
    /// Set wall speeds from the step's wall stresses; `wall_k` is the
    /// summed contact stiffness on each wall.
    fn wall_control(
        &self,
        _walls: &mut WallSet,
        _stats: &StepStats,
        _wall_k: &[f64; MAX_WALLS],
        _dt: f64,
    ) {
    }
    /// A kind whose disks take this local damping instead of the scene's.
    fn own_damping(&self) -> Option<(ParticleKind, f64)> {
        None
    }
    /// Change velocities after motion.
    fn after_motion(&self, _scene: &mut Scene) {}
}

/// The slots of one fix.
fn slots_of(f: &Fix) -> &dyn FixSlots {
    match f {
        Fix::Agitation(a) => a,
        Fix::Servo(s) => s,
    }
}

/// Slot 1 for every fix, in list order.
pub fn after_forces(scene: &Scene, force: &mut [Vector2<f64>]) {
    for f in &scene.fixes {
        slots_of(f).after_forces(scene, force);
    }
}

/// Slot 2 for every fix, in list order.
pub fn wall_control(scene: &mut Scene, stats: &StepStats, wall_k: &[f64; MAX_WALLS], dt: f64) {
    let (fixes, walls) = (&scene.fixes, &mut scene.walls);
    for f in fixes {
        slots_of(f).wall_control(walls, stats, wall_k, dt);
    }
}

/// Slot 3: the own damping of each kind that has one (the last fix to
/// name a kind wins), indexed by kind.
pub fn own_damping(scene: &Scene) -> Vec<Option<f64>> {
    let mut d = vec![None; crate::model::interactions::KINDS.len()];
    for f in &scene.fixes {
        if let Some((kind, alpha)) = slots_of(f).own_damping() {
            d[kind.index()] = Some(alpha);
        }
    }
    d
}

/// Slot 4 for every fix, in list order. The list is taken out of the
/// scene while its fixes act on the scene, and put back.
pub fn after_motion(scene: &mut Scene) {
    if scene.fixes.is_empty() {
        return;
    }
    let fixes = std::mem::take(&mut scene.fixes);
    for f in &fixes {
        slots_of(f).after_motion(scene);
    }
    scene.fixes = fixes;
}
