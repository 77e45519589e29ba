//! Stage `tension`: the mechanical surface tension of the grown hydrate's
//! fluid at the state growth uses (issue 18, item 4) — the Kirkwood–Buff
//! route on a flat interface and the Laplace route on free drops, from
//! the pressure tensor of `experiments::pressure_tensor`.
//!
//! The material is the grow stage's (`HydrateLaw`: its γ, correction, 3σ
//! cutoff, kick probability, damping), radii uniform in [0.4641, 1] r_max
//! (between a fresh child and a split), agitated at `agitation` well
//! depths. Disks start on a triangular lattice of spacing 1.6 r_max (near
//! the liquid's) and relax for `equilibrate` steps; over `hold` steps a
//! sample every `every` steps, averaged in `blocks` blocks (standard
//! errors from the spread of the block means).
//!
//! - **Slab** (Kirkwood–Buff): a strip `slab_width` r_max wide, periodic
//!   along x (`model::PeriodicX`), with a liquid band `slab_thickness`
//!   r_max thick across it and vapour above and below (rigid walls at
//!   three thicknesses apart, far in the vapour). The profile of P_N = P_yy
//!   and P_T = P_xx in bins of `bin` r_max about the band's centre gives
//!   γ = ½ ∫ (P_N − P_T) dy over both interfaces, the bulk pressure in the
//!   band's middle half and the vapour pressure beyond it. In a flat
//!   system P_N must be the same at every height, and the bulk pressure
//!   equal the vapour's: the check on the estimator the drops use.
//! - **Drops** (Laplace): circular bodies of radius `radii` r_max in a free
//!   box, P_in over the body's bulk (the disk of radius max(R/2, R − 8
//!   r_max) about its centre, R from its radius of gyration), P_out
//!   over a ring in the vapour, R the equimolar radius √(N / π ρ_in);
//!   ΔP = γ / R, so the slope of ΔP against 1/R over the radii is γ.

use super::hydrate_box::{d_rescale_steps, hydrate_law_of, Thermostat};
use super::phase::sample;
use super::pressure_tensor::{in_ring, mean_velocity, mie_pairs, pressure, profile_y};
use crate::budget::{Budgeted, Need};
use crate::check;
use crate::engine::{step, time_step, Workspace};
use crate::model::{Fix, KindId, Particles, PeriodicX, RngState, Scene};
use crate::stages::grow::params::{
    d_ag_damping as d_damping, d_correction, d_cutoff, d_density, d_gamma, d_kick,
};
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Context, Result};
use nalgebra::{Matrix2, Vector2};
use rand::RngExt;
use serde::{Deserialize, Serialize};

pub const SLAB_TOPIC: &str = "/clathrate/tension/slab";
pub const DROP_TOPIC: &str = "/clathrate/tension/drop";
const SLAB_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"clathrate.SlabResult","type":"object","description":"Kirkwood-Buff slab: tensions in N/m (J/m^2 times unit depth), pressures in N/m, densities in 1/m^2, profile rows [y (m, from the band's centre), P_N, P_T, number density]"}"#;
const DROP_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"clathrate.DropResult","type":"object","description":"Laplace drop: radii in m, pressures in N/m"}"#;

/// Smallest radius as a share of r_max (a fresh child; as `melting`).
const R_MIN_RATIO: f64 = 0.464_1;
/// Lattice spacing of the initial state, in r_max.
const SPACING: f64 = 1.6;

