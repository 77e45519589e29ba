//! The periodic boundary along x (`model::PeriodicX`) in the loop: after
//! motion every disk is mapped back into the strip; the Mie pass builds its
//! list across the boundary and takes the nearest image of each pair
//! (`mie_pass`); the contact pass ignores the box's left and right walls
//! (`contact_pass::detect`).

use super::fixes::FixSlots;
use crate::model::{PeriodicX, Scene};

impl FixSlots for PeriodicX {
    fn after_motion(&self, scene: &mut Scene) {
        for p in scene.particles.pos.iter_mut() {
            p.x = self.wrap(p.x);
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::model::PeriodicX;

    #[test]
    fn wrap_maps_into_the_strip_and_nearest_takes_the_short_way() {
        let p = PeriodicX {
            lo: -1.0,
            length: 4.0,
        };
        for (x, want) in [
            (-1.0, -1.0),
            (2.5, 2.5),
            (3.0, -1.0),
            (3.5, -0.5),
            (-1.5, 2.5),
        ] {
            assert_eq!(p.wrap(x), want, "wrap({x})");
        }
        // Just below lo: rem_euclid rounds up to the period; the wrap
        // stays inside the strip.
        let w = p.wrap(-1.0 - 1e-17);
        assert!((-1.0..3.0).contains(&w), "{w}");
        for (dx, want) in [
            (0.5, 0.5),
            (3.5, -0.5),
            (-3.5, 0.5),
            (-1.9, -1.9),
            (1.9, 1.9),
        ] {
            assert!((p.nearest(dx) - want).abs() < 1e-15, "nearest({dx})");
        }
    }
}
