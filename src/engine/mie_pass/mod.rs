//! Pass: Mie 7-6 surface tension between the disks of one kind (hydrate).
//!
//! Runs only when the scene has `surface` set and at least two disks of that
//! kind; the granular contact search never sees these pairs (it skips pairs
//! of two surface-tensed disks), so a long Mie cutoff costs the sediment
//! nothing.
//!
//! Pairs come from a Verlet list over the member disks only, with reach
//! cutoff·σ + skin (or every pair when there is no cutoff), rebuilt when a
//! member has moved more than skin/2 (skin = one smallest radius) or radii changed (without a cutoff the
//! list holds every pair and never needs a rebuild for motion). Pairs of two
//! static disks (fixed and not driven) are left out: their force moves
//! nothing, and so are pairs within one rigid block (two fixed disks driven
//! at the same velocity).
//!
//! The list is a *half* list (each pair once, in the row of its lower
//! member, in compressed-row form), so each pair's square root and division
//! — here a division-free reciprocal square root, [`inv_sqrt`] — is
//! evaluated once. At each rebuild the members are ordered by grid cell, so
//! a disk's partners lie within a short window of member indices. Rows run
//! in parallel tasks of [`ROWS`] rows; each task adds the reactions of its
//! pairs (the forces on the higher members) into a small buffer of its own
//! that covers the window its rows reach (it stays in the first-level
//! cache), in row order; a second pass gives each disk its row's sum plus
//! the buffers of the tasks that reach it, in task order. Every disk's sum
//! therefore has an order fixed by the list alone, the force j gets from i
//! is exactly the negation of the one i gets from j (momentum is conserved
//! bit for bit), and the result is the same for any thread count.
//!
//! [`inv_sqrt`]: super::mie_7_6::inv_sqrt

use super::laws::{Law, Reach};
use super::mie_7_6::{
    inv_sqrt, mie_force_over_r, mie_potential_from_inv_r, pair_force, pair_potential,
};
use super::neighbours::CellGrid;
use crate::model::{Scene, SurfaceTension};
use nalgebra::Vector2;
use rayon::prelude::*;

/// Scratch of the Mie pass (never checkpointed).
#[derive(Default, Debug, Clone)]
pub struct MieWorkspace {
    /// Half neighbour list in compressed-row form: the row of member `m`
    /// (particle `members[m]`) is `neighbours[row_start[m]..row_start[m+1]]`,
    /// the members j > m in increasing order, padded to whole blocks of
    /// [`LANES`] with the padding disk.
    row_start: Vec<u32>,
    neighbours: Vec<u32>,
    /// Particles of the kind in the kernel's order (by grid cell).
    members: Vec<u32>,
    /// Reaction buffer of task c: `acc[acc_start[c]..acc_start[c+1]]`,
    /// entry k for member `c·ROWS + k`, one spare entry last (where the
    /// padding disk's zeros go).
    acc_start: Vec<usize>,
    acc: Vec<[f64; 2]>,
    /// Attractive part of the reactions, same layout (when `record`).
    acc_attraction: Vec<[f64; 2]>,
    /// First task whose buffer covers member m.
    first_task: Vec<u32>,
    /// What the list was built from, in particle index order (for the
    /// rebuild test).
    ref_members: Vec<u32>,
    ref_pos: Vec<Vector2<f64>>,
    ref_radius: Vec<f64>,
    /// Drive (velocity bits) of each fixed member at the last build.
    ref_fixed: Vec<Option<[u64; 3]>>,
    skin: f64,
    grid: CellGrid,
    /// Real pairs in the list (rows are padded, see [`LANES`]).
    pairs: usize,
    /// x, y and r of each member this step, plus the far-away padding disk
    /// at index `members.len()`.
    xs: Vec<f64>,
    ys: Vec<f64>,
    rs: Vec<f64>,
    /// Per member: the sums of its row, then with its reactions.
    row_out: Vec<RowSums>,
    /// Record per-particle attractive force and potential energy (costs a
    /// little; off unless an experiment reads them).
    pub record: bool,
    /// Sum of forces from separated pairs on each particle, N/m (when `record`).
    pub attraction: Vec<Vector2<f64>>,
    /// Total Mie + overlap-spring potential energy, J/m (when `record`).
    pub potential_energy: f64,
    pub rebuilds: u64,
    /// Use the portable (SSE2) row kernel even where AVX2 is available;
    /// for tests that the paths agree bit for bit.
    pub portable_kernel: bool,
}