fn d_r_max() -> f64 {
    1e-6
}
fn d_agitation() -> f64 {
    0.4
}
fn d_slab_width() -> f64 {
    48.0
}
fn d_slab_thickness() -> f64 {
    32.0
}
fn d_radii() -> Vec<f64> {
    vec![10.0, 20.0, 40.0]
}
fn d_seeds() -> Vec<u64> {
    vec![1, 2, 3, 4]
}
fn d_equilibrate() -> u64 {
    20_000
}
fn d_hold() -> u64 {
    100_000
}
fn d_every() -> u64 {
    20
}
fn d_blocks() -> u32 {
    10
}
fn d_bin() -> f64 {
    1.0
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TensionParams {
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
    /// Mean kinetic energy per disk, well depths γ_eff · 2r̄.
    #[serde(default = "d_agitation")]
    pub agitation: f64,
    #[serde(default = "d_kick")]
    pub kick_probability: f64,
    #[serde(default = "d_damping")]
    pub damping: f64,
    #[serde(default = "d_density")]
    pub density: f64,
    /// How the temperature is held: `kicks` (the thesis' agitation) or
    /// `rescale` (stochastic velocity rescaling, no local damping).
    #[serde(default)]
    pub thermostat: Thermostat,
    /// Relaxation time of `rescale`, steps.
    #[serde(default = "d_rescale_steps")]
    pub rescale_steps: f64,
    /// Period of the slab's strip and the band's thickness, r_max
    /// (`slab_thickness` = 0: no slab).
    #[serde(default = "d_slab_width")]
    pub slab_width: f64,
    #[serde(default = "d_slab_thickness")]
    pub slab_thickness: f64,
    /// Radii of the drops, r_max (empty: no drop).
    #[serde(default = "d_radii")]
    pub radii: Vec<f64>,
    #[serde(default = "d_seeds")]
    pub seeds: Vec<u64>,
    #[serde(default = "d_equilibrate")]
    pub equilibrate: u64,
    #[serde(default = "d_hold")]
    pub hold: u64,
    /// Steps between samples of the hold.
    #[serde(default = "d_every")]
    pub every: u64,
    /// Blocks the samples are averaged in (standard errors).
    #[serde(default = "d_blocks")]
    pub blocks: u32,
    /// Bin height of the slab's profile, r_max.
    #[serde(default = "d_bin")]
    pub bin: f64,
}

impl TensionParams {
    pub fn validate(&self) -> Result<()> {
        check::positive("gamma", self.gamma)?;
        check::correction(self.correction)?;
        check::cutoff(self.cutoff)?;
        if self.cutoff.is_none() {
            bail!("`cutoff` must be set: the pressure tensor sums pairs within it");
        }
        check::positive("r_max", self.r_max)?;
        check::positive("agitation", self.agitation)?;
        check::in_range("kick_probability", self.kick_probability, 1e-9, 1.0)?;
        if !(0.0..1.0).contains(&self.damping) {
            bail!("`damping` = {} is out of range [0, 1)", self.damping);
        }
        check::positive("density", self.density)?;
        check::in_range("rescale_steps", self.rescale_steps, 1.0, 1e9)?;
        check::non_negative("slab_thickness", self.slab_thickness)?;
        if self.slab_thickness > 0.0 {
            // Three list cells across the period (`PeriodicX`).
            let cell = 2.0 * self.cutoff.unwrap_or(3.0) + R_MIN_RATIO;
            if !(self.slab_width >= 3.0 * cell && self.slab_width <= 2000.0) {
                bail!(
                    "`slab_width` = {} r_max is out of range [{:.1}, 2000] (three interaction ranges at this cutoff)",
                    self.slab_width,
                    3.0 * cell
                );
            }
            check::in_range("slab_thickness", self.slab_thickness, 8.0, 1000.0)?;
        }
        for &r in &self.radii {
            check::in_range("radii", r, 4.0, 200.0)?;
        }
        if self.slab_thickness == 0.0 && self.radii.is_empty() {
            bail!("nothing to measure: `slab_thickness` = 0 and `radii` is empty");
        }
        if self.seeds.is_empty() {
            bail!("`seeds` must not be empty");
        }
        if self.every == 0 || self.blocks < 2 || (self.hold / self.every) < self.blocks as u64 {
            bail!(
                "`hold` = {}, `every` = {} and `blocks` = {} need every ≥ 1, blocks ≥ 2 and at least one sample per block",
                self.hold,
                self.every,
                self.blocks
            );
        }
        check::in_range("bin", self.bin, 0.05, 10.0)
    }
}

/// What one slab measured (SI: tensions and 2D pressures in N/m).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SlabResult {
    pub seed: u64,
    pub disks: u32,
    /// Period of the strip, m.
    pub width: f64,
    /// Kirkwood–Buff γ = ½ ∫ (P_N − P_T) dy and its standard error.
    pub gamma_kb: f64,
    pub gamma_kb_se: f64,
    /// The input γ (γ · correction is the law's scale; this is γ).
    pub gamma_input: f64,
    /// Pressure in the band's middle half, and in the vapour.
    pub p_bulk: f64,
    pub p_bulk_se: f64,
    pub p_vapour: f64,
    pub p_vapour_se: f64,
    /// P_N in the interface zones (|y| between T/4 and T/2 + 4 r_max)
    /// minus the bulk's: zero in mechanical equilibrium.
    pub p_normal_interface_minus_bulk: f64,
    pub p_normal_interface_minus_bulk_se: f64,
    /// P_N − P_T in the band's middle half: zero in a liquid (a solid
    /// band may hold a stress the strip imposes).
    pub bulk_anisotropy: f64,
    pub bulk_anisotropy_se: f64,
    /// The block means of γ_KB in hold order (a drift shows here).
    pub gamma_kb_blocks: Vec<f64>,
    /// Number densities of the liquid (middle half) and vapour, 1/m².
    pub rho_liquid: f64,
    pub rho_vapour: f64,
    /// Equimolar thickness of the band, m.
    pub thickness: f64,
    /// Mean over the hold: [y, P_N, P_T, number density] per bin.
    pub profile: Vec<[f64; 4]>,
    /// Mean kinetic energy per disk of the band about its drift, J per
    /// unit depth (k_B T of the 2D ensemble).
    pub kinetic_temperature: f64,
    /// The interfaces' capillary waves: per mode k = 1 … [`CAPILLARY_MODES`]
    /// (q = 2πk / width), ⟨|h_k|²⟩ over both interfaces, m², with h(x) the
    /// outermost band disk's height in columns 2 r_max wide.
    pub capillary_spectrum: Vec<f64>,
    /// Capillary-wave tension k_B T / (width · ⟨q² |h_q|²⟩) over those
    /// modes (equipartition of γ ∫ h'² dx / 2), N/m, and its error.
    pub gamma_capillary: f64,
    pub gamma_capillary_se: f64,
}

