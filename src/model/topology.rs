//! Matter that changes: particles inserted, split and removed as model
//! operations, with ids that are never reused and the contact history,
//! bonds and clumps remapped to the new indices.
//!
//! Indices are positions in the struct-of-arrays `Particles`; ids are the
//! stable identities (`Particles::id`). Contacts and bonds are keyed by
//! index pairs and kept sorted, and every operation here keeps them sorted:
//! a split puts its first child in the parent's slot and appends the
//! others, a removal compacts the arrays in order (a monotone remap).

use super::{KindId, Scene};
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
    pub kind: KindId,
}

impl Scene {
    /// Hand out the next id: `Scene::next_id`, the high-water mark kept in
    /// the checkpoint, so an id retired by a split or a removal never
    /// comes back.
    fn take_id(&mut self) -> u32 {
        let id = self.next_id.max(self.particles.next_id());
        self.next_id = id + 1;
        id
    }

    /// Append a particle; returns its index.
    pub fn insert_particle(&mut self, n: NewParticle) -> Result<usize> {
        if !(n.radius > 0.0 && n.radius.is_finite()) {
            bail!(
                "insert: radius {} must be a positive finite number",
                n.radius
            );
        }
        if n.kind.index() >= self.kinds.len() {
            bail!(
                "insert: kind {} does not exist ({} kinds)",
                n.kind.0,
                self.kinds.len()
            );
        }
        // A disk of a kind must have a law with its own kind and with every
        // kind present: never a silent default. (Only when the table lacks
        // a pair with this kind is the scene scanned for the kinds present.)
        let complete = (0..self.kinds.len() as u32)
            .all(|k| self.interactions.law(n.kind, KindId(k)).is_some());
        if !complete {
            let mut kinds = self.kinds_present();
            kinds.push(n.kind);
            kinds.sort();
            kinds.dedup();
            for &other in &kinds {
                if self.interactions.law(n.kind, other).is_none() {
                    let (a, b) = (n.kind.min(other), n.kind.max(other));
                    bail!(
                        "insert: a {} disk has no interaction law with {} disks: add the pair ({}, {}) to the scene's interaction table first",
                        self.kind_name(n.kind),
                        self.kind_name(other),
                        self.kind_name(a),
                        self.kind_name(b)
                    );
                }
            }
        }
        let id = self.take_id();
        self.particles
            .push(id, n.pos, n.vel, n.omega, n.radius, n.density, n.kind);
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
        Ok(self.split_disks(&[(i, angle)])?[0])
    }

