//! Measures of the state of a surface-tensed ensemble — is it a crystal,
//! a liquid or a vapour? — for the `melting` experiment's telemetry:
//!
//! - **bonds**: two disks are neighbours when their centres are closer
//!   than `BOND` × σ (σ = r_i + r_j; the first shell of the Mie 7-6 liquid
//!   ends near 1.3σ);
//! - **condensed fraction**: the share of disks in the largest connected
//!   body of bonds (1 for one drop, → 0 for a vapour);
//! - **hexatic order** ⟨|ψ₆|⟩ over the interior disks of that body (≥ 4
//!   neighbours), ψ₆,j = (1/n_j) Σ_k exp(6iθ_jk): 1 on a hexagonal lattice,
//!   about 0.3–0.6 in a liquid;
//! - **mean-square displacement** of the body's disks about the body's own
//!   drift, whose slope over time is 4D in 2D (a solid's MSD levels off).
//!
//! Neighbours from a cell grid (`engine::neighbours::CellGrid`): O(n), so
//! the grow stage records them with its telemetry.

use crate::engine::neighbours::CellGrid;
use crate::model::{KindId, Particles};
use nalgebra::Vector2;

/// Neighbour distance in σ.
pub const BOND: f64 = 1.3;

/// The bonds of the disks `members` (indices into `p`): each member's
/// list of members (by position in `members`), in increasing order.
fn neighbours(p: &Particles, members: &[usize]) -> Vec<Vec<usize>> {
    let pos: Vec<Vector2<f64>> = members.iter().map(|&i| p.pos[i]).collect();
    let rad: Vec<f64> = members.iter().map(|&i| p.radius[i]).collect();
    let r_max = rad.iter().cloned().fold(0.0_f64, f64::max);
    let mut grid = CellGrid::default();
    grid.build(&pos, 2.0 * BOND * r_max);
    let mut pairs = Vec::new();
    grid.pairs_within(&pos, &rad, BOND, 0.0, &mut pairs);
    let mut nb = vec![Vec::new(); members.len()];
    for (a, b) in pairs {
        nb[a as usize].push(b as usize);
        nb[b as usize].push(a as usize);
    }
    for list in nb.iter_mut() {
        list.sort_unstable();
    }
    nb
}

