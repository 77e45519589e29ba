//! The pressure tensor of a surface-tensed ensemble (Irving–Kirkwood, 2D),
//! for the mechanical measures of its surface tension (issue 18):
//!
//! P_ab = (1/A) [ Σ_i m_i (v_i − u)_a (v_i − u)_b  +  Σ_pairs f_ij d_a d_b / r · ℓ ]
//!
//! over a region of area A: the kinetic part of the disks whose centres
//! are inside, about the body's mean velocity u (the agitation's kicks give
//! a body a drift, which is not pressure); the configurational part of
//! every pair by the share ℓ of the straight segment between the two
//! centres that lies inside the region (the Irving–Kirkwood contour), with
//! f_ij the pair's force (positive repulsive) and d the separation. A pair
//! cut by the region's edge thus counts as much as its bond lies inside —
//! where counting pairs by their midpoint biases a small region by the
//! bonds it cuts. Pairs and forces come from the engine's own law
//! (`engine::mie_7_6::pair_force`, the cutoff of the scene's Mie law) and
//! cell grid, with the nearest image across a periodic boundary.
//!
//! Two geometries: a profile in slabs across y (for a flat interface; the
//! Kirkwood–Buff integral γ = ½ ∫ (P_N − P_T) dy over both interfaces of a
//! periodic slab) and a disk or ring about a centre (the bulk of a drop and
//! the vapour around it, for Laplace's P_in − P_out = γ/R).

use crate::engine::mie_7_6::pair_force;
use crate::engine::neighbours::CellGrid;
use crate::model::{KindId, Scene};
use nalgebra::{Matrix2, Vector2};

/// One interacting pair within the cutoff: members a < b (indices into
/// the particles), separation d = x_b − x_a (nearest image), force f
/// (positive repulsive).
#[derive(Clone, Copy, Debug)]
pub struct PairTerm {
    pub a: usize,
    pub b: usize,
    pub d: Vector2<f64>,
    pub f: f64,
}

impl PairTerm {
    /// The pair's virial f d ⊗ d / r.
    pub fn virial(&self) -> Matrix2<f64> {
        let r = self.d.norm();
        self.d * self.d.transpose() * (self.f / r)
    }
}

/// The interacting pairs of the disks of `kind` (its Mie law's γ_eff and
/// cutoff; `None` if the kind has no Mie law or no cutoff).
pub fn mie_pairs(scene: &Scene, kind: KindId) -> Option<Vec<PairTerm>> {
    let st = scene
        .surface_tensions()
        .into_iter()
        .find(|s| s.kind == kind)?;
    let cutoff = st.cutoff?;
    let gamma = st.effective_gamma();
    let p = &scene.particles;
    let members: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == kind).collect();
    let pos: Vec<Vector2<f64>> = members.iter().map(|&i| p.pos[i]).collect();
    let rad: Vec<f64> = members.iter().map(|&i| p.radius[i]).collect();
    let r_max = rad.iter().cloned().fold(0.0_f64, f64::max);
    let mut grid = CellGrid::default();
    let cell = 2.0 * cutoff * r_max;
    let periodic = scene.periodic_x();
    match periodic {
        Some(per) => grid.build_periodic(&pos, cell, per),
        None => grid.build(&pos, cell),
    }
    let mut local = Vec::new();
    grid.pairs_within(&pos, &rad, cutoff, 0.0, &mut local);
    Some(
        local
            .into_iter()
            .map(|(ka, kb)| {
                let (a, b) = (members[ka as usize], members[kb as usize]);
                let mut d = p.pos[b] - p.pos[a];
                if let Some(per) = periodic {
                    d.x = per.nearest(d.x);
                }
                let f = pair_force(gamma, p.radius[a] + p.radius[b], d.norm()).0;
                PairTerm { a, b, d, f }
            })
            .collect(),
    )
}

/// Mass-weighted mean velocity of the disks `of`.
pub fn mean_velocity(scene: &Scene, of: &[usize]) -> Vector2<f64> {
    let p = &scene.particles;
    let (mut mv, mut m) = (Vector2::zeros(), 0.0);
    for &i in of {
        mv += p.vel[i] * p.mass(i);
        m += p.mass(i);
    }
    if m > 0.0 {
        mv / m
    } else {
        mv
    }
}

/// The kinetic tensor m (v − u) ⊗ (v − u) of disk `i`.
fn kinetic(scene: &Scene, i: usize, u: Vector2<f64>) -> Matrix2<f64> {
    let c = scene.particles.vel[i] - u;
    c * c.transpose() * scene.particles.mass(i)
}

