//! Stage `du_nouy`: the virtual du Noüy ring experiment (thesis p2 §3.3,
//! figs. 11–15).
//!
//! A box of free, agitated, surface-tensed disks (radii uniform in
//! [r_min, size_ratio · r_min]) holds a rigid probe — a close-packed block of
//! equal disks of the mean radius, `probe_columns` wide and `probe_rows`
//! high — that starts immersed just below the free surface. After
//! `equilibrate_steps` the probe is driven upward by `pull_distance` probe
//! heights in `pull_steps` steps and then held for `hold_steps`. Every step
//! the vertical force of the liquid on each probe layer (row) is recorded,
//! attractive (separated pairs) and total (with the overlap springs); the
//! probe's own internal forces are excluded by construction (a rigid block).
//! The surface energy follows from the downward pull on the layers above
//! the bottom-end artefact, γ = F / 2 (eq. 19: two interfaces).
//! The walls do not attract (contact only), so the liquid meets them with a
//! convex shape.

use crate::budget::{Budgeted, Need};
use crate::check;
use crate::engine::stepping::{self, Flow, Hooks, TimeStep};
use crate::engine::{agitation::mean_energy, time_step, StepStats, Workspace};
use crate::model::{
    d_rescale_steps, Agitation, Kind, KindId, Material, Particles, RngState, Role, Scene, Settings,
    StochasticRescale, SurfaceTension, Thermostat, WallSet,
};
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Context, Result};
use nalgebra::Vector2;
use rand::RngExt;
use serde::{Deserialize, Serialize};

pub const TOPIC: &str = "/clathrate/du_nouy";
const SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"clathrate.ProbeLayers","type":"object","properties":{"step":{"type":"integer"},"phase":{"type":"string"},"probe_y":{"type":"number","description":"m"},"kinetic_energy":{"type":"number","description":"mean per free disk, J/m"},"attractive":{"type":"array","items":{"type":"number"},"description":"vertical attractive force per probe layer, bottom first, N/m"},"total":{"type":"array","items":{"type":"number"},"description":"vertical total force per probe layer, N/m"}}}"#;

fn d_gamma() -> f64 {
    0.039
}
fn d_correction() -> f64 {
    0.8
}
fn d_disks() -> u32 {
    1400
}
fn d_rmin() -> f64 {
    0.5e-9
}
fn d_ratio() -> f64 {
    1.3
}
fn d_cutoff() -> Option<f64> {
    Some(6.0)
}
fn d_columns() -> u32 {
    3
}
fn d_rows() -> u32 {
    40
}
fn d_energy() -> f64 {
    0.7
}
fn d_kick() -> f64 {
    0.02
}
fn d_damping() -> f64 {
    0.02
}
fn d_eq() -> u64 {
    4000
}
fn d_pull_steps() -> u64 {
    4000
}
fn d_pull() -> f64 {
    0.7
}
fn d_hold() -> u64 {
    20000
}
fn d_seed() -> u64 {
    1
}
fn d_bottom_layers() -> u32 {
    6
}
fn d_density() -> f64 {
    910.0
}
fn d_dt() -> f64 {
    0.2
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DuNouyParams {
    /// Input surface energy γ, J/m².
    #[serde(default = "d_gamma")]
    pub gamma: f64,
    /// Correction on γ (the thesis uses 1/1.25 here).
    #[serde(default = "d_correction")]
    pub correction: f64,
    /// Free (liquid) disks.
    #[serde(default = "d_disks")]
    pub disks: u32,
    #[serde(default = "d_rmin")]
    pub r_min: f64,
    #[serde(default = "d_ratio")]
    pub size_ratio: f64,
    /// Hydrate density, kg/m³.
    #[serde(default = "d_density")]
    pub density: f64,
    /// Mie cutoff, multiples of σ (none = every pair).
    #[serde(default = "d_cutoff")]
    pub cutoff: Option<f64>,
    #[serde(default = "d_columns")]
    pub probe_columns: u32,
    #[serde(default = "d_rows")]
    pub probe_rows: u32,
    /// Agitation target: mean kinetic energy per free disk in units of the
    /// well depth γσ̄ of two mean disks.
    #[serde(default = "d_energy")]
    pub kinetic_energy: f64,
    #[serde(default = "d_kick")]
    pub kick_probability: f64,
    /// Slight local damping of the free disks.
    #[serde(default = "d_damping")]
    pub damping: f64,
    /// How the liquid's temperature is held: `kicks` (the thesis'
    /// agitation, with `kick_probability` and `damping`) or `rescale`
    /// (stochastic velocity rescaling over `rescale_steps`, no local
    /// damping of the liquid).
    #[serde(default)]
    pub thermostat: Thermostat,
    #[serde(default = "d_rescale_steps")]
    pub rescale_steps: f64,
    #[serde(default = "d_dt")]
    pub dt_safety: f64,
    #[serde(default = "d_eq")]
    pub equilibrate_steps: u64,
    #[serde(default = "d_pull_steps")]
    pub pull_steps: u64,
    /// Pull-out distance in probe heights.
    #[serde(default = "d_pull")]
    pub pull_distance: f64,
    #[serde(default = "d_hold")]
    pub hold_steps: u64,
    /// Probe layers at the bottom end left out of γ (end artefact).
    #[serde(default = "d_bottom_layers")]
    pub bottom_layers: u32,
    #[serde(default = "d_seed")]
    pub seed: u64,
    /// Gravity holding the bath in the box, given as the capillary length
    /// l_c = √(γ / (ρ g)) in mean disk diameters (0 = no gravity).
    #[serde(default)]
    pub capillary_length: f64,
}

/// Per-step forces on the probe layers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProbeLayers {
    pub step: u64,
    /// "equilibrate", "pull" or "hold".
    pub phase: String,
    pub probe_y: f64,
    pub kinetic_energy: f64,
    pub attractive: Vec<f64>,
    pub total: Vec<f64>,
}

