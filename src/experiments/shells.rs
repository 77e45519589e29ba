//! Stage `shells`: a probe disk pulled away from a plane close-packed
//! surface (thesis p2 §3.1, figs. 6–7).
//!
//! The ensemble is the half plane of equal disks (diameter d) below the
//! probe, cut to the sites within k neighbour steps ("shells") of it; all are
//! fixed. The probe starts in the first empty row, touching two disks (one
//! shell = the derivation geometry of fig. 2, E = 2γσ), and is moved straight
//! out to `separation` diameters in N equal steps. Each step the engine's Mie
//! pass gives the force F on the probe at its current position and the work
//! E = Σ −F·Δx is summed (eq. 18, a left Riemann sum). The analytic value is
//! Σ −w(r_j) over the ensemble for infinite separation.

use crate::budget::{Budgeted, Need};
use crate::check;
use crate::engine::mie_7_6::pair_potential;
use crate::engine::stepping::{self, TimeStep};
use crate::engine::Workspace;
use crate::experiments::lattice::{half_plane_shells, site};
use crate::experiments::probe_work::ProbeWork;
use crate::model::{
    Kind, KindId, Material, Particles, Role, Scene, Settings, SurfaceTension, WallSet,
};
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Result};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

pub const TOPIC: &str = "/clathrate/shells";
const SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"clathrate.ShellsResult","type":"object","properties":{"shells":{"type":"integer"},"disks":{"type":"integer"},"steps":{"type":"integer"},"energy_dem":{"type":"number","description":"J/m"},"energy_analytic":{"type":"number","description":"J/m"}}}"#;

