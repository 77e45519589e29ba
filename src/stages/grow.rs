//! `grow`: gas hydrate nucleates in a pore and grows (thesis p2 §2.5 and
//! §3.4, p1 §2.2, p3 §4.2–4.3).
//!
//! Hydrate disks are their own kind and material; between two of them acts
//! the Mie 7-6 law with its overlap spring (γ · correction, cutoff), they
//! are agitated as the du Noüy fluid is (an emulated temperature), and
//! against sediment and walls they are a plain linear contact. Each step,
//! in fixed slots:
//!
//! 1. *before forces* — every hydrate disk expands by the smallest of the
//!    area-rate share, Δr_E and Δr_t (`engine::growth`);
//! 2. the engine step (contacts, Mie pass, servo, motion, agitation);
//! 3. *end of step* — disks past their maximum radius split into three
//!    (`engine::splitting`); the stop test;
//! 4. *output* every `telemetry_every` steps.
//!
//! The time step is recomputed every step from the state (masses and the
//! Mie overlap stiffness change as disks grow and split), so a run resumed
//! from any checkpoint continues exactly as the uninterrupted one.
//!
//! Stage-scoped knobs (`dt_safety`, `damping`, `max_overlap_ratio`, the
//! wall control) apply while the stage runs; the output scene carries the
//! input's settings and wall servos, plus the hydrate, its material, the
//! surface tension and the agitation (properties of the matter, which a
//! later shear or decay stage keeps).

use super::cycle::{record, report_bond_breaks};
use crate::budget::{Budgeted, Need};
use crate::check;
use crate::engine::growth::{self, Growth, GrowthCounts};
use crate::engine::mie_7_6::OVERLAP_STIFFNESS_FACTOR;
use crate::engine::pores::largest_pore_near;
use crate::engine::splitting::Split;
use crate::engine::splitting::{max_radii, split_oversized};
use crate::engine::stepping::{self, Flow, Hooks, TimeStep};
use crate::engine::{time_step, StepStats, Workspace};
use crate::model::integration::{Integration, StageKnobs};
use crate::model::topology::NewParticle;
use crate::model::walls::{RIGHT, TOP};
use crate::model::{Agitation, Material, PairLaw, ParticleKind, Scene, Servo, SurfaceTension};
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Context, Result};
use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

pub const TOPIC: &str = "/clathrate/growth";
const SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"clathrate.Growth","type":"object","properties":{"step":{"type":"integer"},"time":{"type":"number","description":"s"},"dt":{"type":"number","description":"time step, s"},"hydrate_area":{"type":"number","description":"m^2 per m depth"},"hydrate_fraction":{"type":"number","description":"hydrate area / box area"},"hydrate_disks":{"type":"integer"},"splits":{"type":"integer","description":"since the last record"},"by_rate":{"type":"integer","description":"increments set by the area rate since the last record"},"by_energy":{"type":"integer","description":"increments cut to the energy limit"},"by_motion":{"type":"integer","description":"increments cut to the motion limit"},"stress_xx":{"type":"number","description":"right wall, Pa"},"stress_yy":{"type":"number","description":"top wall, Pa"},"porosity":{"type":"number"},"void_ratio":{"type":"number"}}}"#;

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
fn d_gamma() -> f64 {
    0.078
}
fn d_correction() -> f64 {
    0.6308
}
fn d_cutoff() -> Option<f64> {
    Some(3.0)
}
fn d_fract() -> f64 {
    0.2
}
fn d_ratio() -> f64 {
    30.0
}
fn d_density() -> f64 {
    920.0
}
fn d_energy() -> f64 {
    0.2
}
fn d_kick() -> f64 {
    0.02
}
fn d_ag_damping() -> f64 {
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
    /// Default 0.2. The du Noüy fluid's 0.7 evaporates a free growing
    /// cluster of these polydisperse disks (compactness 0.01–0.06 at three
    /// radii, `examples/free_cluster`, against 0.72–0.82 at 0.2; du Noüy's
    /// equal disks were held in a box), so the hydrate runs cooler.
    #[serde(default = "d_energy")]
    pub kinetic_energy: f64,
    /// Agitation kick probability per step and disk. Default 0.02.
    #[serde(default = "d_kick")]
    pub kick_probability: f64,
    /// Local damping of the hydrate disks. Default 0.02 (du Noüy).
    #[serde(default = "d_ag_damping")]
    pub hydrate_damping: f64,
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
        check::finite("split_ratio", self.split_ratio)?;
        if self.split_ratio < 2.0 {
            bail!("`split_ratio` = {} must be ≥ 2", self.split_ratio);
        }
        if let Some(r) = self.max_radius {
            check::positive("max_radius", r)?;
        }
        check::positive("density", self.density)?;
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

    fn gamma_eff(&self) -> f64 {
        self.gamma * self.correction
    }
}