/// Modes of the slab's interfaces the capillary-wave tension is read
/// from: the longest waves, where the columns' roughness (white noise
/// spread evenly over the modes) is smallest against kT / γ L q².
pub const CAPILLARY_MODES: usize = 3;

/// What one drop measured.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DropResult {
    pub seed: u64,
    /// The radius asked for, r_max.
    pub radius_set: f64,
    pub disks: u32,
    /// Disks in the body (mean over the hold).
    pub body: f64,
    /// Equimolar radius √(N / π ρ_in), m.
    pub radius: f64,
    pub p_in: f64,
    pub p_in_se: f64,
    pub p_out: f64,
    pub p_out_se: f64,
    /// P_in − P_out and its standard error (block means of the difference).
    pub dp: f64,
    pub dp_se: f64,
    /// Square root of the ratio of the body's principal second moments
    /// (1 for a round body), at the end of the hold.
    pub aspect_ratio: f64,
    pub rho_in: f64,
    /// Mean kinetic energy per body disk about the body's drift, J per
    /// unit depth (k_B T of the 2D ensemble).
    pub kinetic_temperature: f64,
    /// ⟨c²⟩ of the body's n = 2 shape mode, c = (λ₁ − λ₂) / 2(λ₁ + λ₂)
    /// from its second moments (r(θ) = R (1 + c cos 2(θ − φ))), and its
    /// standard error.
    pub shape_mode2: f64,
    pub shape_mode2_se: f64,
    /// Capillary-wave tension 2 k_B T / (3π R ⟨c²⟩), N/m, and its error
    /// (from ⟨c²⟩'s): equipartition of the perimeter's n = 2 mode.
    pub gamma_capillary: f64,
    pub gamma_capillary_se: f64,
    /// Steps for the n = 2 mode's autocorrelation to fall below 1/e
    /// (the shape's relaxation time; NaN if it never does in the hold).
    pub shape_relaxation_steps: f64,
}

/// Block means' mean and standard error of a sampled series (the spread
/// of the means of `blocks` consecutive blocks; NaN with fewer samples).
pub fn block_mean_se(v: &[f64], blocks: usize) -> (f64, f64) {
    let per = v.len() / blocks.max(1);
    if per == 0 || blocks < 2 {
        return (v.iter().sum::<f64>() / v.len() as f64, f64::NAN);
    }
    let means: Vec<f64> = (0..blocks)
        .map(|b| v[b * per..(b + 1) * per].iter().sum::<f64>() / per as f64)
        .collect();
    let b = blocks as f64;
    let m = means.iter().sum::<f64>() / b;
    let var = means.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (b - 1.0);
    (m, (var / b).sqrt())
}