    /// Split several disks at once (each as `split_disk`, in the order
    /// given): the contact history is filtered once for all parents, so a
    /// step with many splits costs one pass over the contacts, not one per
    /// split.
    pub fn split_disks(&mut self, parents: &[(usize, f64)]) -> Result<Vec<[usize; 3]>> {
        let n = self.particles.len();
        let mut parent = vec![false; n];
        for &(i, _) in parents {
            let p = &self.particles;
            if i >= n {
                bail!("split: no particle at index {i} ({n} particles)");
            }
            if p.clump[i].is_some() || p.fixed[i] {
                bail!(
                    "split: particle {} is a clump member or fixed and cannot be split",
                    p.id[i]
                );
            }
            if parent[i] {
                bail!("split: index {i} given twice");
            }
            parent[i] = true;
        }
        // Drop the parents' history before any index moves.
        let gone = |k: u32| parent[k as usize];
        self.contacts.pairs.retain(|k| !gone(k.i) && !gone(k.j));
        self.contacts.walls.retain(|k| !gone(k.i));
        self.bonds.retain(|b| !gone(b.i) && !gone(b.j));
        let mut out = Vec::with_capacity(parents.len());
        for &(i, angle) in parents {
            let p = &self.particles;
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
                kind: p.kind[i],
            };
            let id0 = self.take_id();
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
            out.push([i, j, k]);
        }
        Ok(out)
    }

    /// Remove the particles at `indices` (any order, no duplicates); the
    /// rest keep their order and ids (the removed ids are never handed out
    /// again: `next_id` stays), and contacts, bonds and clump member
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
        compact!(id, pos, vel, rot, omega, radius, density, kind, fixed, clump);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{
        Kind, Material, PairContact, PairLaw, Particles, Role, Settings, WallContact, WallSet,
    };

    fn scene(n: usize) -> Scene {
        let mut p = Particles::default();
        for k in 0..n {
            let pos = Vector2::new(1.0 + 2.0 * k as f64, 1.0);
            p.push(
                k as u32 * 10,
                pos,
                Vector2::new(0.5, -0.25),
                0.3,
                1.0,
                900.0,
                KindId(0),
            );
        }
        let m = Material {
            kn: 1.0,
            ks: 1.0,
            friction: 0.0,
            density: 900.0,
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
    fn inserting_a_disk_of_a_kind_without_laws_is_refused_naming_both_kinds() {
        let mut p = Particles::default();
        p.push(
            0,
            Vector2::new(0.5, 0.5),
            Vector2::zeros(),
            0.0,
            0.1,
            1000.0,
            KindId(0),
        );
        let mat = Material {
            kn: 1e6,
            ks: 1e6,
            friction: 0.5,
            density: 1000.0,
        };
        let mut s = Scene::new(
            p,
            vec![Kind::of_role(Role::Sediment, mat.clone())],
            WallSet::rectangle(1.0, 1.0, 1e6, 1e6, 0.5),
            Settings::default(),
            1,
        );
        let hydrate = NewParticle {
            pos: Vector2::new(0.2, 0.2),
            vel: Vector2::zeros(),
            omega: 0.0,
            radius: 0.05,
            density: 920.0,
            kind: KindId(7),
        };
        let e = s.insert_particle(hydrate.clone()).unwrap_err().to_string();
        assert!(e.contains("kind 7 does not exist"), "{e}");
        let kind = s.add_kind(Kind::of_role(Role::Hydrate, mat)).unwrap();
        assert!(s.add_kind(s.kinds[1].clone()).is_err(), "names are unique");
        let hydrate = NewParticle { kind, ..hydrate };
        let e = s.insert_particle(hydrate.clone()).unwrap_err().to_string();
        assert!(e.contains("(sediment, hydrate)"), "{e}");
        assert_eq!(s.particles.len(), 1, "nothing was inserted");
        let linear = PairLaw::linear_between(&s.kinds[0], &s.kinds[1]);
        s.set_law(KindId(0), kind, linear).unwrap();
        let e = s.insert_particle(hydrate.clone()).unwrap_err().to_string();
        assert!(e.contains("(hydrate, hydrate)"), "{e}");
        s.set_law(kind, kind, PairLaw::None(crate::engine::laws::PassThrough))
            .unwrap();
        assert!(s.insert_particle(hydrate).is_ok());
    }

    #[test]
    fn a_split_keeps_the_children_inside_the_parent_and_apart() {
        let mut s = scene(3);
        s.contacts.pairs = vec![
            PairContact {
                i: 0,
                j: 1,
                fs: 1.0,
                fn_: 1.0,
            },
            PairContact {
                i: 1,
                j: 2,
                fs: 2.0,
                fn_: 2.0,
            },
        ];
        s.contacts.walls = vec![WallContact {
            i: 1,
            w: 2,
            fs: 0.0,
            fn_: 1.0,
        }];
        let before: Vec<u32> = s.particles.id.clone();
        let (c, r) = (s.particles.pos[1], s.particles.radius[1]);
        let kids = s.split_disk(1, 0.7).unwrap();
        assert_eq!(kids, [1, 3, 4]);
        let p = &s.particles;
        let rc = child_radius_ratio(3) * r;
        for &k in &kids {
            assert!(
                (p.pos[k] - c).norm() + p.radius[k] <= r * (1.0 + 1e-12),
                "inside the parent"
            );
            assert_eq!(p.vel[k], Vector2::new(0.5, -0.25));
            assert_eq!(p.omega[k], 0.3);
            assert!((p.radius[k] - rc).abs() < 1e-15);
        }
        for a in 0..3 {
            for b in a + 1..3 {
                let d = (p.pos[kids[a]] - p.pos[kids[b]]).norm();
                assert!(
                    d >= 2.0 * rc * (1.0 - 1e-12),
                    "children apart: {d} vs {}",
                    2.0 * rc
                );
            }
        }
        // Area lost: exactly 1 − 3 ρ² of the parent (p2-f5: 35.4 %).
        let lost = 1.0 - 3.0 * rc * rc / (r * r);
        assert!((lost - (1.0 - 3.0 * child_radius_ratio(3).powi(2))).abs() < 1e-12);
        assert!((lost - 0.353_9).abs() < 1e-4);
        // New ids, above every id the scene held; none reused.
        for &k in &kids {
            assert!(!before.contains(&p.id[k]));
            assert!(p.id[k] > *before.iter().max().unwrap());
        }
        // The parent's contacts are gone, the others untouched.
        assert!(s.contacts.pairs.is_empty());
        assert!(s.contacts.walls.is_empty());
        // Splitting again never hands out an id twice.
        s.split_disk(0, 0.1).unwrap();
        let mut ids = s.particles.id.clone();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), s.particles.len());
    }

    #[test]
    fn removal_compacts_in_order_and_remaps_contacts() {
        let mut s = scene(5);
        s.contacts.pairs = vec![
            PairContact {
                i: 0,
                j: 3,
                fs: 1.0,
                fn_: 1.0,
            },
            PairContact {
                i: 1,
                j: 2,
                fs: 2.0,
                fn_: 2.0,
            },
            PairContact {
                i: 3,
                j: 4,
                fs: 3.0,
                fn_: 3.0,
            },
        ];
        s.remove_particles(&[2, 0]).unwrap();
        assert_eq!(s.particles.id, vec![10, 30, 40]);
        assert_eq!(s.contacts.pairs.len(), 1);
        let c = s.contacts.pairs[0];
        assert_eq!((c.i, c.j, c.fs), (1, 2, 3.0));
        // Remove the largest id (40): it is never handed out again.
        s.remove_particles(&[2]).unwrap();
        let i = s.split_disk(0, 0.0).unwrap()[0];
        assert!(s.particles.id[i] > 40);
        assert!(s.remove_particles(&[1, 1]).is_err());
        assert!(s.remove_particles(&[7]).is_err());
    }
}
