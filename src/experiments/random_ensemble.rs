//! Stage `random_ensemble`: a probe disk moved out of a block of randomly
//! assembled fixed disks (thesis p2 §3.2, figs. 8–10).
//!
//! Each block is made by the `prepare` stage's radius expansion (radii
//! uniform in [r_min, size_ratio · r_min], porosity `porosity`) and
//! equilibrated with linear contacts; then every disk is fixed and made
//! surface-tensed. A probe of `probe_scale` × the mean radius is placed at
//! the block centre (overlapping whatever is there) and driven along +x to
//! `pull_out` mean diameters beyond the block edge. Only the attractive
//! (separated-pair) forces on the probe are integrated, E = Σ −F_att·Δx (the
//! thesis: "repulsion forces due to overlaps are not recorded"). The
//! extraction energy is normalised by the surface a disk losing six
//! neighbours creates, E / (6 γ d_probe) (eqs. 8–9, fig. 2).

use crate::budget::{Budgeted, Need};
use crate::check;
use crate::engine::stepping::{self, TimeStep};
use crate::engine::Workspace;
use crate::experiments::probe_work::ProbeWork;
use crate::model::{KindId, Material, Role, Scene, SurfaceTension};
use crate::stages::prepare::{self, PrepareParams, WallParams};
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Context, Result};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

pub const TOPIC: &str = "/clathrate/random_ensemble";
pub const TRACE_TOPIC: &str = "/clathrate/random_ensemble/trace";
const SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"clathrate.RandomEnsembleResult","type":"object","properties":{"study":{"type":"string"},"requested_disks":{"type":"integer"},"disks":{"type":"integer"},"seed":{"type":"integer"},"cutoff":{"type":["number","null"]},"probe_scale":{"type":"number"},"energy":{"type":"number","description":"J/m"},"normalized":{"type":"number"}}}"#;
const TRACE_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"clathrate.ProbeTrace","type":"object","properties":{"x":{"type":"number","description":"probe position, m"},"energy":{"type":"number","description":"J/m"}}}"#;

