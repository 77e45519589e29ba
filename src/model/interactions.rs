//! The interaction table: which law acts between two kinds of particle.
//! It lives in the scene (and so in every checkpoint), so a checkpoint says
//! itself how its particles interact. A pair of kinds present in a scene
//! without an entry is an error when the scene is checked (before a stage
//! steps and before a checkpoint is written), never a silent default.
//!
//! Laws (each in its own engine file): `LinearContact` (springs + Coulomb
//! friction, `engine::contact_linear`), `Mie76` (Mie 7-6 attraction with
//! the 4× overlap spring, `engine::mie_7_6`, between disks of one kind),
//! `None` (the pair passes through). Bonds are made per contact by the
//! `bond` stage and override the pair's law while intact.

use super::{ParticleKind, SurfaceTension};
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

/// Every kind, in index order: the one list the engine sizes its per-kind
/// tables by (kinds are still this enum, not data — issue 17, item 1).
pub const KINDS: [ParticleKind; 3] = [
    ParticleKind::Sediment,
    ParticleKind::Hydrate,
    ParticleKind::Methane,
];

/// The law of one pair of kinds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum PairLaw {
    LinearContact,
    /// Mie 7-6 surface tension (only between disks of one kind).
    Mie76 {
        /// Input surface energy γ, J/m².
        gamma: f64,
        /// Correction on γ; the law uses γ · correction.
        correction: f64,
        /// Cutoff in σ; `None` = every pair.
        cutoff: Option<f64>,
    },
    None,
}

impl PairLaw {
    pub fn name(&self) -> &'static str {
        match self {
            PairLaw::LinearContact => "linear contact",
            PairLaw::Mie76 { .. } => "Mie 7-6",
            PairLaw::None => "none",
        }
    }
}

/// One entry: the law between kinds `a` ≤ `b`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interaction {
    pub a: ParticleKind,
    pub b: ParticleKind,
    pub law: PairLaw,
}

/// Entries sorted by (a, b), a ≤ b, at most one per pair.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct InteractionTable {
    pub entries: Vec<Interaction>,
}

fn ordered(a: ParticleKind, b: ParticleKind) -> (ParticleKind, ParticleKind) {
    if a <= b {
        (a, b)
    } else {
        (b, a)
    }
}

impl InteractionTable {
    /// Linear contact between every pair of the given kinds.
    pub fn linear_between(kinds: &[ParticleKind]) -> Self {
        let mut t = InteractionTable::default();
        for &a in kinds {
            for &b in kinds {
                if t.law(a, b).is_none() {
                    t.set(a, b, PairLaw::LinearContact);
                }
            }
        }
        t
    }

    pub fn law(&self, a: ParticleKind, b: ParticleKind) -> Option<&PairLaw> {
        let (a, b) = ordered(a, b);
        self.entries
            .iter()
            .find(|e| e.a == a && e.b == b)
            .map(|e| &e.law)
    }

    /// Set (or replace) the law of a pair; the entries stay sorted.
    pub fn set(&mut self, a: ParticleKind, b: ParticleKind, law: PairLaw) {
        let (a, b) = ordered(a, b);
        match self.entries.iter_mut().find(|e| e.a == a && e.b == b) {
            Some(e) => e.law = law,
            None => {
                self.entries.push(Interaction { a, b, law });
                self.entries.sort_by_key(|e| (e.a, e.b));
            }
        }
    }

    /// Every pair of the kinds present has an entry, and each entry is one
    /// the engine implements.
    pub fn check(&self, present: &[ParticleKind]) -> Result<()> {
        for (k, &a) in present.iter().enumerate() {
            for &b in &present[k..] {
                if self.law(a, b).is_none() {
                    bail!(
                        "no interaction law for the pair ({}, {}): the scene's interaction table needs an entry (linear contact, Mie 7-6 or none)",
                        a.name(),
                        b.name()
                    );
                }
            }
        }
        for e in &self.entries {
            if let PairLaw::Mie76 {
                gamma,
                correction,
                cutoff,
            } = &e.law
            {
                if e.a != e.b {
                    bail!(
                        "Mie 7-6 between different kinds ({}, {}) is not implemented: the Mie pass acts between disks of one kind",
                        e.a.name(),
                        e.b.name()
                    );
                }
                if !(gamma.is_finite() && *gamma > 0.0 && *correction > 0.0) {
                    bail!(
                        "Mie 7-6 of {}: γ = {gamma} and correction = {correction} must be > 0",
                        e.a.name()
                    );
                }
                if cutoff.is_some_and(|c| c.is_nan() || c < 1.0) {
                    bail!(
                        "Mie 7-6 of {}: cutoff {cutoff:?} σ must be ≥ 1 σ",
                        e.a.name()
                    );
                }
            }
        }
        Ok(())
    }

    /// The surface-tensed kinds (Mie 7-6 entries), in kind order.
    pub fn surface_tensions(&self) -> Vec<SurfaceTension> {
        self.entries
            .iter()
            .filter_map(|e| match &e.law {
                PairLaw::Mie76 {
                    gamma,
                    correction,
                    cutoff,
                } if e.a == e.b => Some(SurfaceTension {
                    kind: e.a,
                    gamma: *gamma,
                    correction: *correction,
                    cutoff: *cutoff,
                }),
                _ => None,
            })
            .collect()
    }

    /// `linear[a][b]`: whether the contact pass owns pairs of kinds a, b.
    pub fn linear_matrix(&self) -> [[bool; KINDS.len()]; KINDS.len()] {
        let mut m = [[false; KINDS.len()]; KINDS.len()];
        for (i, &a) in KINDS.iter().enumerate() {
            for (j, &b) in KINDS.iter().enumerate() {
                m[i][j] = matches!(self.law(a, b), Some(PairLaw::LinearContact));
            }
        }
        m
    }
}

impl SurfaceTension {
    /// The table entry of this surface tension.
    pub fn law(&self) -> PairLaw {
        PairLaw::Mie76 {
            gamma: self.gamma,
            correction: self.correction,
            cutoff: self.cutoff,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ParticleKind::*;

    #[test]
    fn a_missing_pair_is_named_and_mie_needs_one_kind() {
        let mut t = InteractionTable::linear_between(&[Sediment]);
        assert!(t.check(&[Sediment]).is_ok());
        let e = t.check(&[Sediment, Hydrate]).unwrap_err().to_string();
        assert!(e.contains("(sediment, hydrate)"), "{e}");
        let mie = PairLaw::Mie76 {
            gamma: 0.078,
            correction: 0.63,
            cutoff: Some(3.0),
        };
        t.set(Hydrate, Hydrate, mie.clone());
        t.set(Hydrate, Sediment, PairLaw::LinearContact);
        assert!(t.check(&[Sediment, Hydrate]).is_ok());
        assert_eq!(t.law(Sediment, Hydrate), Some(&PairLaw::LinearContact));
        assert_eq!(t.surface_tensions().len(), 1);
        assert!(t.linear_matrix()[0][1] && !t.linear_matrix()[1][1]);
        t.set(Hydrate, Methane, mie);
        assert!(t
            .check(&[Hydrate])
            .unwrap_err()
            .to_string()
            .contains("different kinds"));
    }
}
