//! Neighbour search: a cell list builds a Verlet list of pairs within
//! r_i + r_j + skin, reused until some particle's displacement plus radius
//! growth exceeds skin/2 (or the particle count or walls changed), after
//! which it is rebuilt.
//!
//! The step filters the touching pairs from the list in list order (the
//! fused contact pass of `step.rs`), so they come out sorted by (i, j) and
//! are exactly the pairs whose disks overlap — the same set whether the
//! list is fresh or old. The skin changes speed only, never results, and a
//! restarted run (fresh list) reproduces an uninterrupted one bit for bit.
//!
//! Cells are square with side ≥ the longest interaction distance (2 r_max +
//! skin for contacts), so only the 3×3 block around a cell can hold a
//! partner. Particles are bucketed by a counting sort (bucket order = index
//! order) and each looks only for partners j > i.

use nalgebra::Vector2;
use rayon::prelude::*;

const CHUNK: usize = 2048;
/// Points per list of [`CellGrid::pairs_within_by_rows`].
pub const ROWS_PER_TASK: usize = CHUNK;

/// Above this ratio of largest to smallest radius the list is built per
/// size class (`pairs_by_size_class`); below it one grid is as good.
const SIZE_CLASSES: f64 = 4.0;

/// Verlet list and its reference state (scratch: never checkpointed).
#[derive(Default, Debug, Clone)]
pub struct NeighbourList {
    /// Candidate pairs (i < j), sorted.
    pub pairs: Vec<(u32, u32)>,
    /// Candidate (wall, particle) contacts, sorted.
    pub walls: Vec<(u32, u32)>,
    ref_pos: Vec<Vector2<f64>>,
    ref_radius: Vec<f64>,
    ref_walls: Vec<f64>,
    skin: f64,
    /// Skin as a fraction of the smallest radius (None: `DEFAULT_SKIN`).
    /// Changes speed only, never results.
    pub skin_factor: Option<f64>,
    pub rebuilds: u64,
    grid: CellGrid,
}

/// Default Verlet skin, in smallest radii. On a dense packing nearly at
/// rest `make bench` (skin group) finds a thin skin (0.05) up to 10 %
/// faster, since the list is rarely rebuilt either way; 0.3 is kept for
/// samples that move (compression, shear, agitated hydrate), where a thin
/// skin rebuilds every few steps.
pub const DEFAULT_SKIN: f64 = 0.3;

/// Which pairs the list's user needs, by the kinds of the two particles:
/// pairs of kinds a, b with `needed[a · kinds + b]` false may be left out
/// (the contact pass leaves the hydrate's own pairs to the Mie pass).
/// Speed only: the list stays a superset of the needed pairs.
#[derive(Clone, Copy)]
pub struct PairFilter<'a> {
    pub kind: &'a [crate::model::KindId],
    pub needed: &'a [bool],
    pub kinds: usize,
}

impl PairFilter<'_> {
    #[inline]
    fn needs(&self, i: u32, j: u32) -> bool {
        self.needed[self.kind[i as usize].index() * self.kinds + self.kind[j as usize].index()]
    }

    /// Whether any pair of two of `ids` may be needed.
    fn any_among(&self, ids: &[u32]) -> bool {
        let mut present = vec![false; self.kinds];
        for &i in ids {
            present[self.kind[i as usize].index()] = true;
        }
        (0..self.kinds).any(|a| {
            present[a] && (0..self.kinds).any(|b| present[b] && self.needed[a * self.kinds + b])
        })
    }
}

impl NeighbourList {
    /// Make sure the list covers every pair that can touch now.
    /// `walls` = (axis coordinate index 0/1, position, inward sign) per wall.
    pub fn update(&mut self, pos: &[Vector2<f64>], radius: &[f64], walls: &[(usize, f64, f64)]) {
        self.update_filtered(pos, radius, walls, None)
    }

    /// Rebuild at the next update (what the list may leave out changed).
    pub fn invalidate(&mut self) {
        self.ref_pos.clear();
        self.ref_radius.clear();
        self.ref_walls.clear();
    }

