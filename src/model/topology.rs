//! Matter that changes: particles inserted, split and removed as model
//! operations, with ids that are never reused and the contact history,
//! bonds and clumps remapped to the new indices.
//!
//! Indices are positions in the struct-of-arrays `Particles`; ids are the
//! stable identities (`Particles::id`). Contacts and bonds are keyed by
//! index pairs and kept sorted, and every operation here keeps them sorted:
//! a split puts its first child in the parent's slot and appends the
//! others, a removal compacts the arrays in order (a monotone remap).

use super::{ParticleKind, Scene};
use anyhow::{bail, Result};
use nalgebra::Vector2;
use std::f64::consts::PI;

/// Radius of n equal circles packed in a unit circle (densest known
/// packings, Graham et al. 1998 / Packomania): rings for n = 2..6 and
/// 1 + 7 for n = 8, hexagonal with a centre for n = 7; n = 9, 10 tabulated.
/// For three children (thesis p2 fig. 5) it is sin 60° / (1 + sin 60°) =
/// 0.4641, and the children fill 1 − 3·0.4641² = 64.6 % of the parent.
pub fn child_radius_ratio(n: u32) -> f64 {
    let ring = |k: f64| (PI / k).sin() / (1.0 + (PI / k).sin());
    match n {
        1 => 1.0,
        2..=6 => ring(n as f64),
        7 => 1.0 / 3.0,
        8 => ring(7.0),
        9 => 0.276_768_653_914_155,
        10 => 0.262_258_924_190_165,
        _ => f64::NAN,
    }
}

/// A disk to insert.
#[derive(Clone, Debug)]
pub struct NewParticle {
    pub pos: Vector2<f64>,
    pub vel: Vector2<f64>,
    pub omega: f64,
    pub radius: f64,
    pub density: f64,
    pub material: u32,
    pub kind: ParticleKind,
}

impl Scene {
    /// The next id: one past the largest id the scene holds. Ids are handed
    /// out in increasing order, so an id retired by a split (always below a
    /// child's) never comes back. Limitation: removing the particle that
    /// holds the largest id would let that id return — format 1 keeps no
    /// high-water mark; decay (the first stage that removes) must add one.
    pub fn next_particle_id(&self) -> u32 {
        self.particles.next_id()
    }

    /// Append a particle; returns its index.
    pub fn insert_particle(&mut self, n: NewParticle) -> Result<usize> {
        if !(n.radius > 0.0 && n.radius.is_finite()) {
            bail!(
                "insert: radius {} must be a positive finite number",
                n.radius
            );
        }
        if n.material as usize >= self.materials.len() {
            bail!(
                "insert: material {} does not exist ({} materials)",
                n.material,
                self.materials.len()
            );
        }
        let id = self.next_particle_id();
        self.particles.push(
            id, n.pos, n.vel, n.omega, n.radius, n.density, n.material, n.kind,
        );
        Ok(self.particles.len() - 1)
    }

    /// Replace disk `i` by three children inside its circle (thesis p2
    /// §2.5, fig. 5): radius 0.4641 r, centres at r − r_c from the parent's
    /// centre at `angle`, `angle` + 120°, `angle` + 240°, each with the
    /// parent's velocity and spin, kind, material and density. The first
    /// child takes the parent's slot, the other two are appended; all three
    /// get new ids. The parent's contacts are dropped (the children start
    /// without shear history: each is smaller than the parent, so a contact
    /// of the parent is not a contact of any one child).
    /// Returns the three children's indices.
    pub fn split_disk(&mut self, i: usize, angle: f64) -> Result<[usize; 3]> {
        let p = &self.particles;
        if i >= p.len() {
            bail!("split: no particle at index {i} ({} particles)", p.len());
        }
        if p.clump[i].is_some() || p.fixed[i] {
            bail!(
                "split: particle {} is a clump member or fixed and cannot be split",
                p.id[i]
            );
        }
        let (c, r) = (p.pos[i], p.radius[i]);
        let rc = child_radius_ratio(3) * r;
        let at = |k: usize| {
            let a = angle + k as f64 * (2.0 * PI / 3.0);
            c + (r - rc) * Vector2::new(a.cos(), a.sin())
        };
        let template = NewParticle {
            pos: c,
            vel: p.vel[i],
            omega: p.omega[i],
            radius: rc,
            density: p.density[i],
            material: p.material[i],
            kind: p.kind[i],
        };
        // Drop the parent's history before any index moves.
        let iu = i as u32;
        self.contacts.pairs.retain(|k| k.i != iu && k.j != iu);
        self.contacts.walls.retain(|k| k.i != iu);
        self.bonds.retain(|b| b.i != iu && b.j != iu);
        let id0 = self.next_particle_id();
        let p = &mut self.particles;
        p.id[i] = id0;
        p.pos[i] = at(0);
        p.radius[i] = rc;
        p.rot[i] = 0.0;
        let j = self.insert_particle(NewParticle {
            pos: at(1),
            ..template.clone()
        })?;
        let k = self.insert_particle(NewParticle {
            pos: at(2),
            ..template
        })?;
        Ok([i, j, k])
    }

    /// Remove the particles at `indices` (any order, no duplicates); the
    /// rest keep their order and ids, and contacts, bonds and clump member
    /// lists are remapped to the new indices. Contacts and bonds of a
    /// removed particle go with it. Clump members cannot be removed.
    pub fn remove_particles(&mut self, indices: &[usize]) -> Result<()> {
        let n = self.particles.len();
        let mut gone = vec![false; n];
        for &i in indices {
            if i >= n {
                bail!("remove: no particle at index {i} ({n} particles)");
            }
            if gone[i] {
                bail!("remove: index {i} given twice");
            }
            if self.particles.clump[i].is_some() {
                bail!(
                    "remove: particle {} is a clump member",
                    self.particles.id[i]
                );
            }
            gone[i] = true;
        }
        // New index of every kept particle (u32::MAX = removed).
        let mut map = vec![u32::MAX; n];
        let mut next = 0u32;
        for i in 0..n {
            if !gone[i] {
                map[i] = next;
                next += 1;
            }
        }
        let keep = |i: &usize| !gone[*i];
        let p = &mut self.particles;
        macro_rules! compact {
            ($($f:ident),*) => {$(
                p.$f = std::mem::take(&mut p.$f)
                    .into_iter()
                    .enumerate()
                    .filter(|(i, _)| keep(i))
                    .map(|(_, v)| v)
                    .collect();
            )*};
        }
        compact!(id, pos, vel, rot, omega, radius, density, material, kind, fixed, clump);
        let m = |i: u32| map[i as usize];
        self.contacts
            .pairs
            .retain(|k| m(k.i) != u32::MAX && m(k.j) != u32::MAX);
        for k in self.contacts.pairs.iter_mut() {
            (k.i, k.j) = (m(k.i), m(k.j));
        }
        self.contacts.walls.retain(|k| m(k.i) != u32::MAX);
        for k in self.contacts.walls.iter_mut() {
            k.i = m(k.i);
        }
        self.bonds
            .retain(|b| m(b.i) != u32::MAX && m(b.j) != u32::MAX);
        for b in self.bonds.iter_mut() {
            (b.i, b.j) = (m(b.i), m(b.j));
        }
        for c in self.clumps.iter_mut() {
            for x in c.members.iter_mut() {
                *x = m(*x);
            }
        }
        Ok(())
    }
}