fn d_gamma() -> f64 {
    1.0
}
fn d_diameter() -> f64 {
    0.5
}
fn d_shells() -> u32 {
    10
}
fn d_steps() -> Vec<u64> {
    vec![20, 100, 500, 2000]
}
fn d_sep() -> f64 {
    10.0
}
fn d_one() -> f64 {
    1.0
}
fn d_fig_shells() -> u32 {
    4
}
fn d_fig_offset() -> f64 {
    0.6
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShellsParams {
    /// Surface energy γ, J/m² (the thesis uses 1 J/m).
    #[serde(default = "d_gamma")]
    pub gamma: f64,
    /// Correction factor on γ, 0 < c ≤ 2.
    #[serde(default = "d_one")]
    pub correction: f64,
    /// Disk diameter d = σ, m.
    #[serde(default = "d_diameter")]
    pub diameter: f64,
    /// Runs for 1..=max_shells shells.
    #[serde(default = "d_shells")]
    pub max_shells: u32,
    /// Step counts of the pull-out (one run per count and shell number).
    #[serde(default = "d_steps")]
    pub step_counts: Vec<u64>,
    /// Pull-out distance in diameters.
    #[serde(default = "d_sep")]
    pub separation: f64,
    /// Mie cutoff in multiples of σ; absent = every pair.
    #[serde(default)]
    pub cutoff: Option<f64>,
    /// Geometry stored in the checkpoint for the figure: shells and probe
    /// offset (diameters) — fig. 6 shows four shells.
    #[serde(default = "d_fig_shells")]
    pub figure_shells: u32,
    #[serde(default = "d_fig_offset")]
    pub figure_offset: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShellsResult {
    pub shells: u32,
    pub disks: u32,
    pub steps: u64,
    pub energy_dem: f64,
    pub energy_analytic: f64,
}

impl ShellsParams {
    pub fn validate(&self) -> Result<()> {
        check::positive("gamma", self.gamma)?;
        check::correction(self.correction)?;
        check::positive("diameter", self.diameter)?;
        if self.max_shells == 0 || self.max_shells > 40 {
            bail!("`max_shells` = {} is out of range [1, 40]", self.max_shells);
        }
        if self.step_counts.is_empty() || self.step_counts.contains(&0) {
            bail!(
                "`step_counts` = {:?} must be non-empty and all ≥ 1",
                self.step_counts
            );
        }
        check::positive("separation", self.separation)?;
        check::cutoff(self.cutoff)?;
        if self.figure_shells == 0 || self.figure_shells > self.max_shells {
            bail!(
                "`figure_shells` = {} must be in [1, max_shells]",
                self.figure_shells
            );
        }
        check::finite("figure_offset", self.figure_offset)
    }

    fn surface(&self) -> SurfaceTension {
        SurfaceTension {
            kind: KindId(0),
            gamma: self.gamma,
            correction: self.correction,
            cutoff: self.cutoff,
        }
    }
}

/// Fixed ensemble of `shells` shells plus the probe (index 0, fixed; driven
/// once it is given a velocity) at `probe`.
fn ensemble(p: &ShellsParams, shells: u32, probe: Vector2<f64>) -> Scene {
    let d = p.diameter;
    let r = d / 2.0;
    let mut parts = Particles::default();
    parts.push(0, probe, Vector2::zeros(), 0.0, r, 1.0, KindId(0));
    for (k, (q, row, _)) in half_plane_shells(shells as i32).into_iter().enumerate() {
        parts.push(
            k as u32 + 1,
            site(q, row, d),
            Vector2::zeros(),
            0.0,
            r,
            1.0,
            KindId(0),
        );
    }
    // All fixed: the ensemble static, the probe driven once it has a velocity.
    parts.fixed.iter_mut().for_each(|f| *f = true);
    let mat = Material {
        kn: 1.0,
        ks: 1.0,
        friction: 0.0,
        density: 1.0,
    };
    let side = 1e3 * d;
    let mut walls = WallSet::rectangle(2.0 * side, 2.0 * side, 1.0, 0.0, 0.0);
    for w in walls.walls.iter_mut() {
        w.position -= side;
    }
    let mut s = Scene::new(
        parts,
        vec![Kind::of_role(Role::Hydrate, mat)],
        walls,
        Settings {
            damping: 0.0,
            ..Settings::default()
        },
        0,
    );
    s.set_surface_tension(p.surface())
        .expect("the Mie law was validated with the params");
    s
}

/// Pull the probe out of a `shells`-shell ensemble in `steps` steps;
/// returns the work done against the attraction.
pub fn pull_out(p: &ShellsParams, shells: u32, steps: u64) -> Result<f64> {
    let mut s = ensemble(p, shells, Vector2::zeros());
    // Nothing is integrated: the step length only scales the drive speed.
    let dt = 1.0;
    let dx = p.separation * p.diameter / steps as f64;
    s.particles.vel[0] = Vector2::new(0.0, dx / dt);
    // Each step evaluates the force at the probe's position, then drives
    // it on by dx: the work adds up at the end of each step.
    let mut work = ProbeWork::new(0, 1, dx, false, false);
    stepping::run(
        &mut s,
        &mut Workspace::default(),
        &mut work,
        TimeStep::Fixed(dt),
        steps,
        u64::MAX,
    )?;
    Ok(work.work)
}

/// Σ −w(r_j) over the ensemble: the energy to take the probe to infinity.
pub fn analytic_energy(p: &ShellsParams, shells: u32) -> f64 {
    let g = p.gamma * p.correction;
    half_plane_shells(shells as i32)
        .into_iter()
        .map(|(q, r, _)| {
            let dist = site(q, r, p.diameter).norm();
            match p.cutoff {
                Some(c) if dist >= c * p.diameter => 0.0,
                _ => -pair_potential(g, p.diameter, dist),
            }
        })
        .sum()
}

pub fn run(p: &ShellsParams, tel: &mut TelemetryWriter) -> Result<Scene> {
    tel.add_channel(TOPIC, "clathrate.ShellsResult", SCHEMA)?;
    let mut index = 0;
    for shells in 1..=p.max_shells {
        let disks = half_plane_shells(shells as i32).len() as u32;
        let analytic = analytic_energy(p, shells);
        for &steps in &p.step_counts {
            let rec = ShellsResult {
                shells,
                disks,
                steps,
                energy_dem: pull_out(p, shells, steps)?,
                energy_analytic: analytic,
            };
            tel.record(TOPIC, index, &rec)?;
            index += 1;
        }
    }
    let probe = Vector2::new(0.0, p.figure_offset * p.diameter);
    Ok(ensemble(p, p.figure_shells, probe))
}

impl Budgeted for ShellsParams {
    /// k shells of a hexagonal half plane hold about 3k² disks; one
    /// pull-out per shell count and step count.
    fn need(&self, _: f64, _: Option<&Scene>) -> Need {
        let k = self.max_shells.max(self.figure_shells) as f64;
        let steps: f64 = self.step_counts.iter().map(|&s| s as f64).sum();
        Need::new(
            6.0 * k * k + 6.0 * k + 1.0,
            "`max_shells`",
            steps * self.max_shells as f64,
            "`step_counts` × `max_shells`",
        )
    }
}

impl crate::model::integration::StageKnobs for ShellsParams {}
