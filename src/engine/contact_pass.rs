//! The contact phases of a step: detect (refresh the Verlet list, and in
//! one fused pass over its candidate pairs keep the touching ones, carry
//! their shear-force history and apply the linear law; collect the
//! disk–wall contacts), the bond pass, and the gather (sum the forces onto
//! particles and walls in contact order, bit-identical for any thread
//! count).

use super::bond_contact::bond_forces;
use super::contact_linear::LinearContact;
use super::neighbours::PairFilter;
use super::step::{Instability, StepStats, Workspace, MAX_WALLS};
use crate::model::{Axis, PairContact, Particles, Scene, Wall, WallContact};
use nalgebra::Vector2;
use rayon::prelude::*;

/// Coordinate of a point along a wall's axis.
#[inline]
fn along(wall: &Wall, p: &Vector2<f64>) -> f64 {
    match wall.axis {
        Axis::X => p.x,
        Axis::Y => p.y,
    }
}

/// Coordinate of a point along the wall line (the other axis).
#[inline]
fn across(wall: &Wall, p: &Vector2<f64>) -> f64 {
    match wall.axis {
        Axis::X => p.y,
        Axis::Y => p.x,
    }
}

/// Unit vector of a wall's axis.
#[inline]
fn axis_unit(wall: &Wall) -> Vector2<f64> {
    match wall.axis {
        Axis::X => Vector2::new(1.0, 0.0),
        Axis::Y => Vector2::new(0.0, 1.0),
    }
}

/// Shear force stored for `key` in the key-sorted history `old`, advancing
/// the forward-only cursor `k` (keys are queried in increasing order); zero
/// for a new contact.
fn carried_shear<T>(old: &[T], k: &mut usize, key: u64, entry: impl Fn(&T) -> (u64, f64)) -> f64 {
    while *k < old.len() && entry(&old[*k]).0 < key {
        *k += 1;
    }
    match old.get(*k).map(&entry) {
        Some((found, fs)) if found == key => fs,
        _ => 0.0,
    }
}

/// A touching pair and what the contact law made of it this step.
#[derive(Clone, Copy)]
pub(super) struct PairOut {
    contact: PairContact,
    /// Force on i (j gets the opposite), N.
    force: Vector2<f64>,
    torque_i: f64,
    torque_j: f64,
    /// Overlap / smaller radius.
    overlap_ratio: f64,
}

/// Candidate pairs per task of the fused contact pass.
pub(super) const PAIR_CHUNK: usize = 8192;

/// Phase 1: the contacts of this step, carrying their shear-force history,
/// with their forces (pairs) and the disk–wall contacts (forces in gather).
pub(super) fn detect(scene: &Scene, ws: &mut Workspace, dt: f64) {
    let p = &scene.particles;
    // With a periodic boundary along x the left and right walls are not
    // there: placed at infinity, no disk comes near them.
    let periodic = scene.periodic_x().is_some();
    let walls: Vec<(usize, f64, f64)> = scene
        .walls
        .walls
        .iter()
        .map(|w| match w.axis {
            Axis::X if periodic => (0, -w.inward() * f64::INFINITY, w.inward()),
            Axis::X => (0, w.position, w.inward()),
            Axis::Y => (1, w.position, w.inward()),
        })
        .collect();
    // The contact law of each pair of kinds, from the table, rebuilt only
    // when the table changes (a stage adding the hydrate kind); pairs
    // without one (the hydrate's own, the Mie pass's) stay out of the list.
    let nk = scene.kinds.len();
    if ws.contact_of.0 != scene.interactions || ws.contact_of.1 != nk {
        ws.contact = scene.interactions.contact_matrix(nk);
        ws.contact_of = (scene.interactions.clone(), nk);
        ws.contact_needed = ws.contact.iter().map(Option::is_some).collect();
        // The pairs the list leaves out follow the table.
        ws.neighbours.invalidate();
    }
    let filter = PairFilter {
        kind: &p.kind,
        needed: &ws.contact_needed,
        kinds: nk,
    };
    ws.neighbours
        .update_filtered(&p.pos, &p.radius, &walls, Some(filter));
    pair_contacts(scene, ws, dt);
    ws.walls.clear();
    let old = &scene.contacts.walls;
    let mut k = 0;
    for &(w, i) in &ws.neighbours.walls {
        let wall = &scene.walls.walls[w as usize];
        let gap = (along(wall, &p.pos[i as usize]) - wall.position) * wall.inward();
        if gap < p.radius[i as usize] && wall.covers(across(wall, &p.pos[i as usize])) {
            let key = ((w as u64) << 32) | i as u64;
            // Corners of finite walls (the shear box's halves) are not
            // modelled: a disk reaching a face from beyond its end would
            // start with a deep overlap; such a new contact is not made,
            // the disk is left to the other half.
            let corner = wall.extent.is_some()
                && gap < 0.75 * p.radius[i as usize]
                && old.binary_search_by_key(&key, |c| c.key()).is_err();
            if !corner {
                let fs = carried_shear(old, &mut k, key, |c| (c.key(), c.fs));
                ws.walls.push(WallContact { i, w, fs, fn_: 0.0 });
            }
        }
    }
}