/// Radii uniform in [R_MIN_RATIO, 1] r_max.
fn radius(rng: &mut rand_chacha::ChaCha8Rng, r_max: f64) -> f64 {
    r_max * (R_MIN_RATIO + (1.0 - R_MIN_RATIO) * rng.random::<f64>())
}

/// The slab's scene: the band across a periodic strip.
pub fn slab(p: &TensionParams, seed: u64) -> Result<Scene> {
    let mut rng = RngState::from_seed_u64(seed).generator();
    let d = SPACING * p.r_max;
    let cols = (p.slab_width / SPACING).round().max(3.0) as usize;
    let width = cols as f64 * d;
    let rows = (p.slab_thickness / (SPACING * 3f64.sqrt() / 2.0))
        .round()
        .max(2.0) as usize;
    let height = 3.0 * p.slab_thickness * p.r_max;
    let y0 = 0.5 * height - 0.5 * (rows - 1) as f64 * d * 3f64.sqrt() / 2.0;
    let mut parts = Particles::default();
    for row in 0..rows {
        for col in 0..cols {
            let x = d * (col as f64 + 0.25 + 0.5 * (row % 2) as f64);
            let y = y0 + d * 3f64.sqrt() / 2.0 * row as f64;
            let id = parts.len() as u32;
            let r = radius(&mut rng, p.r_max);
            parts.push(
                id,
                Vector2::new(x, y),
                Vector2::zeros(),
                0.0,
                r,
                p.density,
                KindId(0),
            );
        }
    }
    let mut s = p.law().scene(parts, width, height, p.agitation, seed)?;
    s.fixes.push(Fix::Periodic(PeriodicX {
        lo: 0.0,
        length: width,
    }));
    s.check_interactions()?;
    Ok(s)
}

/// A drop of `radius` r_max in the middle of a free box.
pub fn drop(p: &TensionParams, radius_set: f64, seed: u64) -> Result<Scene> {
    let mut rng = RngState::from_seed_u64(seed ^ radius_set.to_bits()).generator();
    let d = SPACING * p.r_max;
    let big_r = radius_set * p.r_max;
    let side = (4.0 * radius_set + 40.0) * p.r_max;
    let c = Vector2::repeat(0.5 * side);
    let n = (big_r / d).ceil() as i32 + 1;
    let mut parts = Particles::default();
    for r in -n..=n {
        for q in -2 * n..=2 * n {
            let at = c + super::lattice::site(q, r, d);
            if (at - c).norm() <= big_r {
                let id = parts.len() as u32;
                let rad = radius(&mut rng, p.r_max);
                parts.push(id, at, Vector2::zeros(), 0.0, rad, p.density, KindId(0));
            }
        }
    }
    p.law().scene(parts, side, side, p.agitation, seed)
}

/// Relax `s` and sample it every `every` steps of the hold.
fn hold(
    p: &TensionParams,
    s: &mut Scene,
    mut each: impl FnMut(&Scene) -> Result<()>,
) -> Result<()> {
    let dt = time_step(s).context("no free disk")?;
    let mut ws = Workspace::default();
    ws.skip_scalars = true;
    for _ in 0..p.equilibrate {
        step(s, &mut ws, dt)?;
    }
    let samples = p.hold / p.every;
    for _ in 0..samples {
        for _ in 0..p.every {
            step(s, &mut ws, dt)?;
        }
        each(s)?;
    }
    Ok(())
}

