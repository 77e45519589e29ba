//! Parameters of `grow`, their checks and budget, and the fixes and knobs
//! the stage scopes to itself.

use crate::budget::{Budgeted, Need};
use crate::check;
use crate::model::integration::{Integration, StageKnobs};
use crate::model::{d_rescale_steps, Fix, GrowthFix, KindId, Scene, SplitFix, Thermostat};
use anyhow::{bail, Result};
use serde::{Deserialize, Serialize};

/// What `target_area_fraction` is a fraction of.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TargetOf {
    /// The box area as it is at each step.
    Box,
    /// The grains' area (Σ π r² of every non-hydrate disk; constant while
    /// the sample compacts or dilates): two samples of the same sediment
    /// grow the same hydrate amount whatever their volume (the oedometer's
    /// early and late growth).
    Grains,
}

fn d_target_of() -> TargetOf {
    TargetOf::Box
}

/// How the box walls behave while the hydrate grows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WallControl {
    /// As the input left them (a compress stage's servos stay active).
    Keep,
    /// Every wall fixed for the stage.
    Rigid,
    /// Top and right walls servo-held at `stress` (left and bottom fixed:
    /// in a box that is every wall at the same stress, p3 §4.3).
    Servo,
}

fn d_seed() -> u64 {
    1
}
fn d_nuclei() -> u32 {
    1
}
fn d_near() -> [f64; 2] {
    [0.5, 0.5]
}
fn d_seed_radius() -> f64 {
    0.5
}
pub(crate) fn d_gamma() -> f64 {
    0.078
}
/// The correction that makes the Kirkwood–Buff tension of the grown
/// hydrate's fluid (0.4 well depths, 3σ, radii 0.4641 … 1 r_max) the input
/// γ: 0.6308 · γ / γ_KB with γ_KB = 0.02766 ± 0.00124 J/m² (mean ± se,
/// seeds 1–8 of `pipeline/tension_calibration.toml` at 0.6308), checked on
/// seeds 11–16 by `pipeline/tension.toml` (README, "Hydrate surface
/// tension"). The du Noüy calibration's 0.6308 (0.7 well depths, 6σ) made
/// the ring's reading the input, not the fluid's mechanical tension.
pub(crate) fn d_correction() -> f64 {
    1.779
}
pub(crate) fn d_cutoff() -> Option<f64> {
    Some(3.0)
}
fn d_fract() -> f64 {
    0.2
}
fn d_ratio() -> f64 {
    30.0
}
fn d_rate_dispersion() -> f64 {
    0.5
}
fn d_mass_scale() -> f64 {
    1.0
}

pub(crate) fn d_density() -> f64 {
    920.0
}
fn d_energy() -> f64 {
    0.4
}
pub(crate) fn d_kick() -> f64 {
    0.02
}
pub(crate) fn d_ag_damping() -> f64 {
    0.02
}
fn d_walls() -> WallControl {
    WallControl::Keep
}
fn d_gain() -> f64 {
    0.5
}
fn d_wall_step() -> f64 {
    0.002
}
fn d_overlap() -> f64 {
    1.0
}
fn d_max_steps() -> u64 {
    2_000_000
}
fn d_every() -> u64 {
    100
}

