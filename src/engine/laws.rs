//! What every pair law answers, in one place (LAMMPS pair styles): which
//! pass computes its forces, whether it may act between two kinds, the
//! stiffest spring it puts on a disk (for the time step), how far it
//! reaches (for the neighbour lists) and a line for `inspect`. The forces
//! themselves are each law's own file (`contact_linear`, `mie_7_6`).
//!
//! Adding a law: its parameter struct and `impl Law` in one engine file,
//! and one line in the `laws!` list of `model::interactions` (which
//! generates the dispatch: a new contact law is called by the contact pass
//! through `contact_forces` without an edit there). A law that needs a
//! pass of its own (as the Mie 7-6 law has) brings that pass too.

use crate::model::{Kind, Material};
use anyhow::Result;

/// The pass of the step that computes a law's forces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pass {
    /// The fused contact pass (`contact_pass`): touching pairs, with
    /// shear-force history.
    Contact,
    /// The Mie pass (`mie_pass`), one per surface-tensed kind.
    SurfaceTension,
    /// No pass: the pair passes through.
    Nothing,
}

/// How far a law reaches, in σ = r_i + r_j.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reach {
    /// Pairs closer than this many σ interact.
    Sigma(f64),
    /// Every pair, at any distance.
    Unbounded,
}

pub trait Law {
    /// Name in messages, `inspect` and `diff`.
    fn name(&self) -> &'static str;
    /// The pass that computes this law's forces.
    fn pass(&self) -> Pass;
    /// Whether the law can act between kinds `a` and `b` (`same` when they
    /// are one kind), with parameters in range; the error names both.
    fn validate(&self, a: &Kind, b: &Kind, same: bool) -> Result<()>;
    /// The stiffest spring, N/m, a disk of radius `r` whose kind has the
    /// springs `own` meets under this law, partners being at least
    /// `r_partner` in radius.
    fn timestep_stiffness(&self, own: &Material, r: f64, r_partner: f64) -> f64;
    /// Whether [`Law::timestep_stiffness`] ignores both radii, so the time
    /// step estimate evaluates it once per kind instead of once per disk
    /// (speed only; a law that says `false` is always right).
    fn timestep_stiffness_is_radius_free(&self) -> bool {
        false
    }
    /// How far the law reaches, for the neighbour lists.
    fn reach(&self) -> Reach;
    /// (normal, shear) force of a touching pair, for the laws of the
    /// contact pass: overlap `overlap` > 0, relative tangential velocity
    /// `vt`, previous shear force `fs_old`. Other passes' laws: none.
    #[inline]
    fn contact_forces(&self, _overlap: f64, _vt: f64, _dt: f64, _fs_old: f64) -> (f64, f64) {
        (0.0, 0.0)
    }
    /// The parameters, one line.
    fn describe(&self) -> String;
}

/// The pair passes through: no force, no contact.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PassThrough;

impl Law for PassThrough {
    fn name(&self) -> &'static str {
        "none"
    }
    fn pass(&self) -> Pass {
        Pass::Nothing
    }
    fn validate(&self, _: &Kind, _: &Kind, _: bool) -> Result<()> {
        Ok(())
    }
    fn timestep_stiffness(&self, _: &Material, _: f64, _: f64) -> f64 {
        0.0
    }
    fn timestep_stiffness_is_radius_free(&self) -> bool {
        true
    }
    fn reach(&self) -> Reach {
        Reach::Sigma(0.0)
    }
    fn describe(&self) -> String {
        "none".to_string()
    }
}