/// Run one slab and measure it.
pub fn measure_slab(p: &TensionParams, seed: u64) -> Result<(SlabResult, Scene)> {
    let mut s = slab(p, seed)?;
    let width = s.periodic_x().expect("the slab is periodic").length;
    let height = s.walls.height();
    let h = p.bin * p.r_max;
    let bins = (height / h).ceil() as usize;
    let half = 0.5 * bins as f64 * h;
    let t_set = p.slab_thickness * p.r_max;
    let (mut gamma, mut bulk, mut vapour, mut interface) = (vec![], vec![], vec![], vec![]);
    let mut anisotropy = vec![];
    let (mut rho_l, mut rho_v) = (vec![], vec![]);
    let mut mean_profile = vec![[0.0; 4]; bins];
    let all: Vec<usize> = (0..s.particles.len()).collect();
    let columns = ((width / (2.0 * p.r_max)).round() as usize).max(2 * CAPILLARY_MODES + 2);
    let (mut kt, mut waves, mut spectrum) = (vec![], vec![], vec![0.0; CAPILLARY_MODES]);
    hold(p, &mut s, |s| {
        let body = sample(&s.particles, KindId(0)).body;
        let ub = mean_velocity(s, &body);
        kt.push(kinetic_energy_about(s, &body, ub) / body.len() as f64);
        let band: Vec<Vector2<f64>> = body.iter().map(|&i| s.particles.pos[i]).collect();
        if let Some(h2) = interface_modes(&band, width, columns) {
            let mut x = 0.0;
            for (k, v) in h2.iter().enumerate() {
                let q = std::f64::consts::TAU * (k + 1) as f64 / width;
                spectrum[k] += v;
                x += q * q * v / CAPILLARY_MODES as f64;
            }
            waves.push(x);
        }
        let pairs = mie_pairs(s, KindId(0)).context("the slab's Mie law")?;
        let u = mean_velocity(s, &all);
        let yc = s.particles.pos.iter().map(|q| q.y).sum::<f64>() / all.len() as f64;
        let (tensor, density) = profile_y(s, &pairs, u, yc - half, h, bins, width);
        let mid = |k: usize| (k as f64 + 0.5) * h - half;
        let mean_over = |pick: &dyn Fn(f64) -> bool, f: &dyn Fn(&Matrix2<f64>, f64) -> f64| {
            let (mut sum, mut n) = (0.0, 0.0);
            for k in 0..bins {
                if pick(mid(k).abs()) {
                    sum += f(&tensor[k], density[k]);
                    n += 1.0;
                }
            }
            sum / n
        };
        gamma.push(
            0.5 * tensor
                .iter()
                .map(|t| (t[(1, 1)] - t[(0, 0)]) * h)
                .sum::<f64>(),
        );
        let in_bulk = |y: f64| y < 0.25 * t_set;
        let in_vapour = |y: f64| y > 0.5 * t_set + 8.0 * p.r_max;
        let in_interface = |y: f64| y >= 0.25 * t_set && y < 0.5 * t_set + 4.0 * p.r_max;
        bulk.push(mean_over(&in_bulk, &|t, _| pressure(t)));
        anisotropy.push(mean_over(&in_bulk, &|t, _| t[(1, 1)] - t[(0, 0)]));
        vapour.push(mean_over(&in_vapour, &|t, _| pressure(t)));
        interface.push(
            mean_over(&in_interface, &|t, _| t[(1, 1)]) - mean_over(&in_bulk, &|t, _| t[(1, 1)]),
        );
        rho_l.push(mean_over(&in_bulk, &|_, n| n));
        rho_v.push(mean_over(&in_vapour, &|_, n| n));
        for k in 0..bins {
            mean_profile[k][0] = mid(k);
            mean_profile[k][1] += tensor[k][(1, 1)];
            mean_profile[k][2] += tensor[k][(0, 0)];
            mean_profile[k][3] += density[k];
        }
        Ok(())
    })?;
    let b = p.blocks as usize;
    let samples = gamma.len() as f64;
    for row in mean_profile.iter_mut() {
        for v in row.iter_mut().skip(1) {
            *v /= samples;
        }
    }
    let (gamma_kb, gamma_kb_se) = block_mean_se(&gamma, b);
    let (p_bulk, p_bulk_se) = block_mean_se(&bulk, b);
    let (p_vapour, p_vapour_se) = block_mean_se(&vapour, b);
    let (pn, pn_se) = block_mean_se(&interface, b);
    let (bulk_anisotropy, bulk_anisotropy_se) = block_mean_se(&anisotropy, b);
    let per = gamma.len() / b;
    let gamma_kb_blocks = (0..b)
        .map(|k| gamma[k * per..(k + 1) * per].iter().sum::<f64>() / per as f64)
        .collect();
    let (rho_liquid, _) = block_mean_se(&rho_l, b);
    let kt_m = block_mean_se(&kt, b).0;
    let (w_m, w_se) = block_mean_se(&waves, b);
    let gamma_cw = kt_m / (width * w_m);
    let (rho_vapour, _) = block_mean_se(&rho_v, b);
    let n = s.particles.len() as f64;
    let result = SlabResult {
        seed,
        disks: s.particles.len() as u32,
        width,
        gamma_kb,
        gamma_kb_se,
        gamma_input: p.gamma,
        p_bulk,
        p_bulk_se,
        p_vapour,
        p_vapour_se,
        p_normal_interface_minus_bulk: pn,
        p_normal_interface_minus_bulk_se: pn_se,
        bulk_anisotropy,
        bulk_anisotropy_se,
        gamma_kb_blocks,
        rho_liquid,
        rho_vapour,
        thickness: (n - rho_vapour * width * height) / ((rho_liquid - rho_vapour) * width),
        profile: mean_profile,
        kinetic_temperature: kt_m,
        capillary_spectrum: spectrum
            .iter()
            .map(|v| v / waves.len().max(1) as f64)
            .collect(),
        gamma_capillary: gamma_cw,
        gamma_capillary_se: gamma_cw * w_se / w_m,
    };
    Ok((result, s))
}