/// Mean radius of a growing hydrate disk in units of its maximum: disks
/// live between a fresh child (0.4641) and the split (1). The agitation's
/// well depth γ_eff · 2r is taken at this radius, so the hydrate is the
/// du Noüy fluid at its mean disk size.
pub const MEAN_RADIUS_RATIO: f64 = 0.5 * (1.0 + 0.464_101_615_137_754_6);

/// What one step of growth did.
pub struct GrowthStep {
    pub dt: f64,
    pub stats: crate::engine::StepStats,
    pub growth: GrowthCounts,
    pub splits: Vec<Split>,
}

/// The grow stage's slots in the stepping loop (time step from the state):
/// *before forces* the expansion of every hydrate disk, *end of step* the
/// splits. What the last step did is left in `growth` and `splits`.
pub struct GrowthHooks<'a> {
    p: &'a GrowParams,
    pub growth: GrowthCounts,
    pub splits: Vec<Split>,
}

impl<'a> GrowthHooks<'a> {
    pub fn new(p: &'a GrowParams) -> Self {
        GrowthHooks {
            p,
            growth: GrowthCounts::default(),
            splits: Vec::new(),
        }
    }
}

impl Hooks for GrowthHooks<'_> {
    fn before_forces(&mut self, scene: &mut Scene, _k: u64, dt: f64) -> Result<()> {
        let law = Growth {
            kind: ParticleKind::Hydrate,
            area_rate: self.p.area_rate * scene.box_area(),
            fract: self.p.fract,
            gamma_eff: self.p.gamma_eff(),
        };
        self.growth = growth::grow(scene, &law, dt);
        Ok(())
    }

    fn end_of_step(
        &mut self,
        scene: &mut Scene,
        _ws: &Workspace,
        _stats: &StepStats,
        _k: u64,
        _dt: f64,
    ) -> Result<Flow> {
        let p = self.p;
        self.splits = split_oversized(
            scene,
            ParticleKind::Hydrate,
            p.split_ratio,
            p.max_radius,
            p.seed,
        )?;
        Ok(Flow::Continue)
    }
}

/// One step of the grow stage through its slots (the benchmark times
/// exactly this).
pub fn growth_step(scene: &mut Scene, ws: &mut Workspace, p: &GrowParams) -> Result<GrowthStep> {
    let mut hooks = GrowthHooks::new(p);
    let (stats, _, dt) =
        stepping::step_once(scene, ws, &mut hooks, TimeStep::FromState, 0).context("grow")?;
    Ok(GrowthStep {
        dt,
        stats,
        growth: hooks.growth,
        splits: hooks.splits,
    })
}

/// The stage's telemetry and stop criterion around [`GrowthHooks`].
struct StageHooks<'a> {
    growth: GrowthHooks<'a>,
    tel: &'a mut TelemetryWriter,
    counts: GrowthCounts,
    splits: u64,
    area: f64,
    /// The grains' area with `target_of` = "grains" (else the box's, read
    /// each step).
    grain_area: Option<f64>,
}

impl StageHooks<'_> {
    fn target(&self, scene: &Scene) -> f64 {
        self.growth.p.target_area_fraction * self.grain_area.unwrap_or_else(|| scene.box_area())
    }
}