/// Parameters of `grow`. Lengths in m, times in s, SI throughout.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GrowParams {
    /// Hydrate area rate per box area, 1/s: the hydrate area grows by
    /// `area_rate` × (the box area, as it is at that step) per second —
    /// a function of the state, so a resumed run continues exactly — unless the Δr
    /// limits cut it (early growth, few disks). Required.
    pub area_rate: f64,
    /// Stop when hydrate area / (box or grain area, `target_of`) reaches
    /// this (0 < f < 1). Required.
    pub target_area_fraction: f64,
    /// "box" (default) or "grains": what the target is a fraction of.
    #[serde(default = "d_target_of")]
    pub target_of: TargetOf,
    /// Seed of the nucleation, split-orientation and agitation draws
    /// (counter-based streams keyed by purpose, step and particle id).
    /// Default 1.
    #[serde(default = "d_seed")]
    pub seed: u64,
    /// Nuclei to place: 1 = in the largest pore nearest `near`; n > 1 = in
    /// n distinct random pores; 0 = none (continue growing the hydrate the
    /// input already has). Default 1.
    #[serde(default = "d_nuclei")]
    pub nuclei: u32,
    /// Where the single nucleus goes, as fractions of the box width and
    /// height, each in [0, 1]. Default [0.5, 0.5] (the sample centre).
    #[serde(default = "d_near")]
    pub near: [f64; 2],
    /// Nucleus radius as a fraction of its maximum radius, (0, 1). Default 0.5.
    #[serde(default = "d_seed_radius")]
    pub seed_radius: f64,
    /// Surface energy γ, J/m². Default 0.078: twice the 3D value 0.039
    /// (p2 §3.4: the interface pressure of a sphere is twice that of a
    /// cylinder of the same radius).
    #[serde(default = "d_gamma")]
    pub gamma: f64,
    /// Correction on γ. Default 0.6308: the du Noüy calibration of this
    /// code (the agitated fluid at 0.7 well depths, 32 fresh seeds within
    /// 0.5 % of the input γ); the thesis' 1/1.25 measured +24 % here.
    #[serde(default = "d_correction")]
    pub correction: f64,
    /// Mie cutoff in σ. Default 3: a growth run is Mie-bound, and 3σ costs a
    /// quarter of 6σ for a separation energy 2.2 % low (perf-mie-cutoff).
    #[serde(default = "d_cutoff")]
    pub cutoff: Option<f64>,
    /// Energy fraction of eq. 15, (0, 1]. Default 0.2 (thesis).
    #[serde(default = "d_fract")]
    pub fract: f64,
    /// Spread w of the disks' own growth-rate factors, uniform in
    /// [1 − w, 1] per disk (`engine::growth`), [0, 1). Default 0.5; 0 is the
    /// lock-step growth of earlier releases.
    #[serde(default = "d_rate_dispersion")]
    pub rate_dispersion: f64,
    /// Maximum hydrate radius = smallest surrounding grain radius / this.
    /// Default 30 (thesis).
    #[serde(default = "d_ratio")]
    pub split_ratio: f64,
    /// Maximum hydrate radius, m, the same for every disk: required for a
    /// scene with no grains; with grains it replaces the grain-size rule
    /// (`split_ratio`), so that samples whose grains differ in size (plates
    /// of different member counts) grow hydrate disks of one size.
    #[serde(default)]
    pub max_radius: Option<f64>,
    /// Hydrate density, kg/m³. Default 920 (methane hydrate, 0.91–0.93 g/cm³).
    #[serde(default = "d_density")]
    pub density: f64,
    /// Density (mass) scaling of the hydrate disks, ≥ 1: they are
    /// simulated with `density` × `mass_scale`, so their critical time step
    /// is √mass_scale longer (PFC's device for quasi-static problems).
    /// The hydrate's own motion per step does not change — its agitation
    /// sets energies, not speeds, and its accelerations shrink as its
    /// steps lengthen (`tests/mass_scale.rs`: the same positions after
    /// hundreds of steps, to rounding) — so neither do its configurational
    /// properties. What does change: the growth per step (`area_rate` is
    /// per second, a step √mass_scale longer) and the momentum a hydrate
    /// disk brings to a grain (√mass_scale larger at one agitation
    /// energy). Default 1 (off).
    #[serde(default = "d_mass_scale")]
    pub mass_scale: f64,
    /// Normal and shear stiffness of a hydrate disk against grains and
    /// walls, N/m. Default: the larger of the Mie overlap spring
    /// 4 · 42 γ_eff/σ of two disks of the maximum radius, and the stiffness
    /// with which a grain carrying the sample stress (F ≈ σ · 2 r̄, σ the
    /// largest servo target: `stress` or the input's; r̄ the mean grain
    /// radius, a plate's member radius × members) indents a disk of the
    /// maximum radius by a tenth of its radius. So a hydrate disk caught
    /// between grains is not run through, while the time step stays set by
    /// the hydrate, not by a quartz-like stiffness on a disk 30 times
    /// smaller than a grain (that would cost ≈ 40 × more steps).
    #[serde(default)]
    pub stiffness: Option<f64>,
    /// Hydrate friction against grains. Default 0 (the surface-tensed
    /// crystal slides along grains as a liquid would; the thesis gives none).
    #[serde(default)]
    pub friction: f64,
    /// Agitation: target mean kinetic energy in well depths γ_eff · 2 r̄,
    /// r̄ = 0.732 r_max the mean disk radius between split and regrowth.
    /// Default 0.4: inside the fluid window of these polydisperse disks
    /// (0.2 … 0.5, figure `x-hydrate-melting`: the drop's disks move on
    /// and it stays condensed), where a slab's vapour holds 0.2 % of the
    /// liquid's density (`tension`); the du Noüy fluid's 0.7 evaporates a
    /// free growing cluster (compactness 0.01–0.06 at three radii,
    /// `examples/free_cluster`).
    #[serde(default = "d_energy")]
    pub kinetic_energy: f64,
    /// Agitation kick probability per step and disk. Default 0.02.
    #[serde(default = "d_kick")]
    pub kick_probability: f64,
    /// Local damping of the hydrate disks. Default 0.02 (du Noüy).
    #[serde(default = "d_ag_damping")]
    pub hydrate_damping: f64,
    /// How the hydrate's temperature is held: "kicks" (default: the
    /// thesis' agitation with `kick_probability` and `hydrate_damping`)
    /// or "rescale" (stochastic velocity rescaling about the hydrate's
    /// mean velocity over `rescale_steps`, no local damping: the fluid
    /// keeps its collective flow, README "Hydrate surface tension").
    #[serde(default)]
    pub thermostat: Thermostat,
    #[serde(default = "d_rescale_steps")]
    pub rescale_steps: f64,
    /// Wall control: "keep" (default), "rigid" or "servo" (with `stress`).
    #[serde(default = "d_walls")]
    pub walls: WallControl,
    /// Wall stress held with `walls = "servo"`, Pa.
    #[serde(default)]
    pub stress: Option<f64>,
    /// Servo gain (0, 1] and wall travel cap per step in smallest grain
    /// radii, as in `compress`. Defaults 0.5 and 0.002.
    #[serde(default = "d_gain")]
    pub gain: f64,
    #[serde(default = "d_wall_step")]
    pub max_wall_step: f64,
    /// Local damping of the sediment for this stage (default: the scene's).
    #[serde(default)]
    pub damping: Option<f64>,
    /// Time-step safety factor for this stage (default: the scene's).
    #[serde(default)]
    pub dt_safety: Option<f64>,
    /// Overlap bound of the instability check for this stage, in smaller
    /// radii. Default 1.0: agitated hydrate disks collide hard at times
    /// (as in du Noüy); their overlap is bounded by the stiff spring.
    #[serde(default = "d_overlap")]
    pub max_overlap_ratio: f64,
    /// Step budget; not reaching the target within it is an error.
    #[serde(default = "d_max_steps")]
    pub max_steps: u64,
    /// Telemetry every N steps. Default 100.
    #[serde(default = "d_every")]
    pub telemetry_every: u64,
}