    /// [`NeighbourList::update`], leaving out pairs `filter` says are not
    /// needed.
    pub fn update_filtered(
        &mut self,
        pos: &[Vector2<f64>],
        radius: &[f64],
        walls: &[(usize, f64, f64)],
        filter: Option<PairFilter>,
    ) {
        if !self.needs_rebuild(pos, radius, walls) {
            return;
        }
        let r_min = radius.iter().cloned().fold(f64::INFINITY, f64::min);
        self.skin = self.skin_factor.unwrap_or(DEFAULT_SKIN) * r_min;
        let r_max = radius.iter().cloned().fold(0.0_f64, f64::max);
        if r_max > SIZE_CLASSES * r_min {
            self.pairs_by_size_class(pos, radius, r_min, r_max, filter);
        } else {
            self.grid.build(pos, 2.0 * r_max + self.skin);
            self.grid
                .pairs_within(pos, radius, 1.0, self.skin, &mut self.pairs);
            if let Some(f) = filter {
                self.pairs.retain(|&(i, j)| f.needs(i, j));
            }
        }
        self.walls.clear();
        for (w, &(axis, at, inward)) in walls.iter().enumerate() {
            for (i, p) in pos.iter().enumerate() {
                if (p[axis] - at) * inward < radius[i] + self.skin {
                    self.walls.push((w as u32, i as u32));
                }
            }
        }
        self.ref_pos.clear();
        self.ref_pos.extend_from_slice(pos);
        self.ref_radius.clear();
        self.ref_radius.extend_from_slice(radius);
        self.ref_walls = walls.iter().map(|w| w.1).collect();
        self.rebuilds += 1;
    }

    /// The list stays valid while every particle has moved by d and grown
    /// by g (radius now minus radius at the build, if positive) with
    /// d + g ≤ skin/2: a pair listed within r_i + r_j + skin then covers
    /// every pair touching now. Shrinking needs no rebuild; a new particle
    /// count (insert, split, remove) or wall count does.
    /// Candidate pairs of a scene with disks of very different sizes
    /// (hydrate 30× smaller than grains): one cell grid sized for the
    /// largest disk would hold hundreds of small disks per cell. Small and
    /// large disks (split at the geometric mean radius) get grids of their
    /// own; each large disk then looks for small partners in the cells of
    /// the small grid it can reach. The same pairs as one grid, sorted
    /// (less those `filter` leaves out: when no pair of two small disks is
    /// needed — the hydrate's own, with Mie 7-6 — their grid pass is
    /// skipped altogether).
    fn pairs_by_size_class(
        &mut self,
        pos: &[Vector2<f64>],
        radius: &[f64],
        r_min: f64,
        r_max: f64,
        filter: Option<PairFilter>,
    ) {
        let split = (r_min * r_max).sqrt();
        let (small, large): (Vec<u32>, Vec<u32>) =
            (0..pos.len() as u32).partition(|&i| radius[i as usize] <= split);
        let class = |ids: &[u32]| -> (Vec<Vector2<f64>>, Vec<f64>) {
            (
                ids.iter().map(|&i| pos[i as usize]).collect(),
                ids.iter().map(|&i| radius[i as usize]).collect(),
            )
        };
        let (sp, sr) = class(&small);
        let (lp, lr) = class(&large);
        let rs_max = sr.iter().cloned().fold(0.0_f64, f64::max);
        let rl_max = lr.iter().cloned().fold(0.0_f64, f64::max);
        let mut out = Vec::new();
        let mut local = Vec::new();
        // Small with small.
        self.grid.build(&sp, 2.0 * rs_max + self.skin);
        if filter.is_none_or(|f| f.any_among(&small)) {
            self.grid.pairs_within(&sp, &sr, 1.0, self.skin, &mut local);
            out.extend(
                local
                    .iter()
                    .map(|&(a, b)| (small[a as usize], small[b as usize]))
                    .filter(|&(i, j)| filter.is_none_or(|f| f.needs(i, j))),
            );
        }
        // Large with small, through the small grid.
        for (k, &l) in large.iter().enumerate() {
            let reach = lr[k] + rs_max + self.skin;
            self.grid.for_each_near(&lp[k], reach, |m| {
                let d = sp[m as usize] - lp[k];
                let rs = lr[k] + sr[m as usize] + self.skin;
                if d.norm_squared() < rs * rs {
                    let j = small[m as usize];
                    out.push((l.min(j), l.max(j)));
                }
            });
        }
        // Large with large.
        let mut big = CellGrid::default();
        big.build(&lp, 2.0 * rl_max + self.skin);
        big.pairs_within(&lp, &lr, 1.0, self.skin, &mut local);
        out.extend(local.iter().map(|&(a, b)| {
            let (i, j) = (large[a as usize], large[b as usize]);
            (i.min(j), i.max(j))
        }));
        out.sort_unstable();
        self.pairs = out;
    }