/// The drive (velocity bits) of a fixed particle, `None` for a free one:
/// fixed disks moving together exert nothing on each other that matters.
fn drive(p: &crate::model::Particles, i: usize) -> Option<[u64; 3]> {
    p.fixed[i].then(|| {
        [
            p.vel[i].x.to_bits(),
            p.vel[i].y.to_bits(),
            p.omega[i].to_bits(),
        ]
    })
}

/// What one disk's row adds up to.
#[derive(Clone, Copy, Debug, Default)]
struct RowSums {
    force: Vector2<f64>,
    attraction: Vector2<f64>,
    /// Energy of the pairs of the row (each pair is in one row only).
    energy: f64,
}

impl MieWorkspace {
    /// Whether the list built last still holds every pair within reach:
    /// the same members, radii and drives, and no member moved more than
    /// half the skin (checked without allocating: this runs every step).
    fn is_fresh(&self, scene: &Scene, st: &SurfaceTension) -> bool {
        let p = &scene.particles;
        let limit = 0.25 * self.skin * self.skin;
        let mut k = 0;
        for i in 0..p.len() {
            if p.kind[i] != st.kind {
                continue;
            }
            if k >= self.ref_members.len()
                || self.ref_members[k] as usize != i
                || p.radius[i] != self.ref_radius[k]
                || drive(p, i) != self.ref_fixed[k]
                || (st.cutoff.is_some() && (p.pos[i] - self.ref_pos[k]).norm_squared() > limit)
            {
                return false;
            }
            k += 1;
        }
        k == self.ref_members.len()
    }

    fn refresh(&mut self, scene: &Scene, st: &SurfaceTension) {
        if self.rebuilds > 0 && self.is_fresh(scene, st) {
            return;
        }
        let p = &scene.particles;
        let members: Vec<u32> = (0..p.len() as u32)
            .filter(|&i| p.kind[i as usize] == st.kind)
            .collect();
        let pos: Vec<Vector2<f64>> = members.iter().map(|&i| p.pos[i as usize]).collect();
        let rad: Vec<f64> = members.iter().map(|&i| p.radius[i as usize]).collect();
        let fixed: Vec<Option<[u64; 3]>> = members.iter().map(|&i| drive(p, i as usize)).collect();
        let r_min = rad.iter().cloned().fold(f64::INFINITY, f64::min);
        let r_max = rad.iter().cloned().fold(0.0_f64, f64::max);
        // A skin of one radius: the list lasts about twice as many steps
        // as with half a radius in an agitated liquid, for ~8 % more pairs
        // (6σ: 9.3e5 against 7.1e5 particle-steps/s, one run).
        self.skin = r_min;
        // Members in cell order, so that partners are near in index.
        // The list reaches as far as the law does (`Law::reach`).
        let reach = st.mie().reach();
        let order: Vec<u32> = match reach {
            Reach::Sigma(c) => {
                let cell = 2.0 * c * r_max + self.skin;
                match scene.periodic_x() {
                    Some(per) => self.grid.build_periodic(&pos, cell, per),
                    None => self.grid.build(&pos, cell),
                }
                self.grid.cell_order().to_vec()
            }
            Reach::Unbounded => (0..members.len() as u32).collect(),
        };
        let spos: Vec<Vector2<f64>> = order.iter().map(|&k| pos[k as usize]).collect();
        let srad: Vec<f64> = order.iter().map(|&k| rad[k as usize]).collect();
        let sfixed: Vec<Option<[u64; 3]>> = order.iter().map(|&k| fixed[k as usize]).collect();
        let mut local = Vec::new();
        match reach {
            Reach::Sigma(c) => {
                self.grid.renumber_in_cell_order();
                self.grid
                    .pairs_within(&spos, &srad, c, self.skin, &mut local);
            }
            Reach::Unbounded => {
                for a in 0..members.len() as u32 {
                    for b in a + 1..members.len() as u32 {
                        local.push((a, b));
                    }
                }
            }
        }
        let local: Vec<(u32, u32)> = local
            .into_iter()
            .filter(|&(a, b)| {
                let (fa, fb) = (&sfixed[a as usize], &sfixed[b as usize]);
                fa.is_none() || fa != fb
            })
            .collect();
        // Half rows (the list is sorted, so each row is in increasing j),
        // padded to whole blocks of LANES with the padding disk.
        let n = members.len();
        let mut degree = vec![0u32; n + 1];
        for &(a, _) in &local {
            degree[a as usize + 1] += 1;
        }
        for m in 0..n {
            degree[m + 1] = degree[m] + degree[m + 1].next_multiple_of(LANES as u32);
        }
        let pad = n as u32;
        self.neighbours.clear();
        self.neighbours.resize(degree[n] as usize, pad);
        let mut fill = degree.clone();
        // The farthest member each task's rows reach.
        let tasks = n.div_ceil(ROWS);
        let mut reach = vec![0usize; tasks];
        for &(a, b) in &local {
            self.neighbours[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            let t = a as usize / ROWS;
            reach[t] = reach[t].max(b as usize + 1 - t * ROWS);
        }
        self.acc_start.clear();
        self.acc_start.push(0);
        self.first_task.clear();
        self.first_task.resize(n, u32::MAX);
        for (t, &span) in reach.iter().enumerate() {
            let start = *self.acc_start.last().expect("starts at 0");
            self.acc_start.push(start + span + 1);
            for f in &mut self.first_task[t * ROWS..t * ROWS + span] {
                *f = (*f).min(t as u32);
            }
        }
        let total = *self.acc_start.last().expect("starts at 0");
        self.acc.resize(total, [0.0; 2]);
        self.acc_attraction.resize(total, [0.0; 2]);
        self.row_start = degree;
        self.pairs = local.len();
        self.members = order.iter().map(|&k| members[k as usize]).collect();
        self.ref_pos = pos;
        self.ref_radius = rad;
        self.ref_members = members;
        self.ref_fixed = fixed;
        self.rebuilds += 1;
    }

    /// Candidate pairs currently in the list (each counted once; for
    /// benchmarks).
    pub fn list_len(&self) -> usize {
        self.pairs
    }
}

/// Rows per parallel task.
const ROWS: usize = 256;

/// Pairs per block of the row kernel: the arithmetic of a block runs over
/// fixed-size arrays (so the compiler can vectorise it) and the block is
/// then summed in row order. Four lanes (one AVX2 register) measured
/// fastest: 8.4e5 particle-steps/s at 6σ against 6.4e5 with eight and
/// 7.5e5 with two (`bench_mie` example, one thread, same minute).
const LANES: usize = 4;

/// Member coordinates as columns (x, y, r), the padding disk last.
#[derive(Clone, Copy)]
struct Columns<'a> {
    x: &'a [f64],
    y: &'a [f64],
    r: &'a [f64],
    /// Period along x and its reciprocal (kernels with `PERIODIC` take
    /// the nearest image of each pair, as `PeriodicX::nearest`).
    period: f64,
    inv_period: f64,
}

