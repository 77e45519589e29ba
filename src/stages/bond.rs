//! `bond`: install contact bonds (thesis p3 §4.1: the cohesion of clayey
//! sediment) at the contacts of the input sample, optionally also between
//! disks closer than `gap`, never inside a rigid plate. A bond starts where
//! the contact was — rest length max(r_i + r_j, d), the contact's shear
//! force carried over — so installing bonds does not jolt the sample.
//! Stiffness defaults to the contact's (springs in series).

use crate::budget::{Budgeted, Need};
use crate::check;
use crate::engine::contact_linear::LinearContact;
use crate::engine::neighbours::CellGrid;
use crate::model::PairLaw;
use crate::model::{Bond, Scene};
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BondParams {
    /// Tensile strength of each bond, N/m (force per metre of depth).
    pub tensile_strength: f64,
    /// Shear strength of each bond, N/m.
    pub shear_strength: f64,
    /// Bond normal / shear stiffness, N/m; default: the contact's.
    #[serde(default)]
    pub kn: Option<f64>,
    #[serde(default)]
    pub ks: Option<f64>,
    /// Also bond disks whose surfaces are closer than this, m (0 = contacts only).
    #[serde(default)]
    pub gap: f64,
}

impl BondParams {
    pub fn validate(&self) -> Result<()> {
        check::positive("tensile_strength", self.tensile_strength)?;
        check::positive("shear_strength", self.shear_strength)?;
        if let Some(k) = self.kn {
            check::positive("kn", k)?;
        }
        if let Some(k) = self.ks {
            check::positive("ks", k)?;
        }
        check::non_negative("gap", self.gap)
    }
}

pub fn run(input: &Scene, p: &BondParams, tel: &mut TelemetryWriter) -> Result<Scene> {
    if !input.bonds.is_empty() {
        bail!(
            "the input sample is already bonded ({} bonds)",
            input.bonds.len()
        );
    }
    let mut s = input.clone();
    let pp = &s.particles;
    let r_max = pp.radius.iter().cloned().fold(0.0_f64, f64::max);
    let mut grid = CellGrid::default();
    grid.build(&pp.pos, 2.0 * r_max + p.gap);
    let mut pairs = Vec::new();
    grid.pairs_within(&pp.pos, &pp.radius, 1.0, p.gap, &mut pairs);
    let old = &s.contacts.pairs;
    let mut k = 0;
    let mut bonds = Vec::new();
    for (i, j) in pairs {
        let (a, b) = (i as usize, j as usize);
        if pp.clump[a].is_some() && pp.clump[a] == pp.clump[b] {
            continue;
        }
        let key = ((i as u64) << 32) | j as u64;
        while k < old.len() && old[k].key() < key {
            k += 1;
        }
        let fs = if k < old.len() && old[k].key() == key {
            old[k].fs
        } else {
            0.0
        };
        // The pair's linear springs are the bond's defaults.
        let spring = match s.interactions.law(pp.kind[a], pp.kind[b]) {
            Some(PairLaw::LinearContact(l)) => *l,
            other => match (p.kn, p.ks) {
                (Some(kn), Some(ks)) => LinearContact {
                    kn,
                    ks,
                    friction: 0.0,
                },
                _ => bail!(
                    "bond: the pair ({}, {}) meets by {}, not by linear contact: give the bonds `kn` and `ks`",
                    s.kind_name(pp.kind[a]),
                    s.kind_name(pp.kind[b]),
                    other.map_or("no law", |l| l.name())
                ),
            },
        };
        let d = (pp.pos[b] - pp.pos[a]).norm();
        bonds.push(Bond {
            i,
            j,
            kn: p.kn.unwrap_or(spring.kn),
            ks: p.ks.unwrap_or(spring.ks),
            tensile_strength: p.tensile_strength,
            shear_strength: p.shear_strength,
            fs,
            fn_: 0.0,
            rest_length: d.max(pp.radius[a] + pp.radius[b]),
        });
    }
    tel.event(s.step, "bonded", serde_json::json!({"bonds": bonds.len()}))?;
    s.bonds = bonds;
    Ok(s)
}

impl Budgeted for BondParams {
    fn need(&self, n: f64, _: Option<&Scene>) -> Need {
        Need::keeps(n, 0.0, "none")
    }
}

impl crate::model::integration::StageKnobs for BondParams {}