fn d_gamma() -> f64 {
    0.039
}
fn d_one() -> f64 {
    1.0
}
fn d_rmin() -> f64 {
    0.85e-3
}
fn d_ratio() -> f64 {
    1.3
}
fn d_porosity() -> f64 {
    0.2
}
fn d_sizes() -> Vec<u32> {
    vec![5, 10, 20, 50, 110, 200, 500]
}
fn d_seeds() -> Vec<u64> {
    vec![1, 2, 3]
}
fn d_cutoffs() -> Vec<f64> {
    vec![0.0, 6.0, 3.0]
}
fn d_probe_scales() -> Vec<f64> {
    vec![0.8, 1.0, 1.2]
}
fn d_figure_disks() -> u32 {
    110
}
fn d_steps() -> u64 {
    2000
}
fn d_pull() -> f64 {
    10.0
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomEnsembleParams {
    /// Surface energy γ, J/m².
    #[serde(default = "d_gamma")]
    pub gamma: f64,
    #[serde(default = "d_one")]
    pub correction: f64,
    /// Smallest radius, m; the largest is `size_ratio` times it.
    #[serde(default = "d_rmin")]
    pub r_min: f64,
    #[serde(default = "d_ratio")]
    pub size_ratio: f64,
    #[serde(default = "d_porosity")]
    pub porosity: f64,
    /// Ensemble sizes of the series (disks requested; the drawn count is
    /// recorded).
    #[serde(default = "d_sizes")]
    pub sizes: Vec<u32>,
    /// One block per seed and size.
    #[serde(default = "d_seeds")]
    pub seeds: Vec<u64>,
    /// Cutoffs of the size series, multiples of σ; 0 = no cutoff.
    #[serde(default = "d_cutoffs")]
    pub cutoffs: Vec<f64>,
    /// Probe radius / mean radius, studied at `figure_disks` with cutoff 6σ.
    #[serde(default = "d_probe_scales")]
    pub probe_scales: Vec<f64>,
    /// Size of the block drawn in p2-f8/p2-f9 (first seed, cutoff 6σ).
    #[serde(default = "d_figure_disks")]
    pub figure_disks: u32,
    /// Steps of each pull-out.
    #[serde(default = "d_steps")]
    pub steps: u64,
    /// Distance beyond the block edge, in mean diameters.
    #[serde(default = "d_pull")]
    pub pull_out: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RandomEnsembleResult {
    /// "size" (the size × cutoff series) or "probe" (the probe-size study).
    pub study: String,
    pub requested_disks: u32,
    pub disks: u32,
    pub seed: u64,
    pub cutoff: Option<f64>,
    pub probe_scale: f64,
    pub energy: f64,
    pub normalized: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProbeTrace {
    pub x: f64,
    pub energy: f64,
}

impl RandomEnsembleParams {
    pub fn validate(&self) -> Result<()> {
        check::positive("gamma", self.gamma)?;
        check::correction(self.correction)?;
        check::positive("r_min", self.r_min)?;
        if !(self.size_ratio >= 1.0 && self.size_ratio.is_finite()) {
            bail!("`size_ratio` = {} must be ≥ 1", self.size_ratio);
        }
        if !(self.porosity > 0.0 && self.porosity < 1.0) {
            bail!("`porosity` = {} is out of range (0, 1)", self.porosity);
        }
        if self.sizes.is_empty() || self.sizes.iter().any(|&n| n < 2) {
            bail!("`sizes` = {:?} must be non-empty, each ≥ 2", self.sizes);
        }
        if self.seeds.is_empty() {
            bail!("`seeds` must not be empty");
        }
        for &c in &self.cutoffs {
            check::cutoff(as_cutoff(c))?;
        }
        for &s in &self.probe_scales {
            check::positive("probe_scales", s)?;
        }
        if self.figure_disks < 2 {
            bail!("`figure_disks` = {} must be ≥ 2", self.figure_disks);
        }
        if self.steps == 0 {
            bail!("`steps` = 0 must be ≥ 1");
        }
        check::positive("pull_out", self.pull_out)
    }

    fn mean_radius(&self) -> f64 {
        0.5 * self.r_min * (1.0 + self.size_ratio)
    }
}

/// 0 in a list of cutoffs means none.
fn as_cutoff(c: f64) -> Option<f64> {
    (c != 0.0).then_some(c)
}

/// One equilibrated random block large enough for every ensemble of the
/// series, all disks fixed and surface-tensed.
pub fn big_block(p: &RandomEnsembleParams, seed: u64) -> Result<Scene> {
    let n = p
        .sizes
        .iter()
        .copied()
        .chain([p.figure_disks])
        .max()
        .unwrap_or(2);
    let r_max = p.r_min * p.size_ratio;
    // E[π r²] for r uniform in [r_min, r_max].
    let mean_area =
        std::f64::consts::PI * (r_max * r_max + r_max * p.r_min + p.r_min * p.r_min) / 3.0;
    // 30 % spare so the square cut of n disks stays inside the block.
    let side = (1.3 * n as f64 * mean_area / (1.0 - p.porosity))
        .sqrt()
        .max(4.0 * r_max);
    let mut prep = PrepareParams::new(
        side,
        side,
        Material {
            kn: 1e7,
            ks: 5e6,
            friction: 0.3,
            density: 2650.0,
        },
        WallParams {
            kn: 1e7,
            ks: 0.0,
            friction: 0.0,
        },
    );
    prep.seed = seed;
    prep.r_min = p.r_min;
    prep.r_max = r_max;
    prep.porosity = p.porosity;
    prep.telemetry_every = u64::MAX;
    let mut tel = TelemetryWriter::new("random_ensemble/block")?;
    let mut s = prepare::run(&prep, &mut tel).context("assembling the random block")?;
    // The block's one kind becomes the hydrate (its springs stay).
    s.kinds[0].role = Role::Hydrate;
    s.kinds[0].name = Role::Hydrate.name().to_string();
    let pp = &mut s.particles;
    pp.fixed.iter_mut().for_each(|f| *f = true);
    pp.vel.iter_mut().for_each(|v| *v = Vector2::zeros());
    pp.omega.iter_mut().for_each(|w| *w = 0.0);
    s.contacts = Default::default();
    Ok(s)
}

/// The `n` disks of `big` nearest its centre in the max-norm (a square
/// ensemble), plus a fixed probe of `probe_scale` × the mean radius at the
/// centre (the last particle). Returns the scene and the ensemble's
/// half-width (centre to outer disk edge).
pub fn ensemble(
    p: &RandomEnsembleParams,
    big: &Scene,
    n: u32,
    cutoff: Option<f64>,
    probe_scale: f64,
) -> (Scene, f64) {
    let c = Vector2::new(big.walls.width() / 2.0, big.walls.height() / 2.0);
    let bp = &big.particles;
    let cheb = |i: usize| (bp.pos[i] - c).abs().max();
    let mut order: Vec<usize> = (0..bp.len()).collect();
    // Stable sort on exact keys, ties broken by index: deterministic.
    order.sort_by(|&a, &b| cheb(a).total_cmp(&cheb(b)).then(a.cmp(&b)));
    order.truncate(n as usize);
    order.sort_unstable();
    let mut s = big.clone();
    let keep: Vec<bool> = (0..bp.len())
        .map(|i| order.binary_search(&i).is_ok())
        .collect();
    let mut parts = crate::model::Particles::default();
    for i in (0..bp.len()).filter(|&i| keep[i]) {
        parts.push(
            bp.id[i],
            bp.pos[i],
            Vector2::zeros(),
            0.0,
            bp.radius[i],
            bp.density[i],
            KindId(0),
        );
    }
    let half = order
        .iter()
        .map(|&i| cheb(i) + bp.radius[i])
        .fold(0.0, f64::max);
    let id = bp.next_id();
    parts.push(
        id,
        c,
        Vector2::zeros(),
        0.0,
        probe_scale * p.mean_radius(),
        bp.density[0],
        KindId(0),
    );
    parts.fixed.iter_mut().for_each(|f| *f = true);
    s.particles = parts;
    // The block's walls have done their job; move them far out of the way of
    // the probe.
    let far = 100.0 * big.walls.width();
    s.walls = crate::model::WallSet::rectangle(2.0 * far, 2.0 * far, 1.0, 0.0, 0.0);
    for w in s.walls.walls.iter_mut() {
        w.position += if w.axis == crate::model::Axis::X {
            c.x - far
        } else {
            c.y - far
        };
    }
    s.set_surface_tension(SurfaceTension {
        kind: KindId(0),
        gamma: p.gamma,
        correction: p.correction,
        cutoff,
    })
    .expect("the Mie law was validated with the params");
    (s, half)
}

/// Drive the probe (last particle) out along +x to `pull_out` mean
/// diameters beyond `half_width`; returns the work against the attraction
/// and, if `trace`, (position, energy so far) per step.
pub fn extract(
    p: &RandomEnsembleParams,
    s: &mut Scene,
    half_width: f64,
    trace: bool,
) -> Result<(f64, Vec<ProbeTrace>)> {
    let probe = s.particles.len() - 1;
    let distance = half_width + p.pull_out * 2.0 * p.mean_radius();
    let dt = 1.0;
    let dx = distance / p.steps as f64;
    s.particles.vel[probe] = Vector2::new(dx / dt, 0.0);
    let mut ws = Workspace::default();
    ws.mie.record = true;
    let mut work = ProbeWork::new(probe, 0, dx, true, trace);
    stepping::run(
        s,
        &mut ws,
        &mut work,
        TimeStep::Fixed(dt),
        p.steps,
        u64::MAX,
    )?;
    let out = work
        .trace
        .unwrap_or_default()
        .into_iter()
        .map(|t| ProbeTrace {
            x: t.position,
            energy: t.work,
        })
        .collect();
    Ok((work.work, out))
}

pub fn run(p: &RandomEnsembleParams, tel: &mut TelemetryWriter) -> Result<Scene> {
    tel.add_channel(TOPIC, "clathrate.RandomEnsembleResult", SCHEMA)?;
    tel.add_channel(TRACE_TOPIC, "clathrate.ProbeTrace", TRACE_SCHEMA)?;
    let gamma = p.gamma * p.correction;
    let blocks: Vec<Scene> = p
        .seeds
        .iter()
        .map(|&seed| big_block(p, seed))
        .collect::<Result<_>>()?;
    let mut runs: Vec<(&str, u32, usize, Option<f64>, f64)> = Vec::new();
    for &n in &p.sizes {
        for b in 0..blocks.len() {
            for &c in &p.cutoffs {
                runs.push(("size", n, b, as_cutoff(c), 1.0));
            }
        }
    }
    for &scale in &p.probe_scales {
        for b in 0..blocks.len() {
            runs.push(("probe", p.figure_disks, b, Some(6.0), scale));
        }
    }
    for (index, &(study, n, b, cutoff, scale)) in runs.iter().enumerate() {
        let (mut s, half) = ensemble(p, &blocks[b], n, cutoff, scale);
        let d_probe = 2.0 * s.particles.radius[s.particles.len() - 1];
        let (energy, _) = extract(p, &mut s, half, false)?;
        let rec = RandomEnsembleResult {
            study: study.into(),
            requested_disks: n,
            disks: s.particles.len() as u32 - 1,
            seed: p.seeds[b],
            cutoff,
            probe_scale: scale,
            energy,
            normalized: energy / (6.0 * gamma * d_probe),
        };
        tel.record(TOPIC, index as u64, &rec)?;
    }
    // The figure ensemble: its energy trace, and the scene with the probe
    // moved out by its half-width.
    let (start, half) = ensemble(p, &blocks[0], p.figure_disks, Some(6.0), 1.0);
    let (_, trace) = extract(p, &mut start.clone(), half, true)?;
    for (k, t) in trace.iter().enumerate() {
        tel.record(TRACE_TOPIC, k as u64, t)?;
    }
    let mut out = start;
    let probe = out.particles.len() - 1;
    out.particles.pos[probe].x += half + 2.0 * p.mean_radius();
    Ok(out)
}

impl Budgeted for RandomEnsembleParams {
    /// The largest block (1.3 × the largest ensemble), and every pull-out of the size and probe series.
    fn need(&self, _: f64, _: Option<&Scene>) -> Need {
        let largest = self
            .sizes
            .iter()
            .copied()
            .chain([self.figure_disks])
            .max()
            .unwrap_or(0);
        let runs = self.seeds.len() as f64
            * (self.sizes.len() as f64 * self.cutoffs.len() as f64
                + self.probe_scales.len() as f64);
        Need::new(
            1.3 * largest as f64,
            "`sizes` and `figure_disks`",
            runs * self.steps as f64,
            "`steps` × the runs of `sizes`, `seeds`, `cutoffs` and `probe_scales`",
        )
    }
}

impl crate::model::integration::StageKnobs for RandomEnsembleParams {}