impl ProbeLayers {
    /// Surface energy from the downward pull on the layers from
    /// `bottom_layers` up: (from attractive, from total) force, J/m².
    pub fn surface_energy(&self, bottom_layers: usize) -> (f64, f64) {
        let sum = |v: &[f64]| -v.iter().skip(bottom_layers).sum::<f64>() / 2.0;
        (sum(&self.attractive), sum(&self.total))
    }
}

impl DuNouyParams {
    pub fn validate(&self) -> Result<()> {
        check::positive("gamma", self.gamma)?;
        check::correction(self.correction)?;
        if self.disks < 10 {
            bail!("`disks` = {} must be ≥ 10", self.disks);
        }
        check::positive("r_min", self.r_min)?;
        if !(self.size_ratio >= 1.0 && self.size_ratio.is_finite()) {
            bail!("`size_ratio` = {} must be ≥ 1", self.size_ratio);
        }
        check::positive("density", self.density)?;
        check::cutoff(self.cutoff)?;
        if self.probe_columns == 0 || self.probe_rows < 2 {
            bail!("the probe needs ≥ 1 column and ≥ 2 rows");
        }
        if self.bottom_layers >= self.probe_rows {
            bail!(
                "`bottom_layers` = {} must be below `probe_rows` = {}",
                self.bottom_layers,
                self.probe_rows
            );
        }
        check::positive("kinetic_energy", self.kinetic_energy)?;
        check::in_range("rescale_steps", self.rescale_steps, 1.0, 1e9)?;
        check::in_range(
            "kick_probability",
            self.kick_probability,
            0.0,
            1.0 + f64::EPSILON,
        )?;
        check::in_range("damping", self.damping, 0.0, 1.0)?;
        check::in_range("dt_safety", self.dt_safety, 1e-6, 1.0 + f64::EPSILON)?;
        check::finite("pull_distance", self.pull_distance)?;
        check::non_negative("capillary_length", self.capillary_length)?;
        if self.pull_steps == 0 {
            bail!("`pull_steps` = 0 must be ≥ 1");
        }
        Ok(())
    }

    fn mean_radius(&self) -> f64 {
        0.5 * self.r_min * (1.0 + self.size_ratio)
    }
}

