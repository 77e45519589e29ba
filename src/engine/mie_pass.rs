//! Pass: Mie 7-6 surface tension between the disks of one kind (hydrate).
//!
//! Runs only when the scene has `surface` set and at least two disks of that
//! kind; the granular contact search never sees these pairs (it skips pairs
//! of two surface-tensed disks), so a long Mie cutoff costs the sediment
//! nothing.
//!
//! Pairs come from a Verlet list over the member disks only, with reach
//! cutoff·σ + skin (or every pair when there is no cutoff), rebuilt when a
//! member has moved more than skin/2 or radii changed (without a cutoff the
//! list holds every pair and never needs a rebuild for motion). Pairs of two
//! static disks (fixed and not driven) are left out: their force moves
//! nothing, and so are pairs within one rigid block (two fixed disks driven
//! at the same velocity).
//!
//! The list is *full* (each pair appears in the rows of both its disks, in
//! compressed-row form), and each disk sums the forces of its own row. That
//! evaluates every pair twice but writes nothing shared: rows run in
//! parallel with no pair buffer and no scatter, each disk's sum has a fixed
//! order (its row), and the force j gets from i is exactly the negation of
//! the one i gets from j (d_ji = −d_ij in floating point), so momentum is
//! still conserved bit for bit and the result is the same for any thread
//! count.

use super::mie_7_6::{mie_force_over_r, pair_force, pair_potential};
use super::neighbours::CellGrid;
use crate::model::{Scene, SurfaceTension};
use nalgebra::Vector2;
use rayon::prelude::*;

/// Scratch of the Mie pass (never checkpointed).
#[derive(Default, Debug, Clone)]
pub struct MieWorkspace {
    /// Full neighbour list in compressed-row form: the row of member `m`
    /// (particle `ref_members[m]`) is `neighbours[row_start[m]..row_start[m+1]]`
    /// (member indices).
    row_start: Vec<u32>,
    neighbours: Vec<u32>,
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
    /// Per member: summed force, summed attractive force, half the pair
    /// energy of its row.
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
        self.skin = 0.5 * r_min;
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
        // Compressed rows, both directions; the fill order follows the
        // sorted half list, so it is the same on every run. Each row is
        // padded to whole blocks of LANES with the padding disk.
        let mut degree = vec![0u32; members.len() + 1];
        for &(a, b) in &local {
            degree[a as usize + 1] += 1;
            degree[b as usize + 1] += 1;
        }
        for m in 0..members.len() {
            degree[m + 1] = degree[m] + degree[m + 1].next_multiple_of(LANES as u32);
        }
        let mut fill = degree.clone();
        let pad = members.len() as u32;
        self.neighbours.clear();
        self.neighbours.resize(degree[members.len()] as usize, pad);
        for &(a, b) in &local {
            self.neighbours[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            self.neighbours[fill[b as usize] as usize] = a;
            fill[b as usize] += 1;
        }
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

/// Sum the Mie forces on member `m` over its row (member indices, padded to
/// whole blocks with the padding disk). Each lane of a block keeps its own
/// running sums, added up at the end of the row in lane order: the order of
/// every addition is fixed by the row alone, and the lanes vectorise (the
/// coordinates are columns, so a block's loads are plain gathers).
#[inline(always)]
fn row_sums(c: Columns, m: usize, row: &[u32], gamma: f64, cutoff: f64, record: bool) -> RowSums {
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
            dy[l] = c.y[j] - yi;
            sigma[l] = ri + c.r[j];
            r2[l] = dx[l] * dx[l] + dy[l] * dy[l];
        }
        let mut f_over_r = [0.0; LANES];
        let mut overlapping = false;
        for l in 0..LANES {
            let reach = cutoff * sigma[l];
            let f = mie_force_over_r(gamma42, sigma[l], r2[l]);
            // `&`, not `&&`: no branch, so the lanes stay one vector.
            f_over_r[l] = if live[l] & (r2[l] < reach * reach) {
                f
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
        for l in 0..LANES {
            fx[l] -= f_over_r[l] * dx[l];
            fy[l] -= f_over_r[l] * dy[l];
        }
        if record {
            for l in 0..LANES {
                let reach = cutoff * sigma[l];
                if !live[l] || r2[l] >= reach * reach {
                    continue;
                }
                if r2[l] >= sigma[l] * sigma[l] {
                    ax[l] -= f_over_r[l] * dx[l];
                    ay[l] -= f_over_r[l] * dy[l];
                }
                en[l] += 0.5 * pair_potential(gamma, sigma[l], r2[l].sqrt());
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
type RowKernel = fn(Columns, usize, &[u32], f64, f64, bool) -> RowSums;

/// The row kernel compiled for the widest vector unit this CPU has (the
/// portable x86-64 baseline only has two-lane SSE2). Every path performs the
/// same IEEE operations in the same order — Rust never fuses a multiply and
/// an add on its own, and square root and division are correctly rounded at
/// any width — so the forces are bit-identical on every path and machine;
/// only the speed differs (`tests/thread_count_determinism.rs` compares
/// them through [`MieWorkspace::portable_kernel`]).
fn row_kernel(portable: bool) -> RowKernel {
    #[cfg(target_arch = "x86_64")]
    {
        if !portable {
            if std::is_x86_feature_detected!("avx512f") {
                return |x, m, row, g, c, rec| {
                    // SAFETY: the CPU was just checked to have AVX-512F.
                    unsafe { wide::row_sums_avx512(x, m, row, g, c, rec) }
                };
            }
            if std::is_x86_feature_detected!("avx2") {
                return |x, m, row, g, c, rec| {
                    // SAFETY: the CPU was just checked to have AVX2.
                    unsafe { wide::row_sums_avx2(x, m, row, g, c, rec) }
                };
            }
        }
    }
    row_sums
}

/// [`row_sums`] compiled with wider vector instruction sets.
#[cfg(target_arch = "x86_64")]
mod wide {
    use super::{row_sums, Columns, RowSums};

    #[target_feature(enable = "avx2")]
    pub(super) fn row_sums_avx2(
        c: Columns,
        m: usize,
        row: &[u32],
        gamma: f64,
        cutoff: f64,
        record: bool,
    ) -> RowSums {
        row_sums(c, m, row, gamma, cutoff, record)
    }

    #[target_feature(enable = "avx512f")]
    pub(super) fn row_sums_avx512(
        c: Columns,
        m: usize,
        row: &[u32],
        gamma: f64,
        cutoff: f64,
        record: bool,
    ) -> RowSums {
        row_sums(c, m, row, gamma, cutoff, record)
    }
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
    let (starts, nbrs) = (&ws.row_start, &ws.neighbours);
    let kernel = row_kernel(ws.portable_kernel);
    ws.row_out
        .par_chunks_mut(ROWS)
        .enumerate()
        .for_each(|(c, out)| {
            for (k, o) in out.iter_mut().enumerate() {
                let m = c * ROWS + k;
                let row = &nbrs[starts[m] as usize..starts[m + 1] as usize];
                *o = kernel(cols, m, row, gamma, cutoff, record);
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