/// Where the padding disk sits (1 m away): its lanes are masked to an exact
/// zero; the distance only keeps their arithmetic finite and normal.
const FAR: f64 = 1.0;

/// A task's reaction buffers: entry k is member `base + k`, the last entry
/// the spare that takes the padding disk's zeros.
struct Acc<'a> {
    base: usize,
    force: &'a mut [[f64; 2]],
    attraction: &'a mut [[f64; 2]],
}

impl Acc<'_> {
    /// The entry of member j (≥ base): its own, or the spare.
    #[inline(always)]
    fn entry(&self, j: u32) -> usize {
        (j as usize - self.base).min(self.force.len() - 1)
    }
}

/// Sum the Mie forces on member `m` over its half row (member indices j > m,
/// padded to whole blocks with the padding disk) and add each pair's
/// reaction, the force on j, to the task's buffer (lanes in order). Each lane of a block
/// keeps its own running sums, added up at the end of the row in lane
/// order: the order of every addition is fixed by the row alone, and the
/// lanes vectorise (the coordinates are columns, so a block's loads are
/// plain gathers).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn row_sums<const PERIODIC: bool>(
    c: Columns,
    m: usize,
    row: &[u32],
    acc: &mut Acc,
    gamma: f64,
    cutoff: f64,
    record: bool,
) -> RowSums {
    let (xi, yi, ri) = (c.x[m], c.y[m], c.r[m]);
    // Clamping an index to `last` is free in a vector and proves every
    // load in bounds, so the block needs no per-lane checks.
    let last = c.x.len().min(c.y.len()).min(c.r.len()) - 1;
    let gamma42 = 42.0 * gamma;
    let (mut fx, mut fy) = ([0.0; LANES], [0.0; LANES]);
    let (mut ax, mut ay, mut en) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for block in row.chunks_exact(LANES) {
        let (mut dx, mut dy) = ([0.0; LANES], [0.0; LANES]);
        let (mut sigma, mut r2) = ([0.0; LANES], [0.0; LANES]);
        let mut live = [false; LANES];
        for l in 0..LANES {
            let j = (block[l] as usize).min(last);
            live[l] = j != last;
            dx[l] = c.x[j] - xi;
            if PERIODIC {
                dx[l] -= c.period * (dx[l] * c.inv_period).round_ties_even();
            }
            dy[l] = c.y[j] - yi;
            sigma[l] = ri + c.r[j];
            r2[l] = dx[l] * dx[l] + dy[l] * dy[l];
        }
        let f = mie_force_over_r(gamma42, &sigma, &r2);
        let mut f_over_r = [0.0; LANES];
        let mut overlapping = false;
        for l in 0..LANES {
            let reach = cutoff * sigma[l];
            // `&`, not `&&`: no branch, so the lanes stay one vector.
            f_over_r[l] = if live[l] & (r2[l] < reach * reach) {
                f[l]
            } else {
                0.0
            };
            overlapping |= r2[l] < sigma[l] * sigma[l];
        }
        if overlapping {
            // Overlapping pairs are rare: the spring branch, scalar.
            for l in 0..LANES {
                if r2[l] < sigma[l] * sigma[l] {
                    let r = r2[l].sqrt();
                    f_over_r[l] = pair_force(gamma, sigma[l], r).0 / r;
                }
            }
        }
        let (mut cx, mut cy) = ([0.0; LANES], [0.0; LANES]);
        for l in 0..LANES {
            cx[l] = f_over_r[l] * dx[l];
            cy[l] = f_over_r[l] * dy[l];
            fx[l] -= cx[l];
            fy[l] -= cy[l];
        }
        for l in 0..LANES {
            let k = acc.entry(block[l]);
            acc.force[k][0] += cx[l];
            acc.force[k][1] += cy[l];
        }
        if record {
            for l in 0..LANES {
                let reach = cutoff * sigma[l];
                let k = acc.entry(block[l]);
                if live[l] && r2[l] < reach * reach {
                    if r2[l] >= sigma[l] * sigma[l] {
                        acc.attraction[k][0] += cx[l];
                        acc.attraction[k][1] += cy[l];
                        ax[l] -= cx[l];
                        ay[l] -= cy[l];
                        en[l] += mie_potential_from_inv_r(gamma, sigma[l], inv_sqrt(r2[l]));
                    } else {
                        en[l] += pair_potential(gamma, sigma[l], r2[l].sqrt());
                    }
                }
            }
        }
    }
    let sum = |v: &[f64; LANES]| v.iter().fold(0.0, |a, b| a + b);
    RowSums {
        force: Vector2::new(sum(&fx), sum(&fy)),
        attraction: Vector2::new(sum(&ax), sum(&ay)),
        energy: sum(&en),
    }
}