/// ⟨|h_k|²⟩ of the band's two interfaces (mean of the two), k = 1 …
/// [`CAPILLARY_MODES`]: h in each of `columns` columns across the period
/// is the highest (lowest) band disk's height, about the interface's mean
/// (k = 0 left out). `None` if a column holds no band disk.
fn interface_modes(band: &[Vector2<f64>], width: f64, columns: usize) -> Option<Vec<f64>> {
    let (mut top, mut bottom) = (
        vec![f64::NEG_INFINITY; columns],
        vec![f64::INFINITY; columns],
    );
    for q in band {
        let j = ((q.x.rem_euclid(width) / width * columns as f64) as usize).min(columns - 1);
        top[j] = top[j].max(q.y);
        bottom[j] = bottom[j].min(q.y);
    }
    if top.iter().any(|t| !t.is_finite()) {
        return None;
    }
    let power = |h: &[f64], k: usize| {
        let (mut re, mut im) = (0.0, 0.0);
        for (j, y) in h.iter().enumerate() {
            let phase = std::f64::consts::TAU * k as f64 * (j as f64 + 0.5) / columns as f64;
            re += y * phase.cos();
            im -= y * phase.sin();
        }
        (re * re + im * im) / (columns * columns) as f64
    };
    Some(
        (1..=CAPILLARY_MODES)
            .map(|k| 0.5 * (power(&top, k) + power(&bottom, k)))
            .collect(),
    )
}

/// Σ ½ m |v − u|² over the disks `of`.
fn kinetic_energy_about(s: &Scene, of: &[usize], u: Vector2<f64>) -> f64 {
    of.iter()
        .map(|&i| 0.5 * s.particles.mass(i) * (s.particles.vel[i] - u).norm_squared())
        .sum()
}

/// The n = 2 shape mode (a₂, b₂) of a body from its second-moment tensor:
/// for r(θ) = R (1 + a₂ cos 2θ + b₂ sin 2θ), to first order,
/// M_xx − M_yy = π R⁴ a₂ and 2 M_xy = π R⁴ b₂ against tr M = π R⁴ / 2.
pub fn shape_mode2(m2: &Matrix2<f64>) -> Vector2<f64> {
    let tr = m2.trace();
    Vector2::new(m2[(0, 0)] - m2[(1, 1)], 2.0 * m2[(0, 1)]) / (2.0 * tr)
}

/// The first lag (in samples) at which the normalised autocorrelation of
/// a 2-vector series about its mean falls below 1/e; `None` within half
/// the series.
pub fn relaxation_lag(v: &[Vector2<f64>]) -> Option<usize> {
    let n = v.len();
    if n < 4 {
        return None;
    }
    let m = v.iter().sum::<Vector2<f64>>() / n as f64;
    let d: Vec<Vector2<f64>> = v.iter().map(|x| x - m).collect();
    let c0 = d.iter().map(|x| x.norm_squared()).sum::<f64>() / n as f64;
    if c0 <= 0.0 {
        return None;
    }
    (1..n / 2).find(|&k| {
        let ck = (0..n - k).map(|i| d[i].dot(&d[i + k])).sum::<f64>() / (n - k) as f64;
        ck < c0 / std::f64::consts::E
    })
}

