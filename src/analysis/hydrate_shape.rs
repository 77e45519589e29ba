//! Shape of a hydrate cluster and how far it moved the grains around it:
//! the numbers behind the thesis' finding that hydrate stays round and
//! pushes grains apart in fine sediment, but fills the pore corners and
//! leaves the grains in coarse sediment (p1 §2.2.1, p2 §3.4).

use crate::model::{Role, Scene};
use nalgebra::{Matrix2, Vector2};
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// Second-moment description of the disks of one kind, taken as one body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClusterShape {
    pub disks: usize,
    /// Σ π r², m².
    pub area: f64,
    pub centroid: Vector2<f64>,
    /// Radius of gyration about the centroid (each disk with its own
    /// r²/2), m.
    pub gyration_radius: f64,
    /// Compactness C = A / (2π R_g²): 1 for a solid round body, smaller for
    /// a body that reaches out (into pore corners, along throats) or has
    /// holes (a row of ten touching disks: 0.149).
    pub compactness: f64,
    /// √(λ₁/λ₂) of the second-moment tensor: 1 for a round body.
    pub aspect_ratio: f64,
    /// Angle of the major axis from +x, rad in (−π/2, π/2].
    pub major_angle: f64,
}

pub fn cluster_shape(scene: &Scene, role: Role) -> Option<ClusterShape> {
    let p = &scene.particles;
    let mine = scene.has_role(role);
    let idx: Vec<usize> = (0..p.len()).filter(|&i| mine[i]).collect();
    if idx.is_empty() {
        return None;
    }
    let area: f64 = idx.iter().map(|&i| PI * p.radius[i] * p.radius[i]).sum();
    let centroid = idx
        .iter()
        .map(|&i| PI * p.radius[i] * p.radius[i] * p.pos[i])
        .sum::<Vector2<f64>>()
        / area;
    let mut m = Matrix2::zeros();
    for &i in &idx {
        let a = PI * p.radius[i] * p.radius[i];
        let d = p.pos[i] - centroid;
        // A disk's own second moment is a r²/4 about each axis.
        m += a * (d * d.transpose() + Matrix2::identity() * p.radius[i] * p.radius[i] / 4.0);
    }
    m /= area;
    let rg2 = m.trace();
    let (a, b, c) = (m[(0, 0)], m[(1, 1)], m[(0, 1)]);
    let mean = 0.5 * (a + b);
    let diff = (0.25 * (a - b) * (a - b) + c * c).sqrt();
    let (l1, l2) = (mean + diff, (mean - diff).max(1e-300));
    Some(ClusterShape {
        disks: idx.len(),
        area,
        centroid,
        gyration_radius: rg2.sqrt(),
        compactness: area / (2.0 * PI * rg2),
        aspect_ratio: (l1 / l2).sqrt(),
        major_angle: 0.5 * (2.0 * c).atan2(a - b),
    })
}

/// How the grains (disks not of `kind`, matched by id) whose centre in
/// `before` lies within `within` of `centre` moved between `before` and
/// `after`, in mean grain radii of that set.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GrainMotion {
    /// Mean |Δx| / r̄.
    pub displacement: f64,
    /// Mean outward (away from `centre`) component of Δx / r̄: positive
    /// when the grains were pushed apart.
    pub radial: f64,
    pub grains: usize,
}

pub fn grain_motion(
    before: &Scene,
    after: &Scene,
    role: Role,
    centre: Vector2<f64>,
    within: f64,
) -> GrainMotion {
    let a = &after.particles;
    let (in_a, in_b) = (after.has_role(role), before.has_role(role));
    let now: BTreeMap<u32, Vector2<f64>> = (0..a.len())
        .filter(|&i| !in_a[i])
        .map(|i| (a.id[i], a.pos[i]))
        .collect();
    let b = &before.particles;
    let (mut sum, mut out, mut rsum, mut n) = (0.0, 0.0, 0.0, 0usize);
    for (i, &hydrate) in in_b.iter().enumerate() {
        let arm = b.pos[i] - centre;
        if hydrate || arm.norm() > within {
            continue;
        }
        if let Some(q) = now.get(&b.id[i]) {
            let d = q - b.pos[i];
            sum += d.norm();
            if arm.norm() > 0.0 {
                out += d.dot(&arm) / arm.norm();
            }
            rsum += b.radius[i];
            n += 1;
        }
    }
    if n == 0 {
        return GrainMotion::default();
    }
    // Σ|Δx| / Σr = mean |Δx| / mean r.
    GrainMotion {
        displacement: sum / rsum,
        radial: out / rsum,
        grains: n,
    }
}