/// Geometry and relative motion of a disk pair: n from i to j, t = perp(n).
struct PairKinematics {
    n: Vector2<f64>,
    t: Vector2<f64>,
    dist: f64,
    overlap: f64,
    /// Tangential velocity of j relative to i at the contact point.
    vt: f64,
}

impl PairKinematics {
    #[inline(always)]
    fn of(p: &Particles, i: usize, j: usize) -> Self {
        let d = p.pos[j] - p.pos[i];
        let dist = d.norm();
        let n = d / dist;
        let t = Vector2::new(-n.y, n.x);
        let overlap = p.radius[i] + p.radius[j] - dist;
        // Contact point in the middle of the overlap: arms r − δ/2, so the
        // two torques balance the couple of the shear force exactly
        // (angular momentum is conserved).
        let (ai, aj) = (p.radius[i] - 0.5 * overlap, p.radius[j] - 0.5 * overlap);
        let vt = (p.vel[j] - p.vel[i]).dot(&t) - p.omega[j] * aj - p.omega[i] * ai;
        PairKinematics {
            n,
            t,
            dist,
            overlap,
            vt,
        }
    }
}

/// The fused pair pass: of the Verlet candidates, the touching pairs that
/// the contact law owns (not members of one clump, not bonded, not two
/// surface-tensed disks), with the shear force carried from the last step
/// and the new forces. Candidates are sorted, so each chunk finds its place
/// in the (sorted) history and bond lists by bisection and then walks them
/// forward; the output is in candidate order for any thread count.
fn pair_contacts(scene: &Scene, ws: &mut Workspace, dt: f64) {
    let p = &scene.particles;
    let nk = scene.kinds.len();
    let cands = &ws.neighbours.pairs;
    let chunks = cands.len().div_ceil(PAIR_CHUNK);
    if ws.pair_out.len() < chunks {
        ws.pair_out.resize_with(chunks, Vec::new);
        ws.pair_span.resize(chunks, Span::EMPTY);
    }
    let (old, bonds, contact) = (&scene.contacts.pairs, &scene.bonds, &ws.contact);
    let has_clumps = !scene.clumps.is_empty();
    let key_of = |(i, j): (u32, u32)| ((i as u64) << 32) | j as u64;
    cands
        .par_chunks(PAIR_CHUNK)
        .zip(ws.pair_out[..chunks].par_iter_mut())
        .zip(ws.pair_span[..chunks].par_iter_mut())
        .for_each(|((cs, out), span)| {
            out.clear();
            *span = Span::EMPTY;
            let first = key_of(cs[0]);
            let mut k_old = old.partition_point(|c| c.key() < first);
            let mut k_bond = bonds.partition_point(|b| b.key() < first);
            for &(i, j) in cs {
                let (iu, ju) = (i as usize, j as usize);
                let d = p.pos[ju] - p.pos[iu];
                let rs = p.radius[iu] + p.radius[ju];
                if d.norm_squared() >= rs * rs {
                    continue;
                }
                if has_clumps && p.clump[iu].is_some() && p.clump[iu] == p.clump[ju] {
                    continue;
                }
                let key = key_of((i, j));
                if !bonds.is_empty() {
                    while k_bond < bonds.len() && bonds[k_bond].key() < key {
                        k_bond += 1;
                    }
                    if k_bond < bonds.len() && bonds[k_bond].key() == key {
                        continue;
                    }
                }
                // Pairs whose law is another pass's (Mie 7-6) or none
                // are not this pass's.
                let Some(law) = &contact[p.kind[iu].index() * nk + p.kind[ju].index()] else {
                    continue;
                };
                let fs_old = carried_shear(old, &mut k_old, key, |c| (c.key(), c.fs));
                let PairKinematics {
                    n, t, overlap, vt, ..
                } = PairKinematics::of(p, iu, ju);
                let (fn_, fsh) = law.contact_forces(overlap, vt, dt, fs_old);
                *span = span.with(i).with(j);
                out.push(PairOut {
                    contact: PairContact { i, j, fs: fsh, fn_ },
                    force: -fn_ * n + fsh * t,
                    torque_i: (p.radius[iu] - 0.5 * overlap) * fsh,
                    torque_j: (p.radius[ju] - 0.5 * overlap) * fsh,
                    overlap_ratio: overlap / p.radius[iu].min(p.radius[ju]),
                });
            }
        });
}

