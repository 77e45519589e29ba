//! The motion phase of a step: damped central differences per free
//! particle (parallel, fixed chunks so partial sums combine in a fixed
//! order), the fixes' own damping per kind, driven fixed particles, rigid
//! clumps, and the travel bound that refuses a runaway state.

use super::clump_motion::advance_clumps;
use super::fixes;
use super::integrate::advance;
use super::step::{Instability, StepStats, Workspace};
use crate::model::Scene;
use rayon::prelude::*;

const CHUNK: usize = 4096;

/// Per-chunk partial sums of the motion phase.
#[derive(Default)]
struct MotionSums {
    kinetic: f64,
    unbalanced: f64,
    free: u32,
    bad: Option<(usize, String)>,
}

/// Phase 5: damped central differences, chunked so partial sums combine in
/// a fixed order.
pub(super) fn motion(
    scene: &mut Scene,
    ws: &mut Workspace,
    dt: f64,
    stats: &mut StepStats,
) -> Result<(), Instability> {
    let alpha = scene.settings.damping;
    // Agitated disks carry their own (slight) damping.
    fixes::own_damping(scene, &mut ws.own_damping);
    let own_damping = &ws.own_damping;
    let g = scene.settings.gravity;
    let skip_scalars = ws.skip_scalars;
    let (force, torque) = (&ws.force, &ws.torque);
    let p = &mut scene.particles;
    let (pos, vel, omega, rot) = (&mut p.pos, &mut p.vel, &mut p.omega, &mut p.rot);
    let (radius, density, fixed, kind, clump) =
        (&p.radius, &p.density, &p.fixed, &p.kind, &p.clump);
    let partials: Vec<MotionSums> = pos
        .par_chunks_mut(CHUNK)
        .zip(vel.par_chunks_mut(CHUNK))
        .zip(omega.par_chunks_mut(CHUNK))
        .zip(rot.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, (((xs, vs), om), rs))| {
            let mut sum = MotionSums::default();
            for k in 0..xs.len() {
                let i = c * CHUNK + k;
                if fixed[i] {
                    // Fixed disks are not integrated; a fixed disk with a
                    // velocity is driven: it moves at that velocity (a
                    // kinematic probe, a rigid block pulled out).
                    xs[k] += vs[k] * dt;
                    rs[k] += om[k] * dt;
                    continue;
                }
                if clump[i].is_some() {
                    // Clump members move with their clump (below).
                    continue;
                }
                let r = radius[i];
                let m = density[i] * std::f64::consts::PI * r * r;
                let inertia = 0.5 * m * r * r;
                let f = force[i] + m * g;
                let a = own_damping[kind[i].index()].unwrap_or(alpha);
                let (v, w) = advance(vs[k], om[k], f, torque[i], m, inertia, a, dt);
                vs[k] = v;
                om[k] = w;
                xs[k] += v * dt;
                rs[k] += w * dt;
                if !skip_scalars {
                    sum.kinetic += 0.5 * m * v.norm_squared() + 0.5 * inertia * w * w;
                    sum.unbalanced += f.norm();
                }
                sum.free += 1;
                // Squared travel against the bound: no square root per disk
                // on the (always taken) good path.
                let travel2 = v.norm_squared() * (dt * dt);
                if sum.bad.is_none() && !(travel2 <= 0.25 * r * r && w.is_finite()) {
                    let travel = v.norm() * dt;
                    if !(xs[k].x.is_finite() && xs[k].y.is_finite() && w.is_finite()) {
                        sum.bad = Some((i, "position or velocity is not finite (NaN/inf)".to_string()));
                    } else if travel > 0.5 * r {
                        sum.bad = Some((
                            i,
                            format!(
                                "moved {travel:.3e} m in one step, more than half its radius {r:.3e} m (runaway kinetic energy)"
                            ),
                        ));
                    }
                }
            }
            sum
        })
        .collect();
    let (mut free, mut unbalanced) = (0u32, 0.0);
    for s in partials {
        if let Some((i, reason)) = s.bad {
            return Err(Instability {
                step: scene.step,
                particle: p.id[i],
                other: None,
                reason,
            });
        }
        stats.kinetic_energy += s.kinetic;
        unbalanced += s.unbalanced;
        free += s.free;
    }
    if !scene.clumps.is_empty() {
        let c = advance_clumps(scene, force, torque, dt);
        stats.kinetic_energy += c.kinetic;
        unbalanced += c.unbalanced;
        free += c.count;
        // The per-step travel bound applies to members as to free disks.
        let p = &scene.particles;
        for cl in &scene.clumps {
            for &i in &cl.members {
                let i = i as usize;
                let travel = p.vel[i].norm() * dt;
                if !(p.pos[i].x.is_finite() && p.pos[i].y.is_finite()) || travel > 0.5 * p.radius[i]
                {
                    return Err(Instability {
                        step: scene.step,
                        particle: p.id[i],
                        other: None,
                        reason: format!(
                            "clump member moved {travel:.3e} m in one step (or is not finite)"
                        ),
                    });
                }
            }
        }
    }
    stats.mean_unbalanced_force = if free > 0 {
        unbalanced / free as f64
    } else {
        0.0
    };
    Ok(())
}
