//! The interaction table: the law between each pair of kinds, with that
//! law's parameters. It lives in the scene (and so in every checkpoint), so
//! a checkpoint says itself how its particles interact. A pair of kinds
//! present in a scene without an entry is an error — when a particle of a
//! new kind is inserted, when the table is edited, before a stage steps and
//! before a checkpoint is written — never a silent default.
//!
//! The laws (each one engine file with its parameters and `impl Law`):
//! `LinearContact` (springs + Coulomb friction, `engine::contact_linear`),
//! `Mie76` (Mie 7-6 attraction with the 4× overlap spring,
//! `engine::mie_7_6`, between disks of one kind), `None` (the pair passes
//! through). Bonds are made per contact by the `bond` stage, with the
//! pair's linear springs as defaults, and override its law while intact.

use super::{Kind, KindId, SurfaceTension};
use crate::engine::contact_linear::LinearContact;
use crate::engine::laws::{Law, Pass, PassThrough};
use crate::engine::mie_7_6::MieLaw;
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

macro_rules! laws {
    ($($variant:ident($ty:ty),)*) => {
        /// The law of one pair of kinds, with its parameters.
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        pub enum PairLaw {
            $($variant($ty)),*
        }

        impl PairLaw {
            /// The law's answers (`engine::laws::Law`).
            pub fn law(&self) -> &dyn Law {
                match self {
                    $(PairLaw::$variant(l) => l),*
                }
            }

            /// `Law::contact_forces`, dispatched without a virtual call
            /// (the contact pass calls it per touching pair).
            #[inline(always)]
            pub fn contact_forces(&self, overlap: f64, vt: f64, dt: f64, fs_old: f64) -> (f64, f64) {
                match self {
                    $(PairLaw::$variant(l) => l.contact_forces(overlap, vt, dt, fs_old)),*
                }
            }

            /// `Law::timestep_stiffness`, dispatched without a virtual
            /// call (the time step estimate calls it per disk and step).
            #[inline(always)]
            pub fn timestep_stiffness(&self, own: &crate::model::Material, r: f64, r_partner: f64) -> f64 {
                match self {
                    $(PairLaw::$variant(l) => l.timestep_stiffness(own, r, r_partner)),*
                }
            }
        }
    };
}

laws! {
    LinearContact(LinearContact),
    Mie76(MieLaw),
    None(PassThrough),
}

impl PairLaw {
    pub fn name(&self) -> &'static str {
        self.law().name()
    }

    /// The linear contact of two kinds: their own springs in series.
    pub fn linear_between(a: &Kind, b: &Kind) -> Self {
        PairLaw::LinearContact(LinearContact::between(&a.material, &b.material))
    }
}

/// One entry: the law between kinds `a` ≤ `b`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interaction {
    pub a: KindId,
    pub b: KindId,
    pub law: PairLaw,
}

/// Entries sorted by (a, b), a ≤ b, at most one per pair.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InteractionTable {
    pub entries: Vec<Interaction>,
}

fn ordered(a: KindId, b: KindId) -> (KindId, KindId) {
    if a <= b {
        (a, b)
    } else {
        (b, a)
    }
}

/// The kind of an id, or an error naming the id.
fn kind_at(kinds: &[Kind], k: KindId) -> Result<&Kind> {
    match kinds.get(k.index()) {
        Some(kind) => Ok(kind),
        None => bail!(
            "the interaction table names kind {} but the scene has {} kinds",
            k.0,
            kinds.len()
        ),
    }
}

impl InteractionTable {
    /// Linear contact between every pair of `kinds` (their springs in series).
    pub fn linear_between(kinds: &[Kind]) -> Self {
        let mut t = InteractionTable::default();
        for (a, ka) in kinds.iter().enumerate() {
            for (b, kb) in kinds.iter().enumerate().skip(a) {
                t.put(
                    KindId(a as u32),
                    KindId(b as u32),
                    PairLaw::linear_between(ka, kb),
                );
            }
        }
        t
    }

    pub fn law(&self, a: KindId, b: KindId) -> Option<&PairLaw> {
        let (a, b) = ordered(a, b);
        self.entries
            .iter()
            .find(|e| e.a == a && e.b == b)
            .map(|e| &e.law)
    }

    /// Set (or replace) the law of a pair after validating it against the
    /// two kinds (`Law::validate`); the entries stay sorted.
    pub fn set(&mut self, kinds: &[Kind], a: KindId, b: KindId, law: PairLaw) -> Result<()> {
        law.law()
            .validate(kind_at(kinds, a)?, kind_at(kinds, b)?, a == b)?;
        self.put(a, b, law);
        Ok(())
    }

    /// Set a law without validating it (the legacy reader, which keeps
    /// what an old checkpoint held; `check` refuses it before a stage).
    pub(crate) fn insert_unchecked(&mut self, a: KindId, b: KindId, law: PairLaw) {
        self.put(a, b, law)
    }