/// Half-open range of particle indices; empty when `lo >= hi`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Span {
    lo: u32,
    hi: u32,
}

impl Span {
    pub(super) const EMPTY: Span = Span {
        lo: u32::MAX,
        hi: 0,
    };

    fn with(self, i: u32) -> Span {
        Span {
            lo: self.lo.min(i),
            hi: self.hi.max(i + 1),
        }
    }
}

/// Particles per task of the parallel pair gather, at least, so that small
/// scenes keep the single pass (not tuned; `make bench` measures the
/// parallel gather against the serial one at 10 000 and 40 000 disks).
const GATHER_RANGE: usize = 4096;

/// Add the touching pairs' forces and torques onto the particles, each
/// particle receiving its contributions in contact order — exactly the
/// additions of a serial loop over the contacts, so the sums are
/// bit-identical for any number of tasks. Each task owns a contiguous range
/// of particles and walks only the chunks whose span meets it (few, when
/// particles are spatially ordered: a chunk of sorted pairs then touches a
/// narrow band of indices), adding to its own particles alone.
fn scatter_pair_forces(
    outs: &[Vec<PairOut>],
    spans: &[Span],
    force: &mut [Vector2<f64>],
    torque: &mut [f64],
    serial: bool,
) {
    let n = force.len();
    let tasks = if serial {
        1
    } else {
        rayon::current_num_threads().min(n / GATHER_RANGE).max(1)
    };
    let len = n.div_ceil(tasks).max(1);
    force
        .par_chunks_mut(len)
        .zip(torque.par_chunks_mut(len))
        .enumerate()
        .for_each(|(t, (f, tq))| {
            let a = (t * len) as u32;
            let b = a + f.len() as u32;
            for (out, s) in outs.iter().zip(spans) {
                if s.hi <= a || s.lo >= b {
                    continue;
                }
                if s.lo >= a && s.hi <= b {
                    // The whole chunk is this task's: no per-contact test.
                    for o in out {
                        let (i, j) = ((o.contact.i - a) as usize, (o.contact.j - a) as usize);
                        f[i] += o.force;
                        f[j] -= o.force;
                        tq[i] += o.torque_i;
                        tq[j] += o.torque_j;
                    }
                    continue;
                }
                for o in out {
                    let (i, j) = (o.contact.i, o.contact.j);
                    if (a..b).contains(&i) {
                        let k = (i - a) as usize;
                        f[k] += o.force;
                        tq[k] += o.torque_i;
                    }
                    if (a..b).contains(&j) {
                        let k = (j - a) as usize;
                        f[k] -= o.force;
                        tq[k] += o.torque_j;
                    }
                }
            }
        });
}

/// Phase 2b: bond law for every intact bond; broken ones are removed after
/// the step and reported.
pub(super) fn bond_forces_pass(
    scene: &mut Scene,
    ws: &mut Workspace,
    dt: f64,
    stats: &mut StepStats,
) {
    let p = &scene.particles;
    ws.bond_force.clear();
    ws.broken.clear();
    for (k, b) in scene.bonds.iter_mut().enumerate() {
        let (i, j) = (b.i as usize, b.j as usize);
        let PairKinematics { n, t, dist, vt, .. } = PairKinematics::of(p, i, j);
        match bond_forces(b, dist, vt, dt) {
            Ok((fn_, fs)) => {
                b.fn_ = fn_;
                b.fs = fs;
                ws.bond_force.push(-fn_ * n + fs * t);
            }
            Err(mode) => {
                ws.broken.push(k);
                ws.bond_force.push(Vector2::zeros());
                stats.bond_breaks.push((p.id[i], p.id[j], mode));
            }
        }
    }
}

