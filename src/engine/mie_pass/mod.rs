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
//! evaluated once. Rows run in parallel and write nothing shared but the
//! reaction of each pair (the force on the higher member), into a slot of
//! its own in a buffer laid out by receiver; a second pass adds up each
//! disk's reactions in that fixed order. Every disk's sum therefore has an
//! order fixed by the list alone (its row, then its incoming reactions by
//! partner index), the force j gets from i is exactly the negation of the
//! one i gets from j (momentum is conserved bit for bit), and the result is
//! the same for any thread count.
//!
//! [`inv_sqrt`]: super::mie_7_6::inv_sqrt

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
    /// (particle `ref_members[m]`) is `neighbours[row_start[m]..row_start[m+1]]`,
    /// the members j > m in increasing order, padded to whole blocks of
    /// [`LANES`] with the padding disk.
    row_start: Vec<u32>,
    neighbours: Vec<u32>,
    /// For each entry of `neighbours`, the slot of `reactions` its pair's
    /// force on j goes to; every entry has a slot of its own (padding
    /// entries too, past the real ones), so parallel rows never write the
    /// same slot.
    slot: Vec<u32>,
    /// Incoming reactions of member `m`: slots `in_start[m]..in_start[m+1]`,
    /// by increasing partner index.
    in_start: Vec<u32>,
    reactions: Vec<[f64; 2]>,
    /// Attractive part of each reaction (when `record`).
    reactions_attraction: Vec<[f64; 2]>,
    ref_pos: Vec<Vector2<f64>>,
    ref_radius: Vec<f64>,
    ref_members: Vec<u32>,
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
    /// Per member: the sums of its row, then with its incoming reactions.
    row_out: Vec<RowSums>,
    /// Record per-particle attractive force and potential energy (costs a
    /// little; off unless an experiment reads them).
    pub record: bool,
    /// Sum of forces from separated pairs on each particle, N/m (when `record`).
    pub attraction: Vec<Vector2<f64>>,
    /// Total Mie + overlap-spring potential energy, J/m (when `record`).
    pub potential_energy: f64,
    pub rebuilds: u64,
    /// Use the portable (SSE2) row kernel even where AVX2 / AVX-512 are
    /// available; for tests that the paths agree bit for bit.
    pub portable_kernel: bool,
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
    fn refresh(&mut self, scene: &Scene, st: &SurfaceTension) {
        let p = &scene.particles;
        let members: Vec<u32> = (0..p.len() as u32)
            .filter(|&i| p.kind[i as usize] == st.kind)
            .collect();
        let pos: Vec<Vector2<f64>> = members.iter().map(|&i| p.pos[i as usize]).collect();
        let rad: Vec<f64> = members.iter().map(|&i| p.radius[i as usize]).collect();
        // Fixed disks moving together (velocity bits equal) exert nothing on
        // each other that matters.
        let fixed: Vec<Option<[u64; 3]>> = members
            .iter()
            .map(|&i| {
                let i = i as usize;
                p.fixed[i].then(|| {
                    [
                        p.vel[i].x.to_bits(),
                        p.vel[i].y.to_bits(),
                        p.omega[i].to_bits(),
                    ]
                })
            })
            .collect();
        let fresh = members == self.ref_members
            && rad == self.ref_radius
            && fixed == self.ref_fixed
            && (st.cutoff.is_none() || {
                let limit = 0.25 * self.skin * self.skin;
                !pos.iter()
                    .zip(&self.ref_pos)
                    .any(|(a, b)| (a - b).norm_squared() > limit)
            });
        if fresh {
            return;
        }
        let r_min = rad.iter().cloned().fold(f64::INFINITY, f64::min);
        let r_max = rad.iter().cloned().fold(0.0_f64, f64::max);
        // A skin of one radius: the list lasts about twice as many steps
        // as with half a radius in an agitated liquid, for ~8 % more pairs
        // (6σ: 9.3e5 against 7.1e5 particle-steps/s, one run).
        self.skin = r_min;
        let mut local = Vec::new();
        match st.cutoff {
            Some(c) => {
                self.grid.build(&pos, 2.0 * c * r_max + self.skin);
                self.grid.pairs_within(&pos, &rad, c, self.skin, &mut local);
            }
            None => {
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
                let (fa, fb) = (&fixed[a as usize], &fixed[b as usize]);
                fa.is_none() || fa != fb
            })
            .collect();
        // Half rows (the list is sorted, so each row is in increasing j),
        // padded to whole blocks of LANES with the padding disk; then each
        // pair's reaction slot, in receiver order (for one receiver j the
        // pairs come in increasing i, which fixes its summation order).
        let n = members.len();
        let mut degree = vec![0u32; n + 1];
        let mut incoming = vec![0u32; n + 1];
        for &(a, b) in &local {
            degree[a as usize + 1] += 1;
            incoming[b as usize + 1] += 1;
        }
        for m in 0..n {
            degree[m + 1] = degree[m] + degree[m + 1].next_multiple_of(LANES as u32);
            incoming[m + 1] += incoming[m];
        }
        let padded = degree[n] as usize;
        let pad = n as u32;
        self.neighbours.clear();
        self.neighbours.resize(padded, pad);
        // Padding entries get the slots past the real pairs, one each.
        self.slot.clear();
        self.slot.resize(padded, u32::MAX);
        let mut fill = degree.clone();
        let mut in_fill = incoming.clone();
        for &(a, b) in &local {
            let k = fill[a as usize] as usize;
            self.neighbours[k] = b;
            self.slot[k] = in_fill[b as usize];
            fill[a as usize] += 1;
            in_fill[b as usize] += 1;
        }
        let mut spare = local.len() as u32;
        for s in self.slot.iter_mut().filter(|s| **s == u32::MAX) {
            *s = spare;
            spare += 1;
        }
        debug_assert_eq!(spare as usize, padded);
        self.reactions.resize(padded, [0.0; 2]);
        self.reactions_attraction.resize(padded, [0.0; 2]);
        self.in_start = incoming;
        self.row_start = degree;
        self.pairs = local.len();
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
}