/// Pressure inside a surface-tensed cluster, Pa: the virial of the disks
/// of `kind` within `radius` of `centre` (Irving–Kirkwood, 2D),
/// P = (1/2A) [Σ m |v − v̄|² + Σ_pairs (x_i − x_j) · F_ij],
/// A = π radius², with F_ij the Mie 7-6 / overlap-spring force on i from j
/// for pairs whose midpoint is inside, and v̄ the cluster's mean velocity.
/// For a round cluster of radius R at rest this is the Laplace pressure
/// γ/R (2D) — what `tests/grow.rs` measures.
pub fn interior_pressure(scene: &Scene, role: Role, centre: Vector2<f64>, radius: f64) -> f64 {
    use crate::engine::mie_7_6::pair_force;
    let p = &scene.particles;
    let Some(st) = scene
        .kind_with_role(role)
        .and_then(|k| scene.surface_tension(k))
    else {
        return 0.0;
    };
    let gamma = st.effective_gamma();
    let cutoff = st.cutoff.unwrap_or(f64::INFINITY);
    let members: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == st.kind).collect();
    let (mut mv, mut m) = (Vector2::zeros(), 0.0);
    for &i in &members {
        mv += p.mass(i) * p.vel[i];
        m += p.mass(i);
    }
    let vbar = if m > 0.0 { mv / m } else { Vector2::zeros() };
    let inside = |q: Vector2<f64>| (q - centre).norm() <= radius;
    let mut kinetic = 0.0;
    for &i in &members {
        if inside(p.pos[i]) {
            kinetic += p.mass(i) * (p.vel[i] - vbar).norm_squared();
        }
    }
    let mut virial = 0.0;
    for (a, &i) in members.iter().enumerate() {
        for &j in &members[a + 1..] {
            if !inside(0.5 * (p.pos[i] + p.pos[j])) {
                continue;
            }
            let d = p.pos[i] - p.pos[j];
            let r = d.norm();
            let sigma = p.radius[i] + p.radius[j];
            if r >= cutoff * sigma {
                continue;
            }
            // pair_force > 0 repels: F_ij = f (x_i − x_j)/r, so r_ij · F_ij = f r.
            let f = pair_force(gamma, sigma, r).0;
            virial += f * r;
        }
    }
    (kinetic + virial) / (2.0 * std::f64::consts::PI * radius * radius)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Kind, KindId, Material, Particles, Settings, WallSet};

    fn scene_of(disks: &[(f64, f64, f64)]) -> Scene {
        let mut p = Particles::default();
        for (k, &(x, y, r)) in disks.iter().enumerate() {
            p.push(
                k as u32,
                Vector2::new(x, y),
                Vector2::zeros(),
                0.0,
                r,
                1.0,
                KindId(0),
            );
        }
        let m = Material {
            kn: 1.0,
            ks: 1.0,
            friction: 0.0,
            density: 1.0,
        };
        Scene::new(
            p,
            vec![Kind::of_role(Role::Hydrate, m)],
            WallSet::rectangle(100.0, 100.0, 1.0, 1.0, 0.0),
            Settings::default(),
            1,
        )
    }

    #[test]
    fn one_disk_is_round_and_fully_compact() {
        let s = cluster_shape(&scene_of(&[(5.0, 5.0, 2.0)]), Role::Hydrate).unwrap();
        assert!((s.compactness - 1.0).abs() < 1e-12);
        assert!((s.aspect_ratio - 1.0).abs() < 1e-12);
        assert!((s.centroid - Vector2::new(5.0, 5.0)).norm() < 1e-12);
    }

    #[test]
    fn a_row_of_disks_is_elongated_along_its_axis() {
        // Ten touching unit disks along a line at 30°.
        let a = 30f64.to_radians();
        let d: Vec<_> = (0..10)
            .map(|k| {
                (
                    20.0 + 2.0 * k as f64 * a.cos(),
                    20.0 + 2.0 * k as f64 * a.sin(),
                    1.0,
                )
            })
            .collect();
        let s = cluster_shape(&scene_of(&d), Role::Hydrate).unwrap();
        assert!((s.major_angle - a).abs() < 1e-9, "{s:?}");
        // Moments: along Σ(2k − 9)²/10 + 1/4 = 33.25, across 1/4.
        assert!((s.aspect_ratio - (33.25f64 / 0.25).sqrt()).abs() < 1e-9);
        // C = 10π / (2π · 33.5).
        assert!((s.compactness - 10.0 / 67.0).abs() < 1e-12);
    }

    #[test]
    fn grains_pushed_outward_read_as_positive_radial_motion() {
        let ring: Vec<(f64, f64, f64)> = (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 6.0;
                (50.0 + 10.0 * a.cos(), 50.0 + 10.0 * a.sin(), 2.0)
            })
            .collect();
        let mut before = scene_of(&ring);
        before.kinds[0].role = Role::Sediment;
        let mut after = before.clone();
        let c = Vector2::new(50.0, 50.0);
        for q in after.particles.pos.iter_mut() {
            *q = c + (*q - c) * 1.05; // every grain 0.5 further out
        }
        let m = grain_motion(&before, &after, Role::Hydrate, c, 20.0);
        assert_eq!(m.grains, 6);
        assert!((m.radial - 0.25).abs() < 1e-12 && (m.displacement - 0.25).abs() < 1e-12);
        let inward = grain_motion(&after, &before, Role::Hydrate, c, 20.0);
        assert!((inward.radial + 0.25).abs() < 1e-12);
    }
}