/// Label of the connected body of each member (union-find, smallest
/// member index as the label).
fn bodies(nb: &[Vec<usize>]) -> Vec<usize> {
    let mut parent: Vec<usize> = (0..nb.len()).collect();
    fn root(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for (a, list) in nb.iter().enumerate() {
        for &b in list {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            if ra != rb {
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    (0..nb.len()).map(|a| root(&mut parent, a)).collect()
}

/// The phase measures of the disks of `kind` at one instant.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PhaseSample {
    /// Disks of the kind.
    pub disks: usize,
    /// Indices (into the particles) of the disks of the largest body.
    pub body: Vec<usize>,
    /// Share of the disks in the largest body.
    pub condensed_fraction: f64,
    /// ⟨|ψ₆|⟩ over the body's interior disks (0 if it has none).
    pub psi6: f64,
    /// Interior disks the order was averaged over.
    pub interior: usize,
}

impl PhaseSample {
    /// The body's centre (mean position of its disks) and the mean second
    /// moment of its disks about it, m² (for its size and roundness).
    pub fn moments(&self, p: &Particles) -> (Vector2<f64>, nalgebra::Matrix2<f64>) {
        let n = self.body.len() as f64;
        let c = self.body.iter().map(|&i| p.pos[i]).sum::<Vector2<f64>>() / n;
        let mut m2 = nalgebra::Matrix2::zeros();
        for &i in &self.body {
            let e = p.pos[i] - c;
            m2 += e * e.transpose();
        }
        (c, m2 / n)
    }
}

pub fn sample(p: &Particles, kind: KindId) -> PhaseSample {
    let members: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == kind).collect();
    if members.is_empty() {
        return PhaseSample::default();
    }
    let nb = neighbours(p, &members);
    let label = bodies(&nb);
    let mut size = vec![0usize; members.len()];
    for &l in &label {
        size[l] += 1;
    }
    // The largest body; ties to the smallest label (deterministic).
    let big = (0..size.len())
        .max_by_key(|&l| (size[l], usize::MAX - l))
        .expect("members");
    let mut sum = 0.0;
    let mut interior = 0;
    let mut body = Vec::new();
    for a in 0..members.len() {
        if label[a] != big {
            continue;
        }
        body.push(members[a]);
        if nb[a].len() < 4 {
            continue;
        }
        let (mut re, mut im) = (0.0, 0.0);
        for &b in &nb[a] {
            let d = p.pos[members[b]] - p.pos[members[a]];
            let theta = d.y.atan2(d.x);
            re += (6.0 * theta).cos();
            im += (6.0 * theta).sin();
        }
        let n = nb[a].len() as f64;
        sum += (re * re + im * im).sqrt() / n;
        interior += 1;
    }
    PhaseSample {
        disks: members.len(),
        condensed_fraction: body.len() as f64 / members.len() as f64,
        body,
        psi6: if interior > 0 {
            sum / interior as f64
        } else {
            0.0
        },
        interior,
    }
}

/// Mean-square displacement, m², of the disks `of` from `start` to `now`,
/// about their mean displacement (the body's drift).
pub fn msd(start: &[Vector2<f64>], now: &[Vector2<f64>], of: &[usize]) -> f64 {
    if of.is_empty() {
        return 0.0;
    }
    let n = of.len() as f64;
    let drift = of.iter().map(|&i| now[i] - start[i]).sum::<Vector2<f64>>() / n;
    of.iter()
        .map(|&i| (now[i] - start[i] - drift).norm_squared())
        .sum::<f64>()
        / n
}

/// Least-squares slope of y against x.
pub fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    if sxx > 0.0 {
        sxy / sxx
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice(n: usize, spacing: f64, jitter: impl Fn(usize) -> Vector2<f64>) -> Particles {
        let mut p = Particles::default();
        for k in 0..n * n {
            let (a, b) = (k / n, k % n);
            let x = spacing * (b as f64 + 0.5 * (a % 2) as f64);
            let y = spacing * 3f64.sqrt() / 2.0 * a as f64;
            let pos = Vector2::new(x, y) + jitter(k);
            p.push(k as u32, pos, Vector2::zeros(), 0.0, 0.5, 1.0, KindId(0));
        }
        p
    }

    #[test]
    fn a_hexagonal_lattice_is_ordered_and_one_body_and_a_gas_is_not() {
        let s = sample(&lattice(10, 1.0, |_| Vector2::zeros()), KindId(0));
        assert_eq!(s.condensed_fraction, 1.0);
        assert!((s.psi6 - 1.0).abs() < 1e-12, "{}", s.psi6);
        assert!(s.interior >= 64);
        // Spread apart beyond the bond reach: every disk its own body.
        let gas = sample(&lattice(10, 1.5, |_| Vector2::zeros()), KindId(0));
        assert_eq!(gas.condensed_fraction, 0.01);
        assert_eq!(gas.interior, 0);
        // A disordered but touching packing: lower order.
        let h = |k: usize| {
            let u = ((k as f64 * 0.618_033_988_75).fract() - 0.5) * 0.5;
            let v = ((k as f64 * 0.414_213_562_37).fract() - 0.5) * 0.5;
            Vector2::new(u, v)
        };
        let messy = sample(&lattice(10, 1.0, h), KindId(0));
        assert!(
            messy.psi6 < 0.8 && messy.condensed_fraction > 0.9,
            "{messy:?}"
        );
    }

    #[test]
    fn msd_removes_the_drift_and_its_slope_is_linear_regression() {
        let start = vec![Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0)];
        // Both moved by (3, 0), one also by ±(0, 1) about the drift.
        let now = vec![Vector2::new(3.0, 1.0), Vector2::new(4.0, -1.0)];
        assert_eq!(msd(&start, &now, &[0, 1]), 1.0);
        assert_eq!(slope(&[0.0, 1.0, 2.0], &[1.0, 3.0, 5.0]), 2.0);
    }
}