impl Hooks for StageHooks<'_> {
    fn before_forces(&mut self, scene: &mut Scene, k: u64, dt: f64) -> Result<()> {
        self.growth.before_forces(scene, k, dt)
    }

    fn end_of_step(
        &mut self,
        scene: &mut Scene,
        ws: &Workspace,
        stats: &StepStats,
        k: u64,
        dt: f64,
    ) -> Result<Flow> {
        self.growth.end_of_step(scene, ws, stats, k, dt)?;
        self.counts.add(&self.growth.growth);
        report_bond_breaks(self.tel, scene.step, stats)?;
        for s in std::mem::take(&mut self.growth.splits) {
            self.splits += 1;
            self.tel.event(
                scene.step,
                "split",
                serde_json::json!({"parent": s.parent, "children": s.children, "radius": s.radius}),
            )?;
        }
        self.area = hydrate_area(scene);
        Ok(if self.area >= self.target(scene) {
            Flow::Stop
        } else {
            Flow::Continue
        })
    }

    fn output(&mut self, scene: &Scene, stats: &StepStats, _k: u64, dt: f64) -> Result<()> {
        let sc = record(scene, scene.particles.solid_area(), stats);
        let area = self.area;
        self.tel.record(
            TOPIC,
            scene.step,
            &GrowthRecord {
                step: scene.step,
                time: scene.time,
                dt,
                hydrate_area: area,
                hydrate_fraction: area / scene.box_area(),
                hydrate_disks: scene
                    .particles
                    .kind
                    .iter()
                    .filter(|k| **k == ParticleKind::Hydrate)
                    .count() as u32,
                splits: self.splits,
                by_rate: self.counts.by_rate,
                by_energy: self.counts.by_energy,
                by_motion: self.counts.by_motion,
                stress_xx: sc.stress_right,
                stress_yy: sc.stress_top,
                porosity: sc.porosity,
                void_ratio: sc.void_ratio,
            },
        )?;
        self.tel.scalars(&sc)?;
        self.counts = GrowthCounts::default();
        self.splits = 0;
        Ok(())
    }
}

/// One record of the growth channel.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct GrowthRecord {
    pub step: u64,
    pub time: f64,
    pub dt: f64,
    pub hydrate_area: f64,
    pub hydrate_fraction: f64,
    pub hydrate_disks: u32,
    pub splits: u64,
    pub by_rate: u64,
    pub by_energy: u64,
    pub by_motion: u64,
    pub stress_xx: f64,
    pub stress_yy: f64,
    pub porosity: f64,
    pub void_ratio: f64,
}

/// A scene with no particles in a rigid square box of side `side` (walls
/// 1e9 N/m, overlap bound 1.0): where a free hydrate cluster grows in zero
/// gravity (set `max_radius`); used by `tests/grow.rs` and
/// `examples/free_cluster`.
pub fn empty_box(side: f64) -> Scene {
    Scene::new(
        crate::model::Particles::default(),
        vec![],
        crate::model::WallSet::rectangle(side, side, 1e9, 0.0, 0.0),
        crate::model::Settings {
            max_overlap_ratio: 1.0,
            ..crate::model::Settings::default()
        },
        1,
    )
}

/// Indices of the grains (every disk that is not hydrate).
fn grains(scene: &Scene) -> Vec<usize> {
    let k = &scene.particles.kind;
    (0..k.len())
        .filter(|&i| k[i] != ParticleKind::Hydrate)
        .collect()
}

/// Hydrate area of a scene, m² per metre depth.
pub fn hydrate_area(scene: &Scene) -> f64 {
    let p = &scene.particles;
    (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Hydrate)
        .map(|i| PI * p.radius[i] * p.radius[i])
        .sum()
}