    fn needs_rebuild(
        &self,
        pos: &[Vector2<f64>],
        radius: &[f64],
        walls: &[(usize, f64, f64)],
    ) -> bool {
        if pos.len() != self.ref_pos.len()
            || radius.len() != self.ref_radius.len()
            || walls.len() != self.ref_walls.len()
        {
            return true;
        }
        let half = 0.5 * self.skin;
        if walls
            .iter()
            .zip(&self.ref_walls)
            .any(|(w, r)| (w.1 - r).abs() > half)
        {
            return true;
        }
        pos.par_chunks(CHUNK)
            .zip(self.ref_pos.par_chunks(CHUNK))
            .zip(radius.par_chunks(CHUNK))
            .zip(self.ref_radius.par_chunks(CHUNK))
            .any(|(((a, b), r), r0)| {
                a.iter()
                    .zip(b)
                    .zip(r.iter().zip(r0))
                    .any(|((p, q), (r, r0))| {
                        // d + g > h  ⇔  g > h  or  d² > (h − g)²  (no square root).
                        let grown = (r - r0).max(0.0);
                        grown > half || (p - q).norm_squared() > (half - grown) * (half - grown)
                    })
            })
    }
}

/// Up to three column indices (no allocation in the pair loop).
#[derive(Default, Clone, Copy)]
struct Columns {
    x: [usize; 3],
    len: usize,
}

impl Columns {
    fn push(&mut self, x: usize) {
        self.x[self.len] = x;
        self.len += 1;
    }
    fn as_slice(&self) -> &[usize] {
        &self.x[..self.len]
    }
}

/// Cell-list buckets.
#[derive(Default, Debug, Clone)]
pub struct CellGrid {
    origin: Vector2<f64>,
    inv_cell: f64,
    /// Cells per metre along x: `inv_cell`, or for a periodic strip the
    /// whole number of cells that fill the period.
    inv_cell_x: f64,
    /// The periodic strip along x the grid wraps around, if any.
    periodic: Option<crate::model::PeriodicX>,
    nx: usize,
    ny: usize,
    cell_start: Vec<u32>,
    order: Vec<u32>,
    cell_of: Vec<u32>,
}

impl CellGrid {
    /// The points of the last [`CellGrid::build`] ordered by cell (row by
    /// row), by index within a cell.
    pub fn cell_order(&self) -> &[u32] {
        &self.order
    }

    /// Renumber the points in cell order (point k becomes the k-th of
    /// [`CellGrid::cell_order`]), as if the grid had been built from the
    /// points listed in that order — without building it again.
    pub fn renumber_in_cell_order(&mut self) {
        let cell_of: Vec<u32> = self
            .order
            .iter()
            .map(|&k| self.cell_of[k as usize])
            .collect();
        self.cell_of = cell_of;
        for (k, o) in self.order.iter_mut().enumerate() {
            *o = k as u32;
        }
    }

    fn cell_coords(&self, p: &Vector2<f64>) -> (usize, usize) {
        let cx = ((p.x - self.origin.x) * self.inv_cell_x).floor();
        let cy = ((p.y - self.origin.y) * self.inv_cell).floor();
        (
            (cx.max(0.0) as usize).min(self.nx - 1),
            (cy.max(0.0) as usize).min(self.ny - 1),
        )
    }

    /// Bucket all particles in square cells of side `cell` (at least the
    /// largest distance a pair may interact over).
    pub fn build(&mut self, pos: &[Vector2<f64>], cell: f64) {
        self.build_in(pos, cell, None);
    }