/// Run one drop and measure it.
pub fn measure_drop(p: &TensionParams, radius_set: f64, seed: u64) -> Result<(DropResult, Scene)> {
    let mut s = drop(p, radius_set, seed)?;
    let side = s.walls.width();
    let (mut p_in, mut p_out, mut dp, mut radius, mut body, mut rho) =
        (vec![], vec![], vec![], vec![], vec![], vec![]);
    let (mut kt, mut mode) = (vec![], vec![]);
    let mut aspect = 1.0;
    hold(p, &mut s, |s| {
        let phase = sample(&s.particles, KindId(0));
        let of = &phase.body;
        let nb = of.len() as f64;
        let (c, m2) = phase.moments(&s.particles);
        // A uniform disk of radius R has a radius of gyration R / √2.
        let r_est = (2.0 * m2.trace()).sqrt();
        let eig = m2.symmetric_eigenvalues();
        aspect = (eig.max() / eig.min()).sqrt();
        let u = mean_velocity(s, of);
        kt.push(kinetic_energy_about(s, of, u) / nb);
        mode.push(shape_mode2(&m2));
        let pairs = mie_pairs(s, KindId(0)).context("the drop's Mie law")?;
        // The bulk: the body's middle half, or all but an outer 8 r_max
        // (two interface widths beyond the 3σ reach) where that is more.
        let bulk = (0.5 * r_est).max(r_est - 8.0 * p.r_max);
        let (t_in, n_in) = in_ring(s, &pairs, u, c, 0.0, bulk);
        let ring = (r_est + 10.0 * p.r_max, 0.5 * side - 4.0 * p.r_max);
        let (t_out, _) = in_ring(s, &pairs, Vector2::zeros(), c, ring.0, ring.1);
        let rho_in = n_in as f64 / (std::f64::consts::PI * bulk * bulk);
        p_in.push(pressure(&t_in));
        p_out.push(pressure(&t_out));
        dp.push(pressure(&t_in) - pressure(&t_out));
        radius.push((nb / (std::f64::consts::PI * rho_in)).sqrt());
        body.push(nb);
        rho.push(rho_in);
        Ok(())
    })?;
    let b = p.blocks as usize;
    let (p_in_m, p_in_se) = block_mean_se(&p_in, b);
    let (p_out_m, p_out_se) = block_mean_se(&p_out, b);
    let (dp_m, dp_se) = block_mean_se(&dp, b);
    let c2: Vec<f64> = mode.iter().map(|m| m.norm_squared()).collect();
    let (c2_m, c2_se) = block_mean_se(&c2, b);
    let kt_m = block_mean_se(&kt, b).0;
    let r_eq = block_mean_se(&radius, b).0;
    let gamma_cw = 2.0 * kt_m / (3.0 * std::f64::consts::PI * r_eq * c2_m);
    let result = DropResult {
        seed,
        radius_set,
        disks: s.particles.len() as u32,
        body: block_mean_se(&body, b).0,
        radius: block_mean_se(&radius, b).0,
        p_in: p_in_m,
        p_in_se,
        p_out: p_out_m,
        p_out_se,
        dp: dp_m,
        dp_se,
        aspect_ratio: aspect,
        rho_in: block_mean_se(&rho, b).0,
        kinetic_temperature: kt_m,
        shape_mode2: c2_m,
        shape_mode2_se: c2_se,
        gamma_capillary: gamma_cw,
        gamma_capillary_se: gamma_cw * c2_se / c2_m,
        shape_relaxation_steps: relaxation_lag(&mode)
            .map_or(f64::NAN, |k| (k as u64 * p.every) as f64),
    };
    Ok((result, s))
}

pub fn run(p: &TensionParams, tel: &mut TelemetryWriter) -> Result<Scene> {
    tel.add_channel(SLAB_TOPIC, "clathrate.SlabResult", SLAB_SCHEMA)?;
    tel.add_channel(DROP_TOPIC, "clathrate.DropResult", DROP_SCHEMA)?;
    let mut last = None;
    let (mut ks, mut kd) = (0, 0);
    for &seed in &p.seeds {
        if p.slab_thickness > 0.0 {
            let (rec, s) =
                measure_slab(p, seed).with_context(|| format!("tension: slab, seed {seed}"))?;
            tel.record(SLAB_TOPIC, ks, &rec)?;
            ks += 1;
            last = Some(s);
        }
        for &r in &p.radii {
            let (rec, s) = measure_drop(p, r, seed)
                .with_context(|| format!("tension: drop of {r} r_max, seed {seed}"))?;
            tel.record(DROP_TOPIC, kd, &rec)?;
            kd += 1;
            last = Some(s);
        }
    }
    Ok(last.expect("validated: something to measure"))
}

