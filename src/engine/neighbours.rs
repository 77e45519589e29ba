//! Cell-list neighbour search for touching disks.
//!
//! Cells are square with side 2 r_max (so only the 3×3 block around a cell
//! can hold a touching partner). Particles are bucketed by a counting sort,
//! which keeps the bucket order = index order, and each particle looks only
//! for partners j > i, so the candidate list comes out sorted by (i, j)
//! without a global sort, whatever the thread count.

use nalgebra::Vector2;
use rayon::prelude::*;

/// Reusable grid buffers (scratch: never stored in a checkpoint).
#[derive(Default, Debug, Clone)]
pub struct CellGrid {
    origin: Vector2<f64>,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    cell_start: Vec<u32>,
    order: Vec<u32>,
    cell_of: Vec<u32>,
}

const CHUNK: usize = 2048;

impl CellGrid {
    fn cell_coords(&self, p: &Vector2<f64>) -> (usize, usize) {
        let cx = ((p.x - self.origin.x) * self.inv_cell).floor();
        let cy = ((p.y - self.origin.y) * self.inv_cell).floor();
        (
            (cx.max(0.0) as usize).min(self.nx - 1),
            (cy.max(0.0) as usize).min(self.ny - 1),
        )
    }

    /// Bucket all particles. `pos` must be finite.
    pub fn build(&mut self, pos: &[Vector2<f64>], radius: &[f64]) {
        let n = pos.len();
        let r_max = radius.iter().cloned().fold(0.0_f64, f64::max).max(1e-300);
        let (mut lo, mut hi) = (Vector2::repeat(f64::MAX), Vector2::repeat(f64::MIN));
        for p in pos {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let cell = 2.0 * r_max;
        self.origin = lo;
        self.inv_cell = 1.0 / cell;
        // Bound the grid so a few escaped particles cannot blow up memory.
        let cap = (4 * n).max(16) as f64;
        let mut nx = (((hi.x - lo.x) / cell).floor() + 1.0).max(1.0);
        let mut ny = (((hi.y - lo.y) / cell).floor() + 1.0).max(1.0);
        if nx * ny > cap {
            let s = (nx * ny / cap).sqrt();
            nx = (nx / s).ceil();
            ny = (ny / s).ceil();
            self.inv_cell = (nx / (hi.x - lo.x + cell)).min(ny / (hi.y - lo.y + cell));
        }
        self.nx = nx as usize;
        self.ny = ny as usize;
        let ncell = self.nx * self.ny;
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        self.cell_of.clear();
        self.cell_of.reserve(n);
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

    /// All pairs (i, j), i < j, whose disks overlap (distance < r_i + r_j),
    /// sorted by (i, j).
    pub fn touching_pairs(&self, pos: &[Vector2<f64>], radius: &[f64], out: &mut Vec<(u32, u32)>) {
        let n = pos.len();
        let chunks: Vec<Vec<(u32, u32)>> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut local = Vec::with_capacity(CHUNK * 3);
                let mut row: Vec<u32> = Vec::with_capacity(16);
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    row.clear();
                    let pi = pos[i];
                    let ri = radius[i];
                    let ci = self.cell_of[i] as usize;
                    let (cx, cy) = (ci % self.nx, ci / self.nx);
                    for yy in cy.saturating_sub(1)..=(cy + 1).min(self.ny - 1) {
                        for xx in cx.saturating_sub(1)..=(cx + 1).min(self.nx - 1) {
                            let cc = yy * self.nx + xx;
                            let (s, e) = (self.cell_start[cc], self.cell_start[cc + 1]);
                            for &j in &self.order[s as usize..e as usize] {
                                if (j as usize) <= i {
                                    continue;
                                }
                                let d = pos[j as usize] - pi;
                                let rs = ri + radius[j as usize];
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
            .collect();
        out.clear();
        for c in chunks {
            out.extend_from_slice(&c);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_finds_same_pairs_as_brute_force() {
        let mut pos = Vec::new();
        let mut rad = Vec::new();
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..500 {
            pos.push(Vector2::new(rnd(), rnd()));
            rad.push(0.01 + 0.02 * rnd());
        }
        let mut grid = CellGrid::default();
        grid.build(&pos, &rad);
        let mut got = Vec::new();
        grid.touching_pairs(&pos, &rad, &mut got);
        let mut want = Vec::new();
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if (pos[j] - pos[i]).norm() < rad[i] + rad[j] {
                    want.push((i as u32, j as u32));
                }
            }
        }
        assert!(!want.is_empty());
        assert_eq!(got, want);
    }
}