    /// [`CellGrid::build`] for points wrapped into a periodic strip along
    /// x: the strip is cut into a whole number of columns (each at least
    /// `cell` wide), and [`CellGrid::pairs_within`] looks across the
    /// boundary and measures the nearest image. The period must hold at
    /// least three columns (`Scene::check_interactions` sees to it) so
    /// that no pair is met twice.
    pub fn build_periodic(
        &mut self,
        pos: &[Vector2<f64>],
        cell: f64,
        periodic: &crate::model::PeriodicX,
    ) {
        self.build_in(pos, cell, Some(periodic.clone()));
    }

    fn build_in(
        &mut self,
        pos: &[Vector2<f64>],
        cell: f64,
        periodic: Option<crate::model::PeriodicX>,
    ) {
        let n = pos.len();
        let cell = cell.max(1e-300);
        let (mut lo, mut hi) = (Vector2::repeat(f64::MAX), Vector2::repeat(f64::MIN));
        for p in pos {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        self.origin = lo;
        self.inv_cell = 1.0 / cell;
        // Bound the grid so a few escaped particles cannot blow up memory:
        // coarser cells stay correct, only slower.
        let cap = (4 * n).max(16) as f64;
        let (mut nx, mut ny) = (
            ((hi.x - lo.x) / cell).floor() + 1.0,
            ((hi.y - lo.y) / cell).floor() + 1.0,
        );
        if nx * ny > cap {
            let s = (nx * ny / cap).sqrt();
            self.inv_cell /= s;
            nx = ((hi.x - lo.x) * self.inv_cell).floor() + 1.0;
            ny = ((hi.y - lo.y) * self.inv_cell).floor() + 1.0;
        }
        self.inv_cell_x = self.inv_cell;
        if let Some(per) = &periodic {
            self.origin.x = per.lo;
            nx = (per.length * self.inv_cell).floor().max(1.0);
            self.inv_cell_x = nx / per.length;
        }
        self.periodic = periodic;
        self.nx = nx.max(1.0) as usize;
        self.ny = ny.max(1.0) as usize;
        let ncell = self.nx * self.ny;
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        self.cell_of.clear();
        for p in pos {
            let (cx, cy) = self.cell_coords(p);
            let c = cy * self.nx + cx;
            self.cell_of.push(c as u32);
            self.cell_start[c + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.order.clear();
        self.order.resize(n, 0);
        let mut fill = self.cell_start.clone();
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut fill[c as usize];
            self.order[*slot as usize] = i as u32;
            *slot += 1;
        }
    }

    /// Visit every bucketed particle in the cells that meet the square of
    /// half side `reach` around `q` (a superset of those within `reach`).
    pub fn for_each_near(&self, q: &Vector2<f64>, reach: f64, mut f: impl FnMut(u32)) {
        if self.nx == 0 || self.order.is_empty() {
            return;
        }
        let (x0, y0) = self.cell_coords(&(q - Vector2::repeat(reach)));
        let (x1, y1) = self.cell_coords(&(q + Vector2::repeat(reach)));
        for yy in y0..=y1 {
            for xx in x0..=x1 {
                let c = yy * self.nx + xx;
                for &j in &self.order[self.cell_start[c] as usize..self.cell_start[c + 1] as usize]
                {
                    f(j);
                }
            }
        }
    }

    /// The columns next to column `cx` and itself, in increasing order
    /// (across the boundary of a periodic strip, each once).
    fn columns_near(&self, cx: usize) -> Columns {
        let mut c = Columns::default();
        if self.periodic.is_some() && self.nx >= 3 {
            let (l, r) = ((cx + self.nx - 1) % self.nx, (cx + 1) % self.nx);
            let mut three = [l, cx, r];
            three.sort_unstable();
            for x in three {
                c.push(x);
            }
        } else if self.periodic.is_some() {
            for x in 0..self.nx {
                c.push(x);
            }
        } else {
            for x in cx.saturating_sub(1)..=(cx + 1).min(self.nx - 1) {
                c.push(x);
            }
        }
        c
    }

    /// All pairs (i, j), i < j, with distance < factor (r_i + r_j) + skin,
    /// sorted. The cell side must cover that distance for every pair.
    pub fn pairs_within(
        &self,
        pos: &[Vector2<f64>],
        radius: &[f64],
        factor: f64,
        skin: f64,
        out: &mut Vec<(u32, u32)>,
    ) {
        let chunks = self.pairs_within_by_rows(pos, radius, factor, skin);
        out.clear();
        for c in chunks {
            out.extend_from_slice(&c);
        }
    }

    /// [`Self::pairs_within`] as it is computed: one sorted list per
    /// [`ROWS_PER_TASK`] consecutive points i (their pairs (i, j > i)), for
    /// callers that go on working on the rows in parallel.
    pub fn pairs_within_by_rows(
        &self,
        pos: &[Vector2<f64>],
        radius: &[f64],
        factor: f64,
        skin: f64,
    ) -> Vec<Vec<(u32, u32)>> {
        let n = pos.len();
        (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut local = Vec::with_capacity(CHUNK * 4);
                let mut row: Vec<u32> = Vec::with_capacity(32);
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    row.clear();
                    let (pi, ri) = (pos[i], radius[i]);
                    let ci = self.cell_of[i] as usize;
                    let (cx, cy) = (ci % self.nx, ci / self.nx);
                    let columns = self.columns_near(cx);
                    for yy in cy.saturating_sub(1)..=(cy + 1).min(self.ny - 1) {
                        for &xx in columns.as_slice() {
                            let cc = yy * self.nx + xx;
                            let (s, e) = (
                                self.cell_start[cc] as usize,
                                self.cell_start[cc + 1] as usize,
                            );
                            // A cell is in index order: if its last
                            // point is not above i, none is.
                            if s == e || self.order[e - 1] as usize <= i {
                                continue;
                            }
                            for &j in &self.order[s..e] {
                                if (j as usize) <= i {
                                    continue;
                                }
                                let mut d = pos[j as usize] - pi;
                                if let Some(per) = &self.periodic {
                                    d.x = per.nearest(d.x);
                                }
                                let rs = factor * (ri + radius[j as usize]) + skin;
                                if d.norm_squared() < rs * rs {
                                    row.push(j);
                                }
                            }
                        }
                    }
                    row.sort_unstable();
                    local.extend(row.iter().map(|&j| (i as u32, j)));
                }
                local
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The candidates that actually overlap now, in candidate order.
    fn touching(
        candidates: &[(u32, u32)],
        pos: &[Vector2<f64>],
        radius: &[f64],
        out: &mut Vec<(u32, u32)>,
    ) {
        let chunks: Vec<Vec<(u32, u32)>> = candidates
            .par_chunks(4 * CHUNK)
            .map(|cs| {
                cs.iter()
                    .copied()
                    .filter(|&(i, j)| {
                        let d = pos[j as usize] - pos[i as usize];
                        let rs = radius[i as usize] + radius[j as usize];
                        d.norm_squared() < rs * rs
                    })
                    .collect()
            })
            .collect();
        out.clear();
        for c in chunks {
            out.extend_from_slice(&c);
        }
    }

    fn cloud(n: usize, seed: u64) -> (Vec<Vector2<f64>>, Vec<f64>) {
        let mut s = seed;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut pos = Vec::new();
        let mut rad = Vec::new();
        for _ in 0..n {
            pos.push(Vector2::new(rnd(), rnd()));
            rad.push(0.01 + 0.02 * rnd());
        }
        (pos, rad)
    }

    fn brute(pos: &[Vector2<f64>], rad: &[f64]) -> Vec<(u32, u32)> {
        let mut want = Vec::new();
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if (pos[j] - pos[i]).norm() < rad[i] + rad[j] {
                    want.push((i as u32, j as u32));
                }
            }
        }
        want
    }

    #[test]
    fn verlet_list_finds_same_touching_pairs_as_brute_force_while_moving() {
        let (mut pos, rad) = cloud(3000, 12345);
        let mut list = NeighbourList::default();
        let mut got = Vec::new();
        let mut s = 99u64;
        for _ in 0..30 {
            list.update(&pos, &rad, &[]);
            touching(&list.pairs, &pos, &rad, &mut got);
            assert_eq!(got, brute(&pos, &rad));
            // Random small moves; the list must rebuild when needed.
            for p in pos.iter_mut() {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                let a = (s >> 11) as f64 / (1u64 << 53) as f64 * std::f64::consts::TAU;
                *p += 0.0003 * Vector2::new(a.cos(), a.sin());
            }
        }
        assert!(
            list.rebuilds > 1 && list.rebuilds < 30,
            "rebuilds: {}",
            list.rebuilds
        );
    }

    #[test]
    fn verlet_list_stays_exact_while_radii_grow_and_rebuilds_on_budget() {
        let (mut pos, mut rad) = cloud(3000, 777);
        let mut list = NeighbourList::default();
        let mut got = Vec::new();
        let mut s = 5u64;
        for _ in 0..40 {
            list.update(&pos, &rad, &[]);
            touching(&list.pairs, &pos, &rad, &mut got);
            assert_eq!(got, brute(&pos, &rad));
            for (p, r) in pos.iter_mut().zip(rad.iter_mut()) {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1);
                let a = (s >> 11) as f64 / (1u64 << 53) as f64 * std::f64::consts::TAU;
                *p += 0.0001 * Vector2::new(a.cos(), a.sin());
                // Every radius grows a little each step (hydrate growth).
                *r *= 1.002;
            }
        }
        // Rebuilt on the budget, not on every radius change.
        assert!(
            list.rebuilds > 1 && list.rebuilds < 20,
            "rebuilds: {}",
            list.rebuilds
        );
    }

