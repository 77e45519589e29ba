//! One time step as a fixed sequence of phases:
//!
//! 1. detect   — cell-list search for touching disks and disk–wall contacts;
//! 2. history  — merge the new contact set with the stored shear forces;
//! 3. forces   — linear spring + Coulomb law per contact (parallel, each
//!    contact writes only its own slot);
//! 4. gather   — sum contact forces onto particles and walls in contact order;
//! 5. servo    — new wall speeds from the measured wall stresses;
//! 6. motion   — damped central differences per free particle (parallel);
//! 7. walls    — move walls; advance the clock;
//! 8. check    — NaN, per-step travel and overlap bounds.
//!
//! Every reduction runs in a fixed order, so the result is bit-identical for
//! any thread count.

use super::contact_linear::LinearSpring;
use super::integrate::advance;
use super::neighbours::CellGrid;
use super::servo::servo_speed;
use crate::model::{Axis, PairContact, Scene, WallContact};
use nalgebra::Vector2;
use rayon::prelude::*;
use std::fmt;

/// Scratch buffers reused between steps. Holds no state that matters for the
/// result: a fresh workspace gives the same step.
#[derive(Default)]
pub struct Workspace {
    grid: CellGrid,
    candidates: Vec<(u32, u32)>,
    pairs: Vec<PairContact>,
    walls: Vec<WallContact>,
    pair_force: Vec<Vector2<f64>>,
    force: Vec<Vector2<f64>>,
    torque: Vec<f64>,
}

/// Scalars of one step (what telemetry records).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepStats {
    pub kinetic_energy: f64,
    /// Mean |net force| over free particles, N.
    pub mean_unbalanced_force: f64,
    /// Mean normal force over all contacts, N.
    pub mean_contact_force: f64,
    pub pair_contacts: u32,
    pub wall_contacts: u32,
    /// Normal force on each wall (left, right, bottom, top), N.
    pub wall_force: [f64; 4],
    /// Normal stress on each wall, Pa (force / wall length).
    pub wall_stress: [f64; 4],
    /// Largest overlap / smaller radius over all pair contacts.
    pub max_overlap_ratio: f64,
}

impl StepStats {
    /// Mean unbalanced-force ratio (PFC): mean |F_net| / mean contact force.
    /// Zero when there is no contact and no force.
    pub fn unbalanced_ratio(&self) -> f64 {
        if self.mean_contact_force > 0.0 {
            self.mean_unbalanced_force / self.mean_contact_force
        } else if self.mean_unbalanced_force > 0.0 {
            f64::INFINITY
        } else {
            0.0
        }
    }
}

/// Why a step was refused: the state is no longer a trustworthy solution.
#[derive(Clone, Debug, PartialEq)]
pub struct Instability {
    pub step: u64,
    /// Particle id (not index).
    pub particle: u32,
    pub other: Option<u32>,
    pub reason: String,
}

impl fmt::Display for Instability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "simulation unstable at step {}: particle {}",
            self.step, self.particle
        )?;
        if let Some(o) = self.other {
            write!(f, " (with particle {o})")?;
        }
        write!(
            f,
            ": {} — reduce dt_safety or check stiffness and initial overlaps",
            self.reason
        )
    }
}

impl std::error::Error for Instability {}

const CHUNK: usize = 4096;