/// Signature of the row kernel.
type RowKernel = fn(Columns, usize, &[u32], &mut Acc, f64, f64, bool) -> RowSums;

/// The row kernel for the widest vector unit this CPU has: the AVX2 form
/// in [`avx2`] (written with intrinsics: the compiler's own vectorisation
/// of [`row_sums`] mixed scalar and vector code and spilled), or the
/// portable [`row_sums`]. Both perform the same IEEE operations in the same
/// order — Rust never fuses a multiply and an add on its own, and the kernel
/// uses only additions, multiplications and integer shifts (a square root
/// only in the rare overlap branch, which is scalar and shared) — so the
/// forces are bit-identical on every path and machine; only the speed
/// differs (`tests/thread_count_determinism.rs` compares them through
/// [`MieWorkspace::portable_kernel`]). Recording runs use the portable
/// kernel compiled for AVX2.
fn row_kernel(portable: bool, record: bool, periodic: bool) -> RowKernel {
    #[cfg(target_arch = "x86_64")]
    {
        if !portable && std::is_x86_feature_detected!("avx2") {
            // SAFETY (each arm): the CPU was just checked to have AVX2.
            return match (record, periodic) {
                (true, false) => |c, m, row, acc, g, cut, _| unsafe {
                    avx2::row_sums::<true, false>(c, m, row, acc, g, cut)
                },
                (false, false) => |c, m, row, acc, g, cut, _| unsafe {
                    avx2::row_sums::<false, false>(c, m, row, acc, g, cut)
                },
                (true, true) => |c, m, row, acc, g, cut, _| unsafe {
                    avx2::row_sums::<true, true>(c, m, row, acc, g, cut)
                },
                (false, true) => |c, m, row, acc, g, cut, _| unsafe {
                    avx2::row_sums::<false, true>(c, m, row, acc, g, cut)
                },
            };
        }
    }
    if periodic {
        row_sums::<true>
    } else {
        row_sums::<false>
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2;

/// `buf` cut at `bounds` (ascending, from 0 to `buf.len()`) into one
/// mutable piece per task.
fn split_at_bounds<'a>(mut buf: &'a mut [[f64; 2]], bounds: &[usize]) -> Vec<&'a mut [[f64; 2]]> {
    let mut pieces = Vec::with_capacity(bounds.len().saturating_sub(1));
    for w in bounds.windows(2) {
        let (piece, rest) = std::mem::take(&mut buf).split_at_mut(w[1] - w[0]);
        pieces.push(piece);
        buf = rest;
    }
    pieces
}

