//! Stage `melting`: where the hydrate ensemble is a crystal, a liquid or a
//! vapour against its agitation (issue 18; thesis p2 §3.2: the unagitated
//! ensemble "is a sort of solid state", melted by random agitation).
//!
//! For each agitation a (mean kinetic energy per disk in well depths
//! γ_eff · 2r̄, r̄ = the mean grown disk, as the grow stage sets it) and each
//! seed: a square block of `disks` disks with radii uniform in [0.4641, 1]
//! r_max (between a fresh child and a split, the sizes growth makes) on a
//! hexagonal lattice of spacing 2 r_max, in a rigid box three times its
//! width (room for a vapour), no gravity, the Mie 7-6 law and the
//! agitation of the grow stage. After `equilibrate` steps, `samples`
//! samples over `hold` steps record the phase measures of
//! `experiments::phase`: condensed fraction, ⟨|ψ₆|⟩ of the body's
//! interior, the mean-square displacement about the body's drift and its
//! slope (4D), and the rms displacement over the hold in mean diameters.
//! **Fluid** here: the body's disks move on (rms displacement over the hold
//! ≥ half a mean diameter, where a crystal's stays at its thermal
//! rattle) and stay condensed (condensed fraction ≥ 0.9): the window the
//! figure `x-hydrate-melting` marks.

use super::hydrate_box::{d_rescale_steps, hydrate_law_of, Thermostat};
use super::phase::{msd, sample, slope};
use crate::budget::{Budgeted, Need};
use crate::check;
use crate::engine::{step, time_step, Workspace};
use crate::model::{KindId, Particles, RngState, Scene};
// The grow stage's defaults: this is its hydrate.
use crate::stages::grow::params::{
    d_ag_damping as d_damping, d_correction, d_cutoff, d_density, d_gamma, d_kick,
};
use crate::stages::grow::MEAN_RADIUS_RATIO;
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Context, Result};
use nalgebra::Vector2;
use rand::RngExt;
use serde::{Deserialize, Serialize};

pub const TOPIC: &str = "/clathrate/melting";
const SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"clathrate.MeltingResult","type":"object","properties":{"agitation":{"type":"number","description":"mean kinetic energy per disk, well depths"},"seed":{"type":"integer"},"disks":{"type":"integer"},"condensed_fraction":{"type":"number"},"psi6":{"type":"number","description":"mean |psi6| of the body's interior"},"diffusion":{"type":"number","description":"MSD slope / 4, m^2/s"},"rms_displacement":{"type":"number","description":"over the hold, mean diameters"},"fluid":{"type":"boolean"},"time":{"type":"number","description":"hold, s"}}}"#;

fn d_r_max() -> f64 {
    1e-6
}
fn d_disks() -> u32 {
    400
}
fn d_agitations() -> Vec<f64> {
    vec![0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8]
}
fn d_seeds() -> Vec<u64> {
    vec![1, 2, 3]
}
fn d_equilibrate() -> u64 {
    20_000
}
fn d_hold() -> u64 {
    20_000
}
fn d_samples() -> u32 {
    10
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeltingParams {
    /// Surface energy γ, J/m², and its correction (the grow stage's).
    #[serde(default = "d_gamma")]
    pub gamma: f64,
    #[serde(default = "d_correction")]
    pub correction: f64,
    /// Mie cutoff in σ (the grow stage's 3σ by default).
    #[serde(default = "d_cutoff")]
    pub cutoff: Option<f64>,
    /// Largest disk radius, m.
    #[serde(default = "d_r_max")]
    pub r_max: f64,
    #[serde(default = "d_disks")]
    pub disks: u32,
    /// Agitations, well depths γ_eff · 2r̄ (r̄ = 0.732 r_max).
    #[serde(default = "d_agitations")]
    pub agitations: Vec<f64>,
    #[serde(default = "d_seeds")]
    pub seeds: Vec<u64>,
    /// Steps before the measurement, and of the measured hold.
    #[serde(default = "d_equilibrate")]
    pub equilibrate: u64,
    #[serde(default = "d_hold")]
    pub hold: u64,
    /// Samples over the hold (≥ 3, for the MSD slope).
    #[serde(default = "d_samples")]
    pub samples: u32,
    #[serde(default = "d_kick")]
    pub kick_probability: f64,
    /// How the temperature is held: `kicks` (the thesis' agitation) or
    /// `rescale` (stochastic velocity rescaling, no local damping).
    #[serde(default)]
    pub thermostat: Thermostat,
    /// Relaxation time of `rescale`, steps.
    #[serde(default = "d_rescale_steps")]
    pub rescale_steps: f64,
    /// Local damping of the agitated disks.
    #[serde(default = "d_damping")]
    pub damping: f64,
    #[serde(default = "d_density")]
    pub density: f64,
}

/// One (agitation, seed) run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeltingResult {
    pub agitation: f64,
    pub seed: u64,
    pub disks: u32,
    pub condensed_fraction: f64,
    pub psi6: f64,
    pub diffusion: f64,
    pub rms_displacement: f64,
    pub fluid: bool,
    pub time: f64,
}