/// Pressure-tensor profile across y: `bins` slabs of height `h` from
/// `y0`, each the full width `width` of the (periodic) strip. Returns per
/// bin (P, number density).
pub fn profile_y(
    scene: &Scene,
    pairs: &[PairTerm],
    u: Vector2<f64>,
    y0: f64,
    h: f64,
    bins: usize,
    width: f64,
) -> (Vec<Matrix2<f64>>, Vec<f64>) {
    let p = &scene.particles;
    let mut tensor = vec![Matrix2::zeros(); bins];
    let mut count = vec![0.0; bins];
    let bin_of = |y: f64| -> Option<usize> {
        let k = ((y - y0) / h).floor();
        (k >= 0.0 && (k as usize) < bins).then_some(k as usize)
    };
    for t in pairs {
        let w = t.virial();
        let (ya, yb) = (p.pos[t.a].y, p.pos[t.a].y + t.d.y);
        let (lo, hi) = (ya.min(yb), ya.max(yb));
        if hi - lo < 1e-12 * h {
            if let Some(k) = bin_of(0.5 * (lo + hi)) {
                tensor[k] += w;
            }
            continue;
        }
        // The share of the segment in each bin it crosses.
        let (k0, k1) = (((lo - y0) / h).floor(), ((hi - y0) / h).floor());
        let mut k = k0.max(0.0);
        while k <= k1 && (k as usize) < bins {
            let (b0, b1) = (y0 + k * h, y0 + (k + 1.0) * h);
            let share = (hi.min(b1) - lo.max(b0)).max(0.0) / (hi - lo);
            tensor[k as usize] += w * share;
            k += 1.0;
        }
    }
    for i in 0..p.len() {
        if let Some(k) = bin_of(p.pos[i].y) {
            tensor[k] += kinetic(scene, i, u);
            count[k] += 1.0;
        }
    }
    let area = width * h;
    for (t, c) in tensor.iter_mut().zip(count.iter_mut()) {
        *t /= area;
        *c /= area;
    }
    (tensor, count)
}

/// The share of the segment from `a` to `a + d` inside the circle of
/// radius `rho` about `c`.
pub fn share_in_circle(a: Vector2<f64>, d: Vector2<f64>, c: Vector2<f64>, rho: f64) -> f64 {
    let e = a - c;
    let qa = d.norm_squared();
    let qb = 2.0 * e.dot(&d);
    let qc = e.norm_squared() - rho * rho;
    if qa == 0.0 {
        return if qc < 0.0 { 1.0 } else { 0.0 };
    }
    let disc = qb * qb - 4.0 * qa * qc;
    if disc <= 0.0 {
        return 0.0;
    }
    let s = disc.sqrt();
    let (t0, t1) = ((-qb - s) / (2.0 * qa), (-qb + s) / (2.0 * qa));
    (t1.min(1.0) - t0.max(0.0)).max(0.0)
}

/// The pressure tensor over the ring ρ₀ ≤ |x − c| < ρ₁ (ρ₀ = 0: a disk),
/// with the kinetic part about `u`; and the number of disk centres inside.
pub fn in_ring(
    scene: &Scene,
    pairs: &[PairTerm],
    u: Vector2<f64>,
    c: Vector2<f64>,
    rho0: f64,
    rho1: f64,
) -> (Matrix2<f64>, usize) {
    let p = &scene.particles;
    let mut t = Matrix2::zeros();
    for q in pairs {
        let a = p.pos[q.a];
        let share = share_in_circle(a, q.d, c, rho1)
            - if rho0 > 0.0 {
                share_in_circle(a, q.d, c, rho0)
            } else {
                0.0
            };
        if share > 0.0 {
            t += q.virial() * share;
        }
    }
    let mut n = 0;
    for i in 0..p.len() {
        let r = (p.pos[i] - c).norm();
        if r >= rho0 && r < rho1 {
            t += kinetic(scene, i, u);
            n += 1;
        }
    }
    let area = std::f64::consts::PI * (rho1 * rho1 - rho0 * rho0);
    (t / area, n)
}

/// The scalar pressure of a 2D tensor, (P_xx + P_yy) / 2.
pub fn pressure(t: &Matrix2<f64>) -> f64 {
    0.5 * t.trace()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_shares_in_a_circle() {
        let c = Vector2::zeros();
        // Wholly inside, wholly outside, half in, and crossing.
        let s = |a: [f64; 2], d: [f64; 2]| {
            share_in_circle(Vector2::new(a[0], a[1]), Vector2::new(d[0], d[1]), c, 1.0)
        };
        assert!((s([-0.5, 0.0], [1.0, 0.0]) - 1.0).abs() < 1e-15);
        assert_eq!(s([2.0, 0.0], [1.0, 0.0]), 0.0);
        assert!((s([0.0, 0.0], [2.0, 0.0]) - 0.5).abs() < 1e-15);
        assert!((s([-2.0, 0.0], [4.0, 0.0]) - 0.5).abs() < 1e-15);
        assert_eq!(s([-2.0, 1.5], [4.0, 0.0]), 0.0);
    }
}