/// Build the box, the liquid and the immersed probe. Returns the scene and
/// the index of the first probe disk (probe disks are last, row by row).
pub fn build(p: &DuNouyParams) -> Result<(Scene, usize)> {
    let rm = p.mean_radius();
    let r_max = p.r_min * p.size_ratio;
    let spacing = 2.0 * r_max;
    let dy = spacing * 3f64.sqrt() / 2.0;
    let probe_w = (2 * p.probe_columns + 1) as f64 * rm;
    let probe_h = 2.0 * rm + (p.probe_rows - 1) as f64 * 3f64.sqrt() * rm;
    // Liquid region: wide enough that it is about as deep as wide.
    let cols = ((p.disks as f64 * dy / spacing).sqrt()).ceil() as usize
        + 2 * (probe_w / spacing).ceil() as usize;
    let width = cols as f64 * spacing + spacing;
    let slot = (
        width / 2.0 - probe_w / 2.0 - 0.5 * spacing,
        width / 2.0 + probe_w / 2.0 + 0.5 * spacing,
    );
    // The liquid's depth for `disks` disks, and the probe's place in it:
    // top row just below the free surface.
    let rows_needed = (p.disks as f64 / (cols as f64 - probe_w / spacing)).ceil();
    let surface = r_max + rows_needed * dy;
    let bottom = surface - probe_h + rm;
    let mut rng = RngState::from_seed_u64(p.seed).generator();
    let mut parts = Particles::default();
    let mut row = 0;
    let mut y = r_max;
    while (parts.len() as u32) < p.disks {
        let off = if row % 2 == 1 { spacing / 2.0 } else { 0.0 };
        let mut x = r_max + off;
        while x < width - r_max && (parts.len() as u32) < p.disks {
            let in_probe = x > slot.0 && x < slot.1 && y > bottom - rm - spacing;
            if !in_probe {
                let r = p.r_min + (r_max - p.r_min) * rng.random::<f64>();
                let id = parts.len() as u32;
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
            x += spacing;
        }
        row += 1;
        y += dy;
    }
    let first_probe = parts.len();
    let height = surface.max(y) + probe_h * p.pull_distance.max(0.0) + 4.0 * spacing;
    for k in 0..p.probe_rows {
        let yk = bottom + k as f64 * 3f64.sqrt() * rm;
        let n = if k % 2 == 0 {
            p.probe_columns
        } else {
            p.probe_columns.saturating_sub(1).max(1)
        };
        let x0 = width / 2.0 - (n as f64 - 1.0) * rm;
        for c in 0..n {
            let id = parts.len() as u32;
            parts.push(
                id,
                Vector2::new(x0 + 2.0 * c as f64 * rm, yk),
                Vector2::zeros(),
                0.0,
                rm,
                p.density,
                KindId(0),
            );
        }
    }
    for i in first_probe..parts.len() {
        parts.fixed[i] = true;
    }
    let g_eff = p.gamma * p.correction;
    // Walls and disks meet with the Mie overlap stiffness of two mean disks.
    let k = 4.0 * 42.0 * g_eff / (2.0 * rm);
    let mat = Material {
        kn: k,
        ks: k,
        friction: 0.0,
        density: p.density,
    };
    let settings = Settings {
        damping: p.damping,
        dt_safety: p.dt_safety,
        // Agitated liquid disks collide hard at times; overlaps are bounded
        // by the stiff spring, not by this check.
        max_overlap_ratio: 1.0,
        gravity: if p.capillary_length > 0.0 {
            let lc = p.capillary_length * 2.0 * rm;
            Vector2::new(0.0, -g_eff / (p.density * lc * lc))
        } else {
            Vector2::zeros()
        },
    };
    let mut s = Scene::new(
        parts,
        vec![Kind::of_role(Role::Hydrate, mat)],
        WallSet::rectangle(width, height, k, 0.0, 0.0),
        settings,
        p.seed,
    );
    s.set_surface_tension(SurfaceTension {
        kind: KindId(0),
        gamma: p.gamma,
        correction: p.correction,
        cutoff: p.cutoff,
    })?;
    match p.thermostat {
        Thermostat::Kicks => s.set_agitation(agitation(p)),
        Thermostat::Rescale => s.set_rescale(StochasticRescale {
            kind: KindId(0),
            target_energy: agitation(p).target_energy,
            relaxation_steps: p.rescale_steps,
            seed: p.seed,
        }),
    }
    Ok((s, first_probe))
}

/// The liquid's agitation: its target energy and kind, whichever
/// thermostat holds it (the probe speed and telemetry read it).
fn agitation(p: &DuNouyParams) -> Agitation {
    Agitation {
        kind: KindId(0),
        target_energy: p.kinetic_energy * p.gamma * p.correction * 2.0 * p.mean_radius(),
        kick_probability: p.kick_probability,
        damping: p.damping,
        seed: p.seed,
    }
}

/// Layer (row) of each probe disk, bottom row 0.
fn layers(s: &Scene, first: usize, rows: u32) -> Vec<usize> {
    let p = &s.particles;
    let y0 = p.pos[first].y;
    let dy = (p.pos[p.len() - 1].y - y0) / (rows - 1).max(1) as f64;
    (first..p.len())
        .map(|i| ((p.pos[i].y - y0) / dy).round() as usize)
        .collect()
}

/// The experiment's slots: *before forces* the probe's drive by phase,
/// *end of step* the record of the force on each probe layer.
struct Probe<'a> {
    p: &'a DuNouyParams,
    first: usize,
    layer: Vec<usize>,
    v_pull: f64,
    agitation: crate::model::Agitation,
    tel: &'a mut TelemetryWriter,
    phase: &'static str,
    probe_y: f64,
}