/// Where the padding disk sits (1 m away): its lanes are masked to an exact
/// zero; the distance only keeps their arithmetic finite and normal.
const FAR: f64 = 1.0;

/// Where the rows write their reactions: the force buffer and its
/// attractive part, indexed by slot.
#[derive(Clone, Copy)]
struct Reactions {
    force: *mut [f64; 2],
    attraction: *mut [f64; 2],
    len: usize,
}

// SAFETY: rows write only through the slots of their own entries, and
// every entry of the list has a slot of its own (built in `refresh`), so no
// two rows ever touch the same element; nothing reads the buffer until all
// rows are done.
unsafe impl Send for Reactions {}
unsafe impl Sync for Reactions {}

/// Sum the Mie forces on member `m` over its half row (member indices j > m,
/// padded to whole blocks with the padding disk) and write each pair's
/// reaction, the force on j, into the entry's slot. Each lane of a block
/// keeps its own running sums, added up at the end of the row in lane
/// order: the order of every addition is fixed by the row alone, and the
/// lanes vectorise (the coordinates are columns, so a block's loads are
/// plain gathers).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn row_sums(
    c: Columns,
    m: usize,
    row: &[u32],
    slots: &[u32],
    out: Reactions,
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
    for (block, slot) in row.chunks_exact(LANES).zip(slots.chunks_exact(LANES)) {
        let (mut dx, mut dy) = ([0.0; LANES], [0.0; LANES]);
        let (mut sigma, mut r2) = ([0.0; LANES], [0.0; LANES]);
        let mut live = [false; LANES];
        for l in 0..LANES {
            let j = (block[l] as usize).min(last);
            live[l] = j != last;
            dx[l] = c.x[j] - xi;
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
            let k = (slot[l] as usize).min(out.len - 1);
            // SAFETY: k < len (clamped) and the slot is this entry's alone.
            unsafe { *out.force.add(k) = [cx[l], cy[l]] };
        }
        if record {
            for l in 0..LANES {
                let reach = cutoff * sigma[l];
                let k = (slot[l] as usize).min(out.len - 1);
                let mut a = [0.0; 2];
                if live[l] && r2[l] < reach * reach {
                    if r2[l] >= sigma[l] * sigma[l] {
                        a = [cx[l], cy[l]];
                        ax[l] -= cx[l];
                        ay[l] -= cy[l];
                        en[l] += mie_potential_from_inv_r(gamma, sigma[l], inv_sqrt(r2[l]));
                    } else {
                        en[l] += pair_potential(gamma, sigma[l], r2[l].sqrt());
                    }
                }
                // SAFETY: as above.
                unsafe { *out.attraction.add(k) = a };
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
type RowKernel = fn(Columns, usize, &[u32], &[u32], Reactions, f64, f64, bool) -> RowSums;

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
fn row_kernel(portable: bool, record: bool) -> RowKernel {
    #[cfg(target_arch = "x86_64")]
    {
        if !portable && std::is_x86_feature_detected!("avx2") {
            if record {
                return |c, m, row, sl, o, g, cut, _| {
                    // SAFETY: the CPU was just checked to have AVX2.
                    unsafe { avx2::row_sums_recording(c, m, row, sl, o, g, cut) }
                };
            }
            return |c, m, row, sl, o, g, cut, _| {
                // SAFETY: the CPU was just checked to have AVX2.
                unsafe { avx2::row_sums(c, m, row, sl, o, g, cut) }
            };
        }
    }
    row_sums
}

#[cfg(target_arch = "x86_64")]
mod avx2;

/// `f(m, sums of member m)` for every member, in parallel tasks of
/// [`ROWS`] members.
fn for_each_row(rows: &mut [RowSums], f: impl Fn(usize, &mut RowSums) + Sync) {
    rows.par_chunks_mut(ROWS).enumerate().for_each(|(c, sums)| {
        for (k, o) in sums.iter_mut().enumerate() {
            f(c * ROWS + k, o);
        }
    });
}

/// Sum of 2-vectors in [`LANES`] running sums (element k into lane k mod
/// LANES), added up in lane order: a fixed order that does not wait on one
/// long chain of additions.
#[inline]
fn lane_sum(v: &[[f64; 2]]) -> Vector2<f64> {
    let mut acc = [[0.0; 2]; LANES];
    let mut blocks = v.chunks_exact(LANES);
    for b in &mut blocks {
        for l in 0..LANES {
            acc[l][0] += b[l][0];
            acc[l][1] += b[l][1];
        }
    }
    for (l, r) in blocks.remainder().iter().enumerate() {
        acc[l][0] += r[0];
        acc[l][1] += r[1];
    }
    acc.iter()
        .fold(Vector2::zeros(), |s, a| s + Vector2::new(a[0], a[1]))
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
    let members = &ws.ref_members;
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
    let cols = Columns {
        x: &ws.xs,
        y: &ws.ys,
        r: &ws.rs,
    };
    let (starts, nbrs, slots) = (&ws.row_start, &ws.neighbours, &ws.slot);
    let kernel = row_kernel(ws.portable_kernel, record);
    let out = Reactions {
        force: ws.reactions.as_mut_ptr(),
        attraction: ws.reactions_attraction.as_mut_ptr(),
        len: ws.reactions.len().min(ws.reactions_attraction.len()),
    };
    for_each_row(&mut ws.row_out, |m, o| {
        let span = starts[m] as usize..starts[m + 1] as usize;
        *o = kernel(
            cols,
            m,
            &nbrs[span.clone()],
            &slots[span],
            out,
            gamma,
            cutoff,
            record,
        );
    });
    // Each disk adds its incoming reactions after its row, in partner order.
    let (in_start, reactions, attraction) = (&ws.in_start, &ws.reactions, &ws.reactions_attraction);
    for_each_row(&mut ws.row_out, |m, o| {
        let span = in_start[m] as usize..in_start[m + 1] as usize;
        o.force += lane_sum(&reactions[span.clone()]);
        if record {
            o.attraction += lane_sum(&attraction[span]);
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
