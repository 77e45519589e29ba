//! The area the disks of a scene really cover: the sum of their areas less
//! the lenses where two disks overlap and the segments that reach past a
//! wall. Triple overlaps are not corrected (they need overlaps of a large
//! fraction of a radius, which the engine refuses as unstable). This is
//! what a target porosity is checked against, so a sample packed denser
//! than disks can pack shows up as a porosity above its target.

use super::{Axis, Scene};
use std::f64::consts::PI;

/// Area of the lens where two disks of radii `r1`, `r2` with centres `d`
/// apart overlap (0 when they do not; the smaller disk when one contains
/// the other).
pub fn lens_area(r1: f64, r2: f64, d: f64) -> f64 {
    if d >= r1 + r2 {
        return 0.0;
    }
    if d <= (r1 - r2).abs() {
        let r = r1.min(r2);
        return PI * r * r;
    }
    let a1 = ((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1))
        .clamp(-1.0, 1.0)
        .acos();
    let a2 = ((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2))
        .clamp(-1.0, 1.0)
        .acos();
    let k = (-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2);
    r1 * r1 * a1 + r2 * r2 * a2 - 0.5 * k.max(0.0).sqrt()
}

/// Area of the part of a disk of radius `r` beyond a line at distance `h`
/// from its centre (`h` < 0: the centre is beyond the line).
pub fn segment_area(r: f64, h: f64) -> f64 {
    if h >= r {
        return 0.0;
    }
    if h <= -r {
        return PI * r * r;
    }
    r * r * (h / r).acos() - h * (r * r - h * h).sqrt()
}

/// Solid area inside the box: Σ πr² − lenses of the scene's pair contacts
/// − segments past the walls of its wall contacts, m² (per metre depth).
pub fn covered_area(scene: &Scene) -> f64 {
    let p = &scene.particles;
    let mut area = p.solid_area();
    for c in &scene.contacts.pairs {
        let (i, j) = (c.i as usize, c.j as usize);
        area -= lens_area(p.radius[i], p.radius[j], (p.pos[i] - p.pos[j]).norm());
    }
    for c in &scene.contacts.walls {
        let (i, w) = (c.i as usize, &scene.walls.walls[c.w as usize]);
        let along = match w.axis {
            Axis::X => p.pos[i].x,
            Axis::Y => p.pos[i].y,
        };
        area -= segment_area(p.radius[i], (along - w.position) * w.inward());
    }
    area
}

/// Porosity with overlaps subtracted: 1 − covered / box area.
pub fn true_porosity(scene: &Scene) -> f64 {
    1.0 - covered_area(scene) / scene.box_area()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lens_of_equal_disks_matches_the_closed_form() {
        // Two unit disks a distance d apart: 2 acos(d/2) − (d/2)√(4 − d²).
        for d in [0.1, 0.5, 1.0, 1.5, 1.99] {
            let exact = 2.0 * (d / 2.0_f64).acos() - 0.5 * d * (4.0 - d * d).sqrt();
            assert!((lens_area(1.0, 1.0, d) - exact).abs() < 1e-12, "d = {d}");
        }
        assert_eq!(lens_area(1.0, 2.0, 3.0), 0.0);
        assert!((lens_area(1.0, 3.0, 1.0) - PI).abs() < 1e-15);
    }

    #[test]
    fn segments_cover_half_and_whole() {
        assert!((segment_area(2.0, 0.0) - 2.0 * PI).abs() < 1e-12);
        assert_eq!(segment_area(2.0, 2.0), 0.0);
        assert!((segment_area(2.0, -2.0) - 4.0 * PI).abs() < 1e-12);
        // A thin cap: area ≈ (4/3)√(2r) δ^{3/2} for depth δ ≪ r.
        let (r, delta): (f64, f64) = (1.0, 1e-4);
        let approx = 4.0 / 3.0 * (2.0 * r).sqrt() * delta.powf(1.5);
        assert!((segment_area(r, r - delta) / approx - 1.0).abs() < 1e-3);
    }
}