/// Phase 3: sum forces in contact order, wall contacts included; returns
/// the summed contact stiffness on each wall (for the servo gain).
pub(super) fn gather(
    scene: &mut Scene,
    ws: &mut Workspace,
    dt: f64,
    stats: &mut StepStats,
) -> Result<[f64; MAX_WALLS], Instability> {
    let p = &scene.particles;
    let kinds = &scene.kinds;
    let n = p.len();
    ws.force.clear();
    ws.force.resize(n, Vector2::zeros());
    ws.torque.clear();
    ws.torque.resize(n, 0.0);
    let (mut fn_sum, mut worst_ratio, mut worst) = (0.0, 0.0_f64, None);
    let chunks = ws.neighbours.pairs.len().div_ceil(PAIR_CHUNK);
    let outs = &ws.pair_out[..chunks];
    let (pairs, force, torque) = (&mut ws.pairs, &mut ws.force, &mut ws.torque);
    let serial = ws.serial_gather;
    // The forces in parallel over particle ranges; beside them, in contact
    // order, the new contact list and the sums that do not touch particles.
    rayon::join(
        || scatter_pair_forces(outs, &ws.pair_span[..chunks], force, torque, serial),
        || {
            pairs.clear();
            for o in outs.iter().flatten() {
                let c = o.contact;
                fn_sum += c.fn_;
                if o.overlap_ratio > worst_ratio {
                    worst_ratio = o.overlap_ratio;
                    worst = Some((c.i as usize, Ok(c.j as usize)));
                }
                pairs.push(c);
            }
        },
    );
    for (b, f) in scene.bonds.iter().zip(&ws.bond_force) {
        let (i, j) = (b.i as usize, b.j as usize);
        ws.force[i] += f;
        ws.force[j] -= f;
        let overlap = p.radius[i] + p.radius[j] - (p.pos[j] - p.pos[i]).norm();
        ws.torque[i] += (p.radius[i] - 0.5 * overlap) * b.fs;
        ws.torque[j] += (p.radius[j] - 0.5 * overlap) * b.fs;
    }
    let mut wall_k = [0.0; MAX_WALLS];
    for c in ws.walls.iter_mut() {
        let i = c.i as usize;
        let wall = &scene.walls.walls[c.w as usize];
        let e = axis_unit(wall);
        let overlap = p.radius[i] - (along(wall, &p.pos[i]) - wall.position) * wall.inward();
        let n = -wall.inward() * e; // disk → wall
        let t = Vector2::new(-n.y, n.x);
        let arm = p.radius[i] - 0.5 * overlap;
        let tangent = Vector2::new(e.y, e.x);
        let wall_vel = wall.velocity * e + wall.tangential_velocity * tangent;
        let vt = (wall_vel - p.vel[i]).dot(&t) - p.omega[i] * arm;
        let law = LinearContact::with_wall(&kinds[p.kind[i].index()].material, wall);
        let (fn_, fsh) = law.forces(overlap, vt, dt, c.fs);
        c.fs = fsh;
        c.fn_ = fn_;
        ws.force[i] += -fn_ * n + fsh * t;
        ws.torque[i] += arm * fsh;
        let w = c.w as usize;
        if w < MAX_WALLS {
            stats.wall_force[w] += fn_;
            stats.wall_shear[w] += fsh;
            wall_k[w] += law.kn;
        }
        fn_sum += fn_;
        let ratio = overlap / p.radius[i];
        if ratio > worst_ratio {
            worst_ratio = ratio;
            worst = Some((i, Err(w)));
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
    stats.max_overlap_ratio = worst_ratio;
    for (w, s) in stats
        .wall_stress
        .iter_mut()
        .enumerate()
        .take(scene.walls.walls.len())
    {
        *s = stats.wall_force[w] / scene.walls.length(w);
    }
    if worst_ratio > scene.settings.max_overlap_ratio {
        let (i, other) = worst.expect("a contact set the ratio");
        // The other side: a particle (named by id) or a wall (by name).
        let with_wall = match other {
            Ok(_) => String::new(),
            Err(w) => format!(" with wall `{}`", scene.walls.walls[w].name),
        };
        return Err(Instability {
            step: scene.step,
            particle: p.id[i],
            other: other.ok().map(|j| p.id[j]),
            reason: format!(
                "overlap of {:.3} × radius{with_wall} exceeds the bound {} (max_overlap_ratio)",
                worst_ratio, scene.settings.max_overlap_ratio
            ),
        });
    }
    Ok(wall_k)
}