impl Hooks for Probe<'_> {
    fn before_forces(&mut self, s: &mut Scene, k: u64, _dt: f64) -> Result<()> {
        let p = self.p;
        // The loop's k counts from 1; the phases count steps from 0.
        let k = k - 1;
        self.phase = if k < p.equilibrate_steps {
            "equilibrate"
        } else if k < p.equilibrate_steps + p.pull_steps {
            "pull"
        } else {
            "hold"
        };
        let v = if self.phase == "pull" {
            self.v_pull
        } else {
            0.0
        };
        for i in self.first..s.particles.len() {
            s.particles.vel[i] = Vector2::new(0.0, v);
        }
        self.probe_y = s.particles.pos[self.first].y;
        Ok(())
    }

    fn end_of_step(
        &mut self,
        s: &mut Scene,
        ws: &Workspace,
        _stats: &StepStats,
        k: u64,
        _dt: f64,
    ) -> Result<Flow> {
        let p = self.p;
        let k = k - 1;
        if self.phase == "equilibrate" && k + 200 < p.equilibrate_steps {
            return Ok(Flow::Continue);
        }
        let mut rec = ProbeLayers {
            step: s.step,
            phase: self.phase.into(),
            probe_y: self.probe_y,
            kinetic_energy: mean_energy(s, &self.agitation).0,
            attractive: vec![0.0; p.probe_rows as usize],
            total: vec![0.0; p.probe_rows as usize],
        };
        for (j, &l) in self.layer.iter().enumerate() {
            rec.attractive[l] += ws.mie.attraction[self.first + j].y;
            rec.total[l] += ws.force(self.first + j).y;
        }
        self.tel.record(TOPIC, k, &rec)?;
        Ok(Flow::Continue)
    }
}

pub fn run(p: &DuNouyParams, tel: &mut TelemetryWriter) -> Result<Scene> {
    tel.add_channel(TOPIC, "clathrate.ProbeLayers", SCHEMA)?;
    let (mut s, first) = build(p)?;
    let layer = layers(&s, first, p.probe_rows);
    let dt = time_step(&s).context("no free disk")?;
    let probe_h = s.particles.pos[s.particles.len() - 1].y - s.particles.pos[first].y;
    let v_pull = p.pull_distance * probe_h / (p.pull_steps as f64 * dt);
    let ag = agitation(p);
    // A rigid probe faster than the liquid's own disks throws them off at
    // up to twice its speed (seen: a disk at 5× the thermal speed hitting
    // the lid beyond its radius at dt_safety 0.1). The phases are counted
    // in steps, so a smaller time step means a faster probe.
    let rm = p.mean_radius();
    let v_thermal = (2.0 * ag.target_energy / (p.density * std::f64::consts::PI * rm * rm)).sqrt();
    if v_pull.abs() > v_thermal {
        let need = (p.pull_distance.abs() * probe_h / (v_thermal * dt)).ceil();
        bail!(
            "`pull_steps` = {} moves the probe at {:.0} m/s, faster than the liquid's \
             thermal speed {:.0} m/s (at dt_safety {}): raise `pull_steps` to ≥ {need}",
            p.pull_steps,
            v_pull.abs(),
            v_thermal,
            p.dt_safety
        );
    }
    let mut ws = Workspace::default();
    ws.mie.record = true;
    let total = p.equilibrate_steps + p.pull_steps + p.hold_steps;
    let mut hooks = Probe {
        p,
        first,
        layer,
        v_pull,
        agitation: ag,
        tel,
        phase: "equilibrate",
        probe_y: 0.0,
    };
    stepping::run(
        &mut s,
        &mut ws,
        &mut hooks,
        TimeStep::Fixed(dt),
        total,
        u64::MAX,
    )?;
    for i in first..s.particles.len() {
        s.particles.vel[i] = Vector2::zeros();
    }
    Ok(s)
}

impl Budgeted for DuNouyParams {
    fn need(&self, _: f64, _: Option<&Scene>) -> Need {
        let probe = self.probe_columns as f64 * self.probe_rows as f64;
        Need::new(
            self.disks as f64 + probe,
            "`disks` + `probe_columns` × `probe_rows`",
            self.equilibrate_steps as f64 + self.pull_steps as f64 + self.hold_steps as f64,
            "`equilibrate_steps` + `pull_steps` + `hold_steps`",
        )
    }
}

impl crate::model::integration::StageKnobs for DuNouyParams {}