/// Advance `scene` by one step of length `dt`.
pub fn step(scene: &mut Scene, ws: &mut Workspace, dt: f64) -> Result<StepStats, Instability> {
    let n = scene.particles.len();
    let mut stats = StepStats::default();

    // 1–2. detect and merge history.
    {
        let p = &scene.particles;
        ws.grid.build(&p.pos, &p.radius);
        ws.grid
            .touching_pairs(&p.pos, &p.radius, &mut ws.candidates);
        ws.pairs.clear();
        let old = &scene.contacts.pairs;
        let mut k = 0;
        for &(i, j) in &ws.candidates {
            let key = ((i as u64) << 32) | j as u64;
            while k < old.len() && old[k].key() < key {
                k += 1;
            }
            let fs = if k < old.len() && old[k].key() == key {
                old[k].fs
            } else {
                0.0
            };
            ws.pairs.push(PairContact { i, j, fs, fn_: 0.0 });
        }
        ws.walls.clear();
        let oldw = &scene.contacts.walls;
        let mut k = 0;
        for (w, wall) in scene.walls.walls.iter().enumerate() {
            for i in 0..n {
                let c = match wall.axis {
                    Axis::X => p.pos[i].x,
                    Axis::Y => p.pos[i].y,
                };
                let gap = (c - wall.position) * wall.inward();
                if gap < p.radius[i] {
                    let key = ((w as u64) << 32) | i as u64;
                    while k < oldw.len() && oldw[k].key() < key {
                        k += 1;
                    }
                    let fs = if k < oldw.len() && oldw[k].key() == key {
                        oldw[k].fs
                    } else {
                        0.0
                    };
                    ws.walls.push(WallContact {
                        i: i as u32,
                        w: w as u32,
                        fs,
                        fn_: 0.0,
                    });
                }
            }
        }
    }

    // 3. forces per pair contact.
    let p = &scene.particles;
    let mats = &scene.materials;
    ws.pair_force.resize(ws.pairs.len(), Vector2::zeros());
    ws.pairs
        .par_chunks_mut(CHUNK)
        .zip(ws.pair_force.par_chunks_mut(CHUNK))
        .for_each(|(cs, fs)| {
            for (c, f) in cs.iter_mut().zip(fs.iter_mut()) {
                let (i, j) = (c.i as usize, c.j as usize);
                let d = p.pos[j] - p.pos[i];
                let dist = d.norm();
                let nrm = d / dist;
                let t = Vector2::new(-nrm.y, nrm.x);
                let overlap = p.radius[i] + p.radius[j] - dist;
                let vt = (p.vel[j] - p.vel[i]).dot(&t)
                    - p.omega[j] * p.radius[j]
                    - p.omega[i] * p.radius[i];
                let law = LinearSpring::between(
                    &mats[p.material[i] as usize],
                    &mats[p.material[j] as usize],
                );
                let (fn_, fsh) = law.forces(overlap, vt, dt, c.fs);
                c.fs = fsh;
                c.fn_ = fn_;
                *f = -fn_ * nrm + fsh * t;
            }
        });

    // 4. gather in contact order.
    ws.force.clear();
    ws.force.resize(n, Vector2::zeros());
    ws.torque.clear();
    ws.torque.resize(n, 0.0);
    let mut fn_sum = 0.0;
    let mut max_ratio = 0.0_f64;
    let mut worst = None;
    for (c, f) in ws.pairs.iter().zip(&ws.pair_force) {
        let (i, j) = (c.i as usize, c.j as usize);
        ws.force[i] += f;
        ws.force[j] -= f;
        ws.torque[i] += p.radius[i] * c.fs;
        ws.torque[j] += p.radius[j] * c.fs;
        fn_sum += c.fn_;
        let ratio = c.fn_
            / LinearSpring::between(&mats[p.material[i] as usize], &mats[p.material[j] as usize])
                .kn
            / p.radius[i].min(p.radius[j]);
        if ratio > max_ratio {
            max_ratio = ratio;
            worst = Some((i, j));
        }
    }
    let mut wall_k = [0.0; 4];
    for c in ws.walls.iter_mut() {
        let i = c.i as usize;
        let wall = &scene.walls.walls[c.w as usize];
        let (cpos, wvel) = match wall.axis {
            Axis::X => (p.pos[i].x, Vector2::new(wall.velocity, 0.0)),
            Axis::Y => (p.pos[i].y, Vector2::new(0.0, wall.velocity)),
        };
        let gap = (cpos - wall.position) * wall.inward();
        let overlap = p.radius[i] - gap;
        // Normal from the particle towards the wall.
        let nrm = match wall.axis {
            Axis::X => Vector2::new(-wall.inward(), 0.0),
            Axis::Y => Vector2::new(0.0, -wall.inward()),
        };
        let t = Vector2::new(-nrm.y, nrm.x);
        let vt = (wvel - p.vel[i]).dot(&t) - p.omega[i] * p.radius[i];
        let law = LinearSpring::with_wall(&mats[p.material[i] as usize], wall);
        let (fn_, fsh) = law.forces(overlap, vt, dt, c.fs);
        c.fs = fsh;
        c.fn_ = fn_;
        let f = -fn_ * nrm + fsh * t;
        ws.force[i] += f;
        ws.torque[i] += p.radius[i] * fsh;
        stats.wall_force[c.w as usize] += fn_;
        wall_k[c.w as usize] += law.kn;
        fn_sum += fn_;
        let ratio = overlap / p.radius[i];
        if ratio > max_ratio {
            max_ratio = ratio;
            worst = Some((i, usize::MAX));
        }
    }
    let ncontacts = ws.pairs.len() + ws.walls.len();
    stats.pair_contacts = ws.pairs.len() as u32;
    stats.wall_contacts = ws.walls.len() as u32;
    stats.mean_contact_force = if ncontacts > 0 {
        fn_sum / ncontacts as f64
    } else {
        0.0
    };
    stats.max_overlap_ratio = max_ratio;
    for w in 0..scene.walls.walls.len().min(4) {
        stats.wall_stress[w] = stats.wall_force[w] / scene.walls.length(w);
    }
    if max_ratio > scene.settings.max_overlap_ratio {
        let (i, j) = worst.expect("a contact set the ratio");
        return Err(Instability {
            step: scene.step,
            particle: p.id[i],
            other: (j != usize::MAX).then(|| p.id[j]),
            reason: format!(
                "overlap of {:.3} × radius exceeds the bound {} (max_overlap_ratio)",
                max_ratio, scene.settings.max_overlap_ratio
            ),
        });
    }

    // 5. servo walls.
    for w in 0..scene.walls.walls.len() {
        let len = scene.walls.length(w);
        let wall = &scene.walls.walls[w];
        if wall.servo.is_some() {
            let v = servo_speed(wall, stats.wall_stress[w], wall_k[w], len, dt);
            scene.walls.walls[w].velocity = v * wall.inward();
        }
    }

    // 6. motion, chunked so partial sums combine in a fixed order.
    let alpha = scene.settings.damping;
    let g = scene.settings.gravity;
    let force = &ws.force;
    let torque = &ws.torque;
    let p = &mut scene.particles;
    let (pos, vel, omega, rot) = (&mut p.pos, &mut p.vel, &mut p.omega, &mut p.rot);
    let (radius, density, fixed) = (&p.radius, &p.density, &p.fixed);
    let partials: Vec<(f64, f64, u32, Option<(usize, String)>)> = pos
        .par_chunks_mut(CHUNK)
        .zip(vel.par_chunks_mut(CHUNK))
        .zip(omega.par_chunks_mut(CHUNK))
        .zip(rot.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(c, (((xs, vs), ws_), rs))| {
            let (mut ke, mut unbal, mut free, mut bad) = (0.0, 0.0, 0u32, None);
            for k in 0..xs.len() {
                let i = c * CHUNK + k;
                if fixed[i] {
                    continue;
                }
                let r = radius[i];
                let m = density[i] * std::f64::consts::PI * r * r;
                let inertia = 0.5 * m * r * r;
                let f = force[i] + m * g;
                let (v, w) = advance(vs[k], ws_[k], f, torque[i], m, inertia, alpha, dt);
                vs[k] = v;
                ws_[k] = w;
                xs[k] += v * dt;
                rs[k] += w * dt;
                ke += 0.5 * m * v.norm_squared() + 0.5 * inertia * w * w;
                unbal += f.norm();
                free += 1;
                if bad.is_none() {
                    let travel = v.norm() * dt;
                    if !(xs[k].x.is_finite() && xs[k].y.is_finite() && w.is_finite()) {
                        bad = Some((i, "position or velocity is not finite (NaN/inf)".to_string()));
                    } else if travel > 0.5 * r {
                        bad = Some((
                            i,
                            format!(
                                "moved {:.3e} m in one step, more than half its radius {:.3e} m (runaway kinetic energy)",
                                travel, r
                            ),
                        ));
                    }
                }
            }
            (ke, unbal, free, bad)
        })
        .collect();
    let mut free = 0u32;
    let mut unbal = 0.0;
    for (ke, u, fr, bad) in partials {
        if let Some((i, reason)) = bad {
            return Err(Instability {
                step: scene.step,
                particle: p.id[i],
                other: None,
                reason,
            });
        }
        stats.kinetic_energy += ke;
        unbal += u;
        free += fr;
    }
    stats.mean_unbalanced_force = if free > 0 { unbal / free as f64 } else { 0.0 };

    // 7. walls and clock.
    for wall in scene.walls.walls.iter_mut() {
        wall.position += wall.velocity * dt;
    }
    std::mem::swap(&mut scene.contacts.pairs, &mut ws.pairs);
    std::mem::swap(&mut scene.contacts.walls, &mut ws.walls);
    scene.time += dt;
    scene.step += 1;
    Ok(stats)
}