impl MeltingParams {
    pub fn validate(&self) -> Result<()> {
        check::positive("gamma", self.gamma)?;
        check::correction(self.correction)?;
        check::cutoff(self.cutoff)?;
        check::positive("r_max", self.r_max)?;
        if !(4..=5000).contains(&self.disks) {
            bail!("`disks` = {} is out of range [4, 5000]", self.disks);
        }
        if self.agitations.is_empty()
            || self.agitations.iter().any(|a| !(*a > 0.0 && a.is_finite()))
        {
            bail!(
                "`agitations` = {:?} must be non-empty and all > 0",
                self.agitations
            );
        }
        if self.seeds.is_empty() {
            bail!("`seeds` must not be empty");
        }
        if self.hold == 0 || self.samples < 3 || self.samples as u64 > self.hold {
            bail!(
                "`hold` = {} and `samples` = {} need hold ≥ samples ≥ 3",
                self.hold,
                self.samples
            );
        }
        if !(self.kick_probability > 0.0 && self.kick_probability <= 1.0) {
            bail!(
                "`kick_probability` = {} is out of range (0, 1]",
                self.kick_probability
            );
        }
        if !(0.0..1.0).contains(&self.damping) {
            bail!("`damping` = {} is out of range [0, 1)", self.damping);
        }
        check::positive("density", self.density)?;
        check::in_range("rescale_steps", self.rescale_steps, 1.0, 1e9)
    }
}

/// The block of disks at agitation `a` for `seed`, at rest.
pub fn block(p: &MeltingParams, a: f64, seed: u64) -> Result<Scene> {
    let mut rng = RngState::from_seed_u64(seed).generator();
    let n = p.disks as usize;
    let cols = (n as f64).sqrt().ceil() as usize;
    let spacing = 2.0 * p.r_max;
    let width = spacing * cols as f64;
    let side = 3.0 * width;
    let origin = Vector2::new(width, width);
    let mut parts = Particles::default();
    for k in 0..n {
        let (row, col) = (k / cols, k % cols);
        let x = spacing * (col as f64 + 0.5 * (row % 2) as f64 + 0.5);
        let y = spacing * (0.5 + 3f64.sqrt() / 2.0 * row as f64);
        let r = p.r_max * (0.464_1 + (1.0 - 0.464_1) * rng.random::<f64>());
        let q = origin + Vector2::new(x, y);
        parts.push(k as u32, q, Vector2::zeros(), 0.0, r, p.density, KindId(0));
    }
    p.law().scene(parts, side, side, a, seed)
}

/// Hold the block at agitation `a` and measure it; returns the result and
/// the final state.
pub fn measure(p: &MeltingParams, a: f64, seed: u64) -> Result<(MeltingResult, Scene)> {
    let mut s = block(p, a, seed)?;
    let dt = time_step(&s).context("melting: no free disk")?;
    let mut ws = Workspace::default();
    ws.skip_scalars = true;
    for _ in 0..p.equilibrate {
        step(&mut s, &mut ws, dt)?;
    }
    let start = s.particles.pos.clone();
    let first = sample(&s.particles, KindId(0));
    let every = p.hold / p.samples as u64;
    let (mut t, mut m, mut psi6, mut condensed) =
        (vec![0.0], vec![0.0], first.psi6, first.condensed_fraction);
    for k in 1..=p.samples as u64 {
        for _ in 0..every {
            step(&mut s, &mut ws, dt)?;
        }
        let now = sample(&s.particles, KindId(0));
        psi6 += now.psi6;
        condensed += now.condensed_fraction;
        t.push((k * every) as f64 * dt);
        m.push(msd(&start, &s.particles.pos, &first.body));
    }
    let count = (p.samples + 1) as f64;
    let d_mean = 2.0 * MEAN_RADIUS_RATIO * p.r_max;
    let rms = m.last().copied().unwrap_or(0.0).sqrt() / d_mean;
    let condensed = condensed / count;
    let result = MeltingResult {
        agitation: a,
        seed,
        disks: p.disks,
        condensed_fraction: condensed,
        psi6: psi6 / count,
        diffusion: slope(&t, &m) / 4.0,
        rms_displacement: rms,
        fluid: rms >= 0.5 && condensed >= 0.9,
        time: t.last().copied().unwrap_or(0.0),
    };
    Ok((result, s))
}

pub fn run(p: &MeltingParams, tel: &mut TelemetryWriter) -> Result<Scene> {
    tel.add_channel(TOPIC, "clathrate.MeltingResult", SCHEMA)?;
    let mut last = None;
    let mut index = 0;
    for &a in &p.agitations {
        for &seed in &p.seeds {
            let (rec, s) = measure(p, a, seed)
                .with_context(|| format!("melting at {a} well depths, seed {seed}"))?;
            tel.record(TOPIC, index, &rec)?;
            index += 1;
            last = Some(s);
        }
    }
    Ok(last.expect("validated: at least one run"))
}

impl Budgeted for MeltingParams {
    fn need(&self, _: f64, _: Option<&Scene>) -> Need {
        let runs = (self.agitations.len() * self.seeds.len()) as f64;
        Need::new(
            self.disks as f64,
            "`disks`",
            runs * (self.equilibrate + self.hold) as f64,
            "`agitations` × `seeds` × (`equilibrate` + `hold`)",
        )
    }
}

hydrate_law_of!(MeltingParams);

impl crate::model::integration::StageKnobs for MeltingParams {}
