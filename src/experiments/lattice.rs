//! Close-packed (triangular) lattice in axial coordinates: site (q, r) sits
//! at q·a₁ + r·a₂ with a₁ = (d, 0), a₂ = (d/2, −√3 d/2), so rows r ≥ 1 lie
//! below the row r = 0.

use nalgebra::Vector2;

/// Position of site (q, r) for spacing `d` (the disk diameter).
pub fn site(q: i32, r: i32, d: f64) -> Vector2<f64> {
    Vector2::new(
        d * (q as f64 + 0.5 * r as f64),
        -d * 3f64.sqrt() / 2.0 * r as f64,
    )
}

/// Number of neighbour steps between the origin and site (q, r).
pub fn hex_distance(q: i32, r: i32) -> i32 {
    (q.abs() + r.abs() + (q + r).abs()) / 2
}

/// Sites of the half plane below the origin (r ≥ 1) within `shells`
/// neighbour steps of it, in (r, q) order, with their shell number.
pub fn half_plane_shells(shells: i32) -> Vec<(i32, i32, i32)> {
    let mut out = Vec::new();
    for r in 1..=shells {
        for q in -2 * shells..=2 * shells {
            let k = hex_distance(q, r);
            if k <= shells {
                out.push((q, r, k));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_shell_is_the_two_touching_disks() {
        let s = half_plane_shells(1);
        assert_eq!(s.len(), 2);
        for (q, r, _) in s {
            assert!((site(q, r, 0.5).norm() - 0.5).abs() < 1e-15);
        }
    }

    #[test]
    fn neighbours_are_one_diameter_apart() {
        for (q, r) in [(1, 0), (0, 1), (-1, 1), (-1, 0), (0, -1), (1, -1)] {
            assert_eq!(hex_distance(q, r), 1);
            assert!((site(q, r, 2.0).norm() - 2.0).abs() < 1e-14);
        }
    }
}
