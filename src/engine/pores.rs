//! Pores of a packing as empty circles: the clearance of a point is its
//! distance to the nearest grain surface or wall; a pore's size is the
//! largest clearance in it (its inscribed circle). Used to place hydrate
//! nuclei (grow stage) "in the mid of the pore" (thesis p1 §2.2.1); part
//! of the simulation, so it lives in a hashed module (see `code_fingerprint`).

use crate::model::{walls, Scene};
use nalgebra::Vector2;

/// Distance from `q` to the nearest surface of a disk (other than those
/// `skip` says) or box wall, m; negative inside a disk.
pub fn clearance(scene: &Scene, q: Vector2<f64>, skip: impl Fn(usize) -> bool) -> f64 {
    let p = &scene.particles;
    let w = &scene.walls.walls;
    let mut c = (q.x - w[walls::LEFT].position)
        .min(w[walls::RIGHT].position - q.x)
        .min(q.y - w[walls::BOTTOM].position)
        .min(w[walls::TOP].position - q.y);
    for i in 0..p.len() {
        if !skip(i) {
            c = c.min((p.pos[i] - q).norm() - p.radius[i]);
        }
    }
    c
}

/// The centre and radius of the largest empty circle whose centre lies
/// within `search` of `target`: a grid of spacing `search / 20` over the
/// search square, then two finer grids around the best point so far
/// (resolution ≈ search/4000; ties go to the first point in row order).
/// Only disks `skip` rejects count as obstacles.
pub fn largest_pore_near(
    scene: &Scene,
    target: Vector2<f64>,
    search: f64,
    skip: impl Fn(usize) -> bool + Copy,
) -> (Vector2<f64>, f64) {
    // Obstacles that can matter: disks within reach of the search square.
    let p = &scene.particles;
    let near: Vec<usize> = (0..p.len())
        .filter(|&i| !skip(i) && (p.pos[i] - target).norm() - p.radius[i] < 3.0 * search)
        .collect();
    let local = |q: Vector2<f64>| {
        let w = &scene.walls.walls;
        let mut c = (q.x - w[walls::LEFT].position)
            .min(w[walls::RIGHT].position - q.x)
            .min(q.y - w[walls::BOTTOM].position)
            .min(w[walls::TOP].position - q.y);
        for &i in &near {
            c = c.min((p.pos[i] - q).norm() - p.radius[i]);
        }
        c
    };
    let mut best = (target, local(target));
    let scan = |centre: Vector2<f64>, half: f64, n: i32, best: &mut (Vector2<f64>, f64)| {
        let h = half / n as f64;
        for a in -n..=n {
            for b in -n..=n {
                let q = centre + Vector2::new(b as f64 * h, a as f64 * h);
                if (q - target).norm() > search {
                    continue;
                }
                let c = local(q);
                if c > best.1 {
                    *best = (q, c);
                }
            }
        }
    };
    scan(target, search, 20, &mut best);
    for level in 1..3 {
        let at = best.0;
        scan(
            at,
            search / 20f64.powi(level) * 2.0f64.powi(level - 1),
            10,
            &mut best,
        );
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Kind, KindId, Material, Particles, Role, Scene, Settings, WallSet};

    #[test]
    fn the_pore_between_three_touching_disks_is_their_inscribed_circle() {
        // Three disks of radius 1 touching each other: the empty circle
        // between them has radius 2/√3 − 1 = 0.1547 at their centroid.
        let mut p = Particles::default();
        let c = [(0.0, 0.0), (2.0, 0.0), (1.0, 3f64.sqrt())];
        for (k, &(x, y)) in c.iter().enumerate() {
            p.push(
                k as u32,
                Vector2::new(x + 5.0, y + 5.0),
                Vector2::zeros(),
                0.0,
                1.0,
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
        let s = Scene::new(
            p,
            vec![Kind::of_role(Role::Sediment, m)],
            WallSet::rectangle(12.0, 12.0, 1.0, 1.0, 0.0),
            Settings::default(),
            1,
        );
        let centroid = Vector2::new(6.0, 5.0 + 3f64.sqrt() / 3.0);
        let (q, r) = largest_pore_near(&s, centroid + Vector2::new(0.05, 0.02), 0.3, |_| false);
        assert!((r - (2.0 / 3f64.sqrt() - 1.0)).abs() < 2e-4, "r = {r}");
        assert!((q - centroid).norm() < 3e-3);
        assert!((clearance(&s, q, |_| false) - r).abs() < 1e-12);
    }
}