    fn put(&mut self, a: KindId, b: KindId, law: PairLaw) {
        let (a, b) = ordered(a, b);
        match self.entries.iter_mut().find(|e| e.a == a && e.b == b) {
            Some(e) => e.law = law,
            None => {
                self.entries.push(Interaction { a, b, law });
                self.entries.sort_by_key(|e| (e.a, e.b));
            }
        }
    }

    /// Every pair of the kinds present has an entry, and every entry names
    /// kinds of the scene and is valid for them.
    pub fn check(&self, kinds: &[Kind], present: &[KindId]) -> Result<()> {
        for (k, &a) in present.iter().enumerate() {
            for &b in &present[k..] {
                if self.law(a, b).is_none() {
                    let (ka, kb) = (kind_at(kinds, a)?, kind_at(kinds, b)?);
                    bail!(
                        "no interaction law for the pair ({}, {}): the scene's interaction table needs an entry (linear contact, Mie 7-6 or none)",
                        ka.name,
                        kb.name
                    );
                }
            }
        }
        for e in &self.entries {
            e.law
                .law()
                .validate(kind_at(kinds, e.a)?, kind_at(kinds, e.b)?, e.a == e.b)?;
        }
        Ok(())
    }

    /// The surface-tensed kinds (Mie 7-6 entries), in kind order.
    pub fn surface_tensions(&self) -> Vec<SurfaceTension> {
        self.entries
            .iter()
            .filter_map(|e| match &e.law {
                PairLaw::Mie76(m) if e.a == e.b => Some(SurfaceTension {
                    kind: e.a,
                    gamma: m.gamma,
                    correction: m.correction,
                    cutoff: m.cutoff,
                }),
                _ => None,
            })
            .collect()
    }

    /// `contact[a · n + b]` for `n` kinds: the law of kinds a, b if the
    /// contact pass computes it (`Law::pass`), else `None`.
    pub fn contact_matrix(&self, n: usize) -> Vec<Option<PairLaw>> {
        let mut m = vec![None; n * n];
        for e in &self.entries {
            if e.law.law().pass() == Pass::Contact {
                let (a, b) = (e.a.index(), e.b.index());
                if a < n && b < n {
                    m[a * n + b] = Some(e.law.clone());
                    m[b * n + a] = Some(e.law.clone());
                }
            }
        }
        m
    }
}

impl SurfaceTension {
    /// The law's parameters.
    pub fn mie(&self) -> MieLaw {
        MieLaw {
            gamma: self.gamma,
            correction: self.correction,
            cutoff: self.cutoff,
        }
    }

    /// The table entry of this surface tension.
    pub fn law(&self) -> PairLaw {
        PairLaw::Mie76(self.mie())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Material, Role};

    fn kinds() -> Vec<Kind> {
        let m = |kn: f64| Material {
            kn,
            ks: kn,
            friction: 0.5,
            density: 2650.0,
        };
        vec![
            Kind::of_role(Role::Sediment, m(1e8)),
            Kind::of_role(Role::Hydrate, m(2e7)),
            Kind::of_role(Role::Methane, m(1e6)),
        ]
    }

    #[test]
    fn a_missing_pair_is_named_and_mie_needs_one_kind() {
        let k = kinds();
        let (sed, hyd, met) = (KindId(0), KindId(1), KindId(2));
        let mut t = InteractionTable::linear_between(&k[..1]);
        assert!(t.check(&k, &[sed]).is_ok());
        let e = t.check(&k, &[sed, hyd]).unwrap_err().to_string();
        assert!(e.contains("(sediment, hydrate)"), "{e}");
        let mie = PairLaw::Mie76(MieLaw {
            gamma: 0.078,
            correction: 0.63,
            cutoff: Some(3.0),
        });
        t.set(&k, hyd, hyd, mie.clone()).unwrap();
        t.set(&k, hyd, sed, PairLaw::linear_between(&k[1], &k[0]))
            .unwrap();
        assert!(t.check(&k, &[sed, hyd]).is_ok());
        // The pair's springs are the two kinds' in series.
        match t.law(sed, hyd) {
            Some(PairLaw::LinearContact(l)) => assert_eq!(l.kn, 1e8 * 2e7 / (1e8 + 2e7)),
            other => panic!("{other:?}"),
        }
        assert_eq!(t.surface_tensions().len(), 1);
        let lin = t.contact_matrix(3);
        assert!(lin[1].is_some() && lin[3].is_some() && lin[4].is_none());
        // Editing the table validates the entry against its kinds.
        let e = t.set(&k, hyd, met, mie).unwrap_err().to_string();
        assert!(e.contains("different kinds (hydrate, methane)"), "{e}");
        let bad = PairLaw::LinearContact(LinearContact {
            kn: -1.0,
            ks: 1.0,
            friction: 0.1,
        });
        let e = t.set(&k, sed, sed, bad).unwrap_err().to_string();
        assert!(e.contains("(sediment, sediment)"), "{e}");
        let e = t
            .set(&k, sed, KindId(7), PairLaw::None(PassThrough))
            .unwrap_err()
            .to_string();
        assert!(e.contains("kind 7"), "{e}");
    }
}