/// Add the Mie forces of `scene` to `force`.
pub fn accumulate(
    scene: &Scene,
    st: &SurfaceTension,
    ws: &mut MieWorkspace,
    force: &mut [Vector2<f64>],
) {
    ws.refresh(scene, st);
    let p = &scene.particles;
    let gamma = st.effective_gamma();
    let cutoff = st.cutoff.unwrap_or(f64::INFINITY);
    let record = ws.record;
    let members = &ws.members;
    ws.row_out.resize(members.len(), RowSums::default());
    // Columns of the members, then the padding disk (see FAR).
    let fill = |col: &mut Vec<f64>, value: &dyn Fn(usize) -> f64, pad: f64| {
        col.clear();
        col.extend(members.iter().map(|&i| value(i as usize)));
        col.push(pad);
    };
    fill(&mut ws.xs, &|i| p.pos[i].x, FAR);
    fill(&mut ws.ys, &|i| p.pos[i].y, FAR);
    fill(&mut ws.rs, &|i| p.radius[i], 0.0);
    let period = scene.periodic_x().map_or(0.0, |p| p.length);
    let cols = Columns {
        x: &ws.xs,
        y: &ws.ys,
        r: &ws.rs,
        period,
        inv_period: if period > 0.0 { 1.0 / period } else { 0.0 },
    };
    let (starts, nbrs) = (&ws.row_start, &ws.neighbours);
    let kernel = row_kernel(ws.portable_kernel, record, period > 0.0);
    // Each task its rows and its own reaction buffers.
    let bounds = &ws.acc_start;
    let mut force_bufs = split_at_bounds(&mut ws.acc, bounds);
    let mut attraction_bufs = split_at_bounds(&mut ws.acc_attraction, bounds);
    ws.row_out
        .par_chunks_mut(ROWS)
        .zip(force_bufs.par_iter_mut())
        .zip(attraction_bufs.par_iter_mut())
        .enumerate()
        .for_each(|(t, ((sums, force), attraction))| {
            force.fill([0.0; 2]);
            if record {
                attraction.fill([0.0; 2]);
            }
            let mut acc = Acc {
                base: t * ROWS,
                force,
                attraction,
            };
            for (k, o) in sums.iter_mut().enumerate() {
                let m = t * ROWS + k;
                let row = &nbrs[starts[m] as usize..starts[m + 1] as usize];
                *o = kernel(cols, m, row, &mut acc, gamma, cutoff, record);
            }
        });
    // Each disk adds the reactions the tasks reaching it hold, in task
    // order, after its own row.
    let (acc, acc_attraction, first_task) = (&ws.acc, &ws.acc_attraction, &ws.first_task);
    ws.row_out
        .par_chunks_mut(ROWS)
        .enumerate()
        .for_each(|(c, sums)| {
            for (k, o) in sums.iter_mut().enumerate() {
                let j = c * ROWS + k;
                for t in first_task[j] as usize..=c {
                    let e = bounds[t] + j - t * ROWS;
                    if e + 1 < bounds[t + 1] {
                        o.force += Vector2::new(acc[e][0], acc[e][1]);
                        if record {
                            o.attraction +=
                                Vector2::new(acc_attraction[e][0], acc_attraction[e][1]);
                        }
                    }
                }
            }
        });
    for (&i, o) in members.iter().zip(&ws.row_out) {
        force[i as usize] += o.force;
    }
    if record {
        ws.attraction.clear();
        ws.attraction.resize(p.len(), Vector2::zeros());
        let mut e = 0.0;
        for (&i, o) in members.iter().zip(&ws.row_out) {
            ws.attraction[i as usize] = o.attraction;
            e += o.energy;
        }
        ws.potential_energy = e;
    }
}