impl GrowParams {
    pub fn validate(&self) -> Result<()> {
        check::positive("area_rate", self.area_rate)?;
        if !(self.target_area_fraction > 0.0 && self.target_area_fraction < 1.0) {
            bail!(
                "`target_area_fraction` = {} is out of range (0, 1)",
                self.target_area_fraction
            );
        }
        for (k, v) in ["near[0]", "near[1]"].iter().zip(self.near) {
            check::finite(k, v)?;
            if !(0.0..=1.0).contains(&v) {
                bail!("`{k}` = {v} puts the nucleus outside the box (fractions of the box, in [0, 1])");
            }
        }
        if !(self.seed_radius > 0.0 && self.seed_radius < 1.0) {
            bail!(
                "`seed_radius` = {} is out of range (0, 1)",
                self.seed_radius
            );
        }
        check::positive("gamma", self.gamma)?;
        check::correction(self.correction)?;
        check::cutoff(self.cutoff)?;
        if !(self.fract > 0.0 && self.fract <= 1.0) {
            bail!("`fract` = {} is out of range (0, 1]", self.fract);
        }
        if !(self.rate_dispersion >= 0.0 && self.rate_dispersion < 1.0) {
            bail!(
                "`rate_dispersion` = {} is out of range [0, 1)",
                self.rate_dispersion
            );
        }
        check::finite("split_ratio", self.split_ratio)?;
        if self.split_ratio < 2.0 {
            bail!("`split_ratio` = {} must be ≥ 2", self.split_ratio);
        }
        if let Some(r) = self.max_radius {
            check::positive("max_radius", r)?;
        }
        check::positive("density", self.density)?;
        if !(1.0..=1e6).contains(&self.mass_scale) {
            bail!(
                "`mass_scale` = {} must be in [1, 1e6] (1: the hydrate's own density)",
                self.mass_scale
            );
        }
        if let Some(k) = self.stiffness {
            check::positive("stiffness", k)?;
        }
        check::non_negative("friction", self.friction)?;
        check::non_negative("kinetic_energy", self.kinetic_energy)?;
        check::in_range(
            "kick_probability",
            self.kick_probability,
            0.0,
            1.0 + f64::EPSILON,
        )?;
        check::in_range("hydrate_damping", self.hydrate_damping, 0.0, 1.0)?;
        check::in_range("rescale_steps", self.rescale_steps, 1.0, 1e9)?;
        match (self.walls, self.stress) {
            (WallControl::Servo, Some(s)) => check::positive("stress", s)?,
            (WallControl::Servo, None) => bail!("`walls` = \"servo\" needs `stress` (Pa)"),
            (_, Some(_)) => bail!("`stress` is only used with `walls` = \"servo\""),
            _ => {}
        }
        if !(self.gain > 0.0 && self.gain <= 1.0) {
            bail!("`gain` = {} is out of range (0, 1]", self.gain);
        }
        check::positive("max_wall_step", self.max_wall_step)?;
        check::stage_knobs(self.damping, self.dt_safety)?;
        check::positive("max_overlap_ratio", self.max_overlap_ratio)?;
        if self.max_steps == 0 {
            bail!("`max_steps` = 0 must be ≥ 1");
        }
        if self.telemetry_every == 0 {
            bail!("`telemetry_every` = 0 must be ≥ 1");
        }
        Ok(())
    }