impl Budgeted for TensionParams {
    fn need(&self, _: f64, _: Option<&Scene>) -> Need {
        // Disks: the largest body asked for (slab or drop).
        let slab = self.slab_width * self.slab_thickness / (SPACING * SPACING * 0.866);
        let drops = self
            .radii
            .iter()
            .map(|r| std::f64::consts::PI * r * r / (SPACING * SPACING * 0.866))
            .fold(0.0_f64, f64::max);
        let runs = self.seeds.len() as f64
            * ((self.slab_thickness > 0.0) as usize + self.radii.len()) as f64;
        Need::new(
            slab.max(drops),
            "`slab_width` × `slab_thickness` or `radii`",
            runs * (self.equilibrate + self.hold) as f64,
            "`seeds` × (slab + `radii`) × (`equilibrate` + `hold`)",
        )
    }
}

hydrate_law_of!(TensionParams);

impl crate::model::integration::StageKnobs for TensionParams {}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on a fine grid filling r(θ) = R (1 + c cos 2(θ − φ)).
    fn lobed(c: f64, phi: f64) -> Matrix2<f64> {
        let (r0, h) = (1.0, 0.005);
        let mut m2 = Matrix2::zeros();
        let n = (1.5 / h) as i32;
        for i in -n..=n {
            for j in -n..=n {
                let e = Vector2::new(i as f64 * h, j as f64 * h);
                let th = e.y.atan2(e.x);
                if e.norm() <= r0 * (1.0 + c * (2.0 * (th - phi)).cos()) {
                    m2 += e * e.transpose();
                }
            }
        }
        m2
    }

    #[test]
    fn the_second_moments_give_the_n2_shape_mode() {
        for (c, phi) in [(0.05, 0.0), (0.1, 0.4), (0.02, 1.3)] {
            let m = shape_mode2(&lobed(c, phi));
            // First order in c: within 2 % of c (and its angle) at c ≤ 0.1.
            assert!((m.norm() - c).abs() < 0.02 * c + 1e-4, "c {c}: {m}");
            let angle = 0.5 * m.y.atan2(m.x);
            assert!((angle - phi).abs() < 0.01, "φ {phi}: {angle}");
        }
    }

    #[test]
    fn a_sine_wave_on_the_interface_is_its_mode() {
        // A band 10 wide whose top is 5 + A sin(2π x / L) and bottom flat.
        let (width, amp) = (10.0, 0.3);
        let mut band = Vec::new();
        let cols = 200;
        for j in 0..cols {
            let x = (j as f64 + 0.5) * width / cols as f64;
            let top = 5.0 + amp * (std::f64::consts::TAU * x / width).sin();
            for y in [0.0, 2.5, top] {
                // Some shifted by a period: the columns wrap.
                band.push(Vector2::new(x + if j % 3 == 0 { width } else { 0.0 }, y));
            }
        }
        let h2 = interface_modes(&band, width, 20).unwrap();
        // |h_1|² = A² / 4 on the top, 0 on the bottom: their mean A² / 8,
        // less the columns' maxima taken off the crest (measured −2 %).
        let want = amp * amp / 8.0;
        assert!((h2[0] - want).abs() < 0.03 * want, "{h2:?}");
        assert!(h2[1] < 0.005 * want && h2[2] < 0.005 * want, "{h2:?}");
    }

    #[test]
    fn the_relaxation_lag_of_a_decaying_series() {
        // An AR(1) series with ρ = 0.9 per sample: 1/e after ≈ 10 samples.
        let mut rng = RngState::from_seed_u64(3).generator();
        let mut x = Vector2::zeros();
        let v: Vec<Vector2<f64>> = (0..20_000)
            .map(|_| {
                let kick = Vector2::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5);
                x = x * 0.9 + kick;
                x
            })
            .collect();
        let lag = relaxation_lag(&v).unwrap();
        assert!((8..=12).contains(&lag), "lag {lag}");
    }
}