/// Seed bytes of the nucleation draws.
fn nucleation_point(seed: u64, k: u64) -> Vector2<f64> {
    let mut s = [0u8; 32];
    s[..8].copy_from_slice(&seed.to_le_bytes());
    s[8..16].copy_from_slice(b"nucleate");
    let mut g = ChaCha8Rng::from_seed(s);
    g.set_stream(k);
    let unit = |x: u64| (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
    Vector2::new(unit(g.next_u64()), unit(g.next_u64()))
}

/// The box-relative point (fractions) as coordinates.
fn in_box(scene: &Scene, f: Vector2<f64>) -> Vector2<f64> {
    let w = &scene.walls.walls;
    let (x0, y0) = (w[0].position, w[2].position);
    Vector2::new(
        x0 + f.x * scene.walls.width(),
        y0 + f.y * scene.walls.height(),
    )
}

/// Add the hydrate kind to the scene: material, surface tension and
/// agitation (idempotent, so a continued growth finds the same set-up).
/// Returns (material index, max radius of a disk in the emptiest place).
fn install_hydrate(scene: &mut Scene, p: &GrowParams) -> Result<(u32, f64)> {
    let g_eff = p.gamma_eff();
    let parts = &scene.particles;
    let grain = grains(scene);
    let grain_min = grain
        .iter()
        .map(|&i| parts.radius[i])
        .fold(f64::INFINITY, f64::min);
    let r_max = match (p.max_radius, grain_min.is_finite()) {
        (Some(r), _) => r,
        (None, true) => grain_min / p.split_ratio,
        (None, false) => {
            bail!("a scene without grains needs `max_radius` (m) for the hydrate disks")
        }
    };
    let k = p.stiffness.unwrap_or_else(|| {
        let mie = OVERLAP_STIFFNESS_FACTOR * 42.0 * g_eff / (2.0 * r_max);
        // A grain pressing with the force it carries at the sample stress,
        // F ≈ σ · 2 r̄ (per metre depth), indents a disk of r_max by at most
        // a tenth of its radius. A rigid plate carries the force of its
        // whole length: its member radius times its member count.
        let body_radius = |i: usize| match parts.clump[i] {
            Some(c) => parts.radius[i] * scene.clumps[c as usize].members.len() as f64,
            None => parts.radius[i],
        };
        let r_mean = grain.iter().map(|&i| body_radius(i)).sum::<f64>() / grain.len().max(1) as f64;
        let stress = p.stress.unwrap_or(0.0).max(
            (0..scene.walls.walls.len())
                .filter_map(|w| scene.servo_of(w).map(|s| s.target_stress))
                .fold(0.0, f64::max),
        );
        mie.max(stress * 2.0 * r_mean / (0.1 * r_max))
    });
    let mat = Material {
        kn: k,
        ks: k,
        friction: p.friction,
        density: p.density,
    };
    let index = match scene.materials.iter().position(|m| *m == mat) {
        Some(i) => i,
        None => {
            scene.materials.push(mat);
            scene.materials.len() - 1
        }
    };
    scene.set_surface_tension(SurfaceTension {
        kind: ParticleKind::Hydrate,
        gamma: p.gamma,
        correction: p.correction,
        cutoff: p.cutoff,
    });
    // Hydrate meets grains by plain contact (unless the input says else).
    if scene
        .interactions
        .law(ParticleKind::Sediment, ParticleKind::Hydrate)
        .is_none()
    {
        scene.interactions.set(
            ParticleKind::Sediment,
            ParticleKind::Hydrate,
            PairLaw::LinearContact,
        );
    }
    scene.set_agitation(Agitation {
        kind: ParticleKind::Hydrate,
        target_energy: p.kinetic_energy * g_eff * 2.0 * MEAN_RADIUS_RATIO * r_max,
        kick_probability: p.kick_probability,
        damping: p.hydrate_damping,
        seed: p.seed,
    });
    Ok((index as u32, r_max))
}

/// A placed nucleus: id, position, radius and the radius of its pore.
struct Nucleus {
    id: u32,
    pos: Vector2<f64>,
    radius: f64,
    pore: f64,
}

/// Place the nuclei.
fn nucleate(scene: &mut Scene, p: &GrowParams, material: u32, r_max: f64) -> Result<Vec<Nucleus>> {
    let parts = &scene.particles;
    let grain_max = grains(scene)
        .into_iter()
        .map(|i| parts.radius[i])
        .fold(0.0_f64, f64::max);
    // Search one largest grain radius around the point (the pore it is in
    // or next to); without grains, the point itself.
    let search = if grain_max > 0.0 { grain_max } else { 0.0 };
    let r_seed = p.seed_radius * r_max;
    let mut placed: Vec<Nucleus> = Vec::new();
    let attempts = 100 * p.nuclei as u64;
    let mut k = 0u64;
    while (placed.len() as u32) < p.nuclei {
        if k >= attempts.max(1) {
            bail!(
                "placed {} of {} nuclei in {attempts} draws: too few free pores of radius ≥ {:.3e} m (lower `nuclei` or `seed_radius`)",
                placed.len(),
                p.nuclei,
                r_seed
            );
        }
        let f = if p.nuclei == 1 {
            Vector2::new(p.near[0], p.near[1])
        } else {
            nucleation_point(p.seed, k)
        };
        k += 1;
        let target = in_box(scene, f);
        let s = &*scene;
        let (q, pore) = if search > 0.0 {
            largest_pore_near(s, target, search, |i| {
                s.particles.kind[i] == ParticleKind::Hydrate
            })
        } else {
            let c = crate::engine::pores::clearance(s, target, |_| false);
            (target, c)
        };
        let taken = placed.iter().any(|n| (n.pos - q).norm() < n.pore.max(pore));
        if pore <= r_seed || taken {
            if p.nuclei == 1 {
                bail!(
                    "the largest pore near `near` = {:?} has radius {:.3e} m, too small for a nucleus of {:.3e} m (`seed_radius` × max radius)",
                    p.near,
                    pore,
                    r_seed
                );
            }
            continue;
        }
        let i = scene.insert_particle(NewParticle {
            pos: q,
            vel: Vector2::zeros(),
            omega: 0.0,
            radius: r_seed,
            density: p.density,
            material,
            kind: ParticleKind::Hydrate,
        })?;
        placed.push(Nucleus {
            id: scene.particles.id[i],
            pos: q,
            radius: r_seed,
            pore,
        });
    }
    Ok(placed)
}

/// Largest rate the Δr limits can sustain once the hydrate covers
/// `area` with disks of a typical radius r̄ (0.75 r_max): every disk at its
/// motion limit, Σ 2π r Δr_t / Δt = 2 A Δr_t(r̄) / (r̄ Δt), m²/s.
fn sustainable_rate(area: f64, r_max: f64, p: &GrowParams, dt: f64) -> f64 {
    let r = 0.75 * r_max;
    let dre = growth::energy_limit(r, p.fract);
    let m = p.density * PI * r * r;
    let drt = growth::motion_limit(dre, growth::overlap_stiffness(r, p.gamma_eff()), m, dt);
    2.0 * area * dre.min(drt) / (r * dt)
}

pub fn run(input: &Scene, p: &GrowParams, tel: &mut TelemetryWriter) -> Result<Scene> {
    tel.add_channel(TOPIC, "clathrate.Growth", SCHEMA)?;
    let mut scene = input.clone();
    let (material, r_max) = install_hydrate(&mut scene, p)?;
    let box_area = scene.box_area();
    if p.nuclei == 0 {
        if !scene.particles.kind.contains(&ParticleKind::Hydrate) {
            bail!("`nuclei` = 0 continues existing hydrate, but the input scene has none");
        }
    } else {
        for n in nucleate(&mut scene, p, material, r_max)? {
            tel.event(
                scene.step,
                "nucleation",
                serde_json::json!({"id": n.id, "x": n.pos.x, "y": n.pos.y, "radius": n.radius, "pore_radius": n.pore}),
            )?;
        }
    }
    scene.check_interactions()?;
    let dt0 = time_step(&scene).context("grow: no free particle to integrate")?;
    let area_rate = p.area_rate * box_area;
    let grain_area = match p.target_of {
        TargetOf::Box => None,
        TargetOf::Grains => {
            let a: f64 = grains(&scene)
                .into_iter()
                .map(|i| PI * scene.particles.radius[i] * scene.particles.radius[i])
                .sum();
            if a == 0.0 {
                bail!("`target_of` = \"grains\" needs grains in the scene");
            }
            Some(a)
        }
    };
    let target = p.target_area_fraction * grain_area.unwrap_or(box_area);
    let most = sustainable_rate(target, r_max, p, dt0);
    if area_rate > most {
        bail!(
            "`area_rate` = {:.3e} 1/s asks for {:.3e} m²/s, more than the Δr limits (eq. 15/17) allow even at the target area ({:.3e} m²/s): lower `area_rate` below {:.3e}",
            p.area_rate,
            area_rate,
            most,
            most / box_area
        );
    }
    match p.walls {
        WallControl::Keep => {}
        WallControl::Rigid => {
            for w in 0..scene.walls.walls.len() {
                scene.set_servo(w, None);
                scene.walls.walls[w].velocity = 0.0;
            }
        }
        WallControl::Servo => {
            // The wall speed cap from the sediment alone, so it does not
            // depend on where growth stood when the stage started.
            let parts = &scene.particles;
            let grains = grains(&scene);
            let r_min = grains
                .iter()
                .map(|&i| parts.radius[i])
                .fold(f64::INFINITY, f64::min);
            let dt_grain = grains
                .iter()
                .map(|&i| {
                    let m = &scene.materials[parts.material[i] as usize];
                    (parts.mass(i) / m.kn.max(m.ks)).sqrt()
                })
                .fold(f64::INFINITY, f64::min)
                * scene.settings.dt_safety;
            if !(r_min.is_finite() && dt_grain.is_finite()) {
                bail!("`walls` = \"servo\" needs grains in the scene");
            }
            for w in [TOP, RIGHT] {
                scene.set_servo(
                    w,
                    Some(Servo {
                        target_stress: p.stress.expect("validated"),
                        gain: p.gain,
                        max_speed: p.max_wall_step * r_min / dt_grain,
                    }),
                );
            }
        }
    }
    let mut hooks = StageHooks {
        growth: GrowthHooks::new(p),
        tel,
        counts: GrowthCounts::default(),
        splits: 0,
        area: 0.0,
        grain_area,
    };
    let (steps, done) = stepping::run(
        &mut scene,
        &mut Workspace::default(),
        &mut hooks,
        TimeStep::FromState,
        p.max_steps,
        p.telemetry_every,
    )
    .context("grow")?;
    let tel = hooks.tel;
    let area = hydrate_area(&scene);
    if !done {
        bail!(
            "grow did not reach `target_area_fraction` = {} within `max_steps` = {} (hydrate area {:.4e} of the target): raise `max_steps` or `area_rate`",
            p.target_area_fraction,
            p.max_steps,
            area / target
        );
    }
    tel.event(
        scene.step,
        "stop",
        serde_json::json!({
            "reason": "target_area_fraction",
            "target_area": target,
            "steps": steps,
            "hydrate_area": area,
            "hydrate_fraction": area / scene.box_area(),
            "hydrate_disks": scene.particles.kind.iter().filter(|k| **k == ParticleKind::Hydrate).count(),
            "max_radius_floor": max_radii(&scene, ParticleKind::Hydrate, p.split_ratio, p.max_radius)
                .iter().cloned().filter(|r| *r > 0.0).fold(f64::INFINITY, f64::min),
        }),
    )?;
    Ok(scene)
}

/// Damping, time step, overlap bound and the wall control are this
/// stage's own: the runner gives the output the input's back.
impl StageKnobs for GrowParams {
    fn integration(&self) -> Integration {
        Integration {
            damping: self.damping,
            dt_safety: self.dt_safety,
            max_overlap_ratio: Some(self.max_overlap_ratio),
            scoped_walls: true,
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
            let grain = (0..p.len())
                .filter(|&i| p.kind[i] != ParticleKind::Hydrate)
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