    #[test]
    fn size_classes_find_the_same_pairs_as_brute_force() {
        // Grains and hydrate disks 30 times smaller, mixed in index order.
        let (mut pos, mut rad) = cloud(2500, 4242);
        for (k, r) in rad.iter_mut().enumerate() {
            if k % 50 != 0 {
                *r *= 1.0 / 30.0;
            }
        }
        for p in pos.iter_mut() {
            *p *= 0.3;
        }
        let mut list = NeighbourList::default();
        let mut got = Vec::new();
        for _ in 0..3 {
            list.update(&pos, &rad, &[]);
            touching(&list.pairs, &pos, &rad, &mut got);
            assert_eq!(got, brute(&pos, &rad));
            assert!(
                list.pairs.windows(2).all(|w| w[0] < w[1]),
                "sorted, no duplicate"
            );
            for p in pos.iter_mut() {
                p.x += 0.0007;
            }
        }
        assert!(got.iter().any(|&(i, j)| i % 50 == 0 || j % 50 == 0));
    }

    #[test]
    fn a_filtered_list_is_the_unfiltered_one_less_the_pairs_not_needed() {
        // Grains (kind 0) and small disks (kind 1) whose own pairs are
        // not needed, as the contact pass filters the hydrate's.
        let (pos, mut rad) = cloud(2500, 77);
        for (k, r) in rad.iter_mut().enumerate() {
            if k % 50 != 0 {
                *r *= 1.0 / 30.0;
            }
        }
        let kind: Vec<crate::model::KindId> = (0..pos.len())
            .map(|k| crate::model::KindId(u32::from(k % 50 != 0)))
            .collect();
        let needed = [true, true, true, false];
        let filter = PairFilter {
            kind: &kind,
            needed: &needed,
            kinds: 2,
        };
        // The unfiltered list less the small disks' own pairs, and the
        // filtered list.
        let lists = |pos: &[Vector2<f64>], rad: &[f64]| {
            let mut all = NeighbourList::default();
            all.update(pos, rad, &[]);
            let mut some = NeighbourList::default();
            some.update_filtered(pos, rad, &[], Some(filter));
            let expected: Vec<(u32, u32)> = all
                .pairs
                .iter()
                .copied()
                .filter(|&(i, j)| kind[i as usize].index() == 0 || kind[j as usize].index() == 0)
                .collect();
            (all.pairs, some.pairs, expected)
        };
        let (all, some, expected) = lists(&pos, &rad);
        assert_eq!(some, expected);
        assert!(some.len() < all.len() && !some.is_empty());
        // The one-grid path (similar sizes) filters too.
        let (pos, rad) = cloud(500, 78);
        let (_, some, expected) = lists(&pos, &rad);
        assert_eq!(some, expected);
    }
}
