//! Average stress of the sample, two ways.
//!
//! *From walls:* σ_xx = (F_left + F_right) / (2H), σ_yy = (F_bottom + F_top) / (2W),
//! σ_xy from the wall shear forces.
//!
//! *From contacts (Love–Weber):* σ_ij = (1/A) Σ_c f_i^c l_j^c, with f^c the
//! contact force on the second body and l^c the branch vector from the first
//! body's centre to the second's (for a wall, from the body centre to the
//! contact on the wall line). A body is a disk, or a whole rigid clump with
//! its centre of mass. Compression is positive. At static equilibrium both
//! agree: the contact sum equals the boundary tractions.

use crate::model::{Axis, Scene};
use nalgebra::{Matrix2, Vector2};

/// Stress tensor from the normal and shear forces on the walls, Pa. Walls
/// are grouped by axis, so the halves of a split shear box add up to their
/// side.
pub fn wall_stress(scene: &Scene) -> Matrix2<f64> {
    // [normal, shear] force sums on the X-axis (side) and Y-axis walls.
    let (mut side, mut platen) = ([0.0; 2], [0.0; 2]);
    for c in &scene.contacts.walls {
        let sums = match scene.walls.walls[c.w as usize].axis {
            Axis::X => &mut side,
            Axis::Y => &mut platen,
        };
        sums[0] += c.fn_;
        sums[1] += c.fs;
    }
    let (w, h) = (scene.walls.width(), scene.walls.height());
    let sxx = side[0] / (2.0 * h);
    let syy = platen[0] / (2.0 * w);
    // Shear tractions (compression-positive sign convention); `fs` is the
    // tangential force on the disk along t = perp(n), n pointing disk → wall.
    let sxy = 0.5 * (platen[1] / (2.0 * w) - side[1] / (2.0 * h));
    Matrix2::new(sxx, sxy, sxy, syy)
}

/// Centre of the body particle `i` belongs to: its clump's centre of mass,
/// or the disk centre.
fn body_centre(scene: &Scene, i: usize) -> Vector2<f64> {
    match scene.particles.clump[i] {
        Some(c) => scene.clumps[c as usize].com,
        None => scene.particles.pos[i],
    }
}

/// Love–Weber average stress from all contact and bond forces, Pa (the
/// hydrate's own Mie attraction between its disks is not included: this is
/// the stress the grains, walls and hydrate–grain contacts carry).
pub fn contact_stress(scene: &Scene) -> Matrix2<f64> {
    let p = &scene.particles;
    let mut s = Matrix2::zeros();
    // Contacts and intact bonds (a bonded pair is not in the contact list:
    // its force is the bond's, with the same sign conventions).
    let pairs = scene.contacts.pairs.iter().map(|c| (c.i, c.j, c.fn_, c.fs));
    let bonds = scene.bonds.iter().map(|b| (b.i, b.j, b.fn_, b.fs));
    for (i, j, fn_, fs) in pairs.chain(bonds) {
        let (i, j) = (i as usize, j as usize);
        let d = p.pos[j] - p.pos[i];
        let n = d / d.norm();
        let l = body_centre(scene, j) - body_centre(scene, i);
        let t = Vector2::new(-n.y, n.x);
        // Force on j is minus the force on i (−F_n n + F_s t).
        let f_on_j = fn_ * n - fs * t;
        s += f_on_j * l.transpose();
    }
    for c in &scene.contacts.walls {
        let i = c.i as usize;
        let wall = &scene.walls.walls[c.w as usize];
        let (coord, e) = match wall.axis {
            Axis::X => (p.pos[i].x, Vector2::new(1.0, 0.0)),
            Axis::Y => (p.pos[i].y, Vector2::new(0.0, 1.0)),
        };
        let gap = (coord - wall.position) * wall.inward();
        let n = -wall.inward() * e; // disk → wall
        let t = Vector2::new(-n.y, n.x);
        let l = p.pos[i] - body_centre(scene, i) + gap * n;
        let f_on_wall = c.fn_ * n - c.fs * t;
        s += f_on_wall * l.transpose();
    }
    let s = s / scene.box_area();
    // Symmetrise: the antisymmetric part is the (zero at equilibrium) couple.
    (s + s.transpose()) * 0.5
}