    /// The density the hydrate disks are simulated with, kg/m³.
    pub fn simulated_density(&self) -> f64 {
        self.density * self.mass_scale
    }

    /// γ · correction, J/m².
    pub fn gamma_eff(&self) -> f64 {
        self.gamma * self.correction
    }
}

impl GrowParams {
    /// The stage's process: growth of the hydrate kind (`kind`) before
    /// forces, splitting at the end of each step (fixes for the stage only).
    pub fn fixes(&self, kind: KindId) -> Vec<Fix> {
        vec![
            Fix::Growth(GrowthFix {
                kind,
                area_rate: self.area_rate,
                fract: self.fract,
                gamma_eff: self.gamma_eff(),
                rate_dispersion: self.rate_dispersion,
                seed: self.seed,
            }),
            Fix::Split(SplitFix {
                kind,
                split_ratio: self.split_ratio,
                max_radius: self.max_radius,
                seed: self.seed,
            }),
        ]
    }
}

/// Damping, time step, overlap bound, the wall control and the growth and
/// splitting fixes are this stage's own: the runner adds the fixes for the
/// stage and gives the output the input's settings and walls back.
impl StageKnobs for GrowParams {
    /// The fixes act on the input's hydrate kind, or on the one the stage
    /// adds (it is appended to the kinds).
    fn integration(&self, input: Option<&Scene>) -> Integration {
        let kind = input.map_or(KindId(0), |s| {
            super::hydrate::hydrate_kind(s).unwrap_or(KindId(s.kinds.len() as u32))
        });
        Integration {
            damping: self.damping,
            dt_safety: self.dt_safety,
            max_overlap_ratio: Some(self.max_overlap_ratio),
            scoped_walls: true,
            fixes: self.fixes(kind),
            ..Integration::default()
        }
    }
}

impl Budgeted for GrowParams {
    /// Hydrate disks at the target: the target area over the area of a mean
    /// disk (0.732 r_max, between a fresh child and a split), r_max from
    /// `max_radius` or the smallest grain over `split_ratio`; known once the
    /// input is.
    fn need(&self, n: f64, input: Option<&Scene>) -> Need {
        let hydrate = input.map_or(0.0, |s| {
            let p = &s.particles;
            let grain = super::hydrate::grains(s)
                .into_iter()
                .map(|i| p.radius[i])
                .fold(f64::INFINITY, f64::min);
            let r_max = self.max_radius.unwrap_or(grain / self.split_ratio);
            let r = 0.732 * r_max;
            self.target_area_fraction * s.box_area() / (std::f64::consts::PI * r * r)
        });
        Need::new(
            n + hydrate,
            "`target_area_fraction` over the hydrate disk size (`split_ratio`, `max_radius`)",
            self.max_steps as f64,
            "`max_steps`",
        )
    }
}
