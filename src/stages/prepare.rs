//! `prepare`: fill a rectangular box with polydisperse disks by radius
//! expansion (PFC "radius multiplication", thesis p1 §2.2.2), then
//! equilibrate; or build an explicit particle list exactly as given.
//!
//! Radius expansion: radii are drawn uniformly in [r_min, r_max] until their
//! total area reaches (1 − n)·W·H, then scaled so the solid fraction is exact.
//! Centres are placed by random sequential addition at a reduced radius
//! (`initial_radius_fraction` × r, no overlaps), then the radii grow
//! geometrically in `expansion_stages` steps back to full size, each followed
//! by `steps_per_expansion` damped steps with velocities zeroed first.

use super::cycle::cycle;
use crate::budget::{Budgeted, Need};
use crate::check;
use crate::engine::time_step;
use crate::model::union_area::true_porosity;
use crate::model::{
    ContactStore, InteractionTable, Kind, KindId, Material, Particles, RngState, Role, Scene,
    Settings, WallSet,
};
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Context, Result};
use nalgebra::Vector2;
use rand::RngExt;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Box wall properties.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallParams {
    /// Normal stiffness, N/m.
    pub kn: f64,
    /// Shear stiffness, N/m (irrelevant when friction = 0).
    #[serde(default)]
    pub ks: f64,
    /// Wall friction coefficient (0 = smooth walls, the oedometer default).
    #[serde(default)]
    pub friction: f64,
}

/// One disk of an explicit particle list.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExplicitParticle {
    pub x: f64,
    pub y: f64,
    pub r: f64,
    #[serde(default)]
    pub vx: f64,
    #[serde(default)]
    pub vy: f64,
    #[serde(default)]
    pub omega: f64,
    #[serde(default)]
    pub fixed: bool,
}

fn d_seed() -> u64 {
    1
}
fn d_porosity() -> f64 {
    0.2
}
fn d_damping() -> f64 {
    0.7
}
fn d_dt_safety() -> f64 {
    0.2
}
fn d_max_overlap() -> f64 {
    0.5
}
fn d_expansions() -> u32 {
    10
}
fn d_steps_per_expansion() -> u64 {
    200
}
fn d_initial_fraction() -> f64 {
    0.5
}
fn d_ufr() -> f64 {
    0.01
}
fn d_max_steps() -> u64 {
    100_000
}
fn d_every() -> u64 {
    1
}
fn d_true() -> bool {
    true
}
fn d_gravity() -> [f64; 2] {
    [0.0, 0.0]
}
fn d_porosity_tolerance() -> f64 {
    0.01
}

/// Porosity of the densest packing of equal disks (hexagonal),
/// 1 − π/(2√3). A monodisperse target below it cannot be reached.
pub const HEXAGONAL_POROSITY: f64 = 0.093_100_317_041_3;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrepareParams {
    /// Seed of the ChaCha generator (placement, radii).
    #[serde(default = "d_seed")]
    pub seed: u64,
    /// Box width and height, m.
    pub width: f64,
    pub height: f64,
    /// Radius range of the uniform size distribution, m (generated samples).
    #[serde(default)]
    pub r_min: f64,
    #[serde(default)]
    pub r_max: f64,
    /// Target porosity n of the generated sample, 0 < n < 1 (default 0.2).
    /// Overlaps are subtracted when the result is checked against it.
    #[serde(default = "d_porosity")]
    pub porosity: f64,
    /// Largest accepted |reached − target| porosity after equilibration
    /// (absolute, default 0.01): a target denser than the disks can pack
    /// is reached only by overlapping them, and is refused.
    #[serde(default = "d_porosity_tolerance")]
    pub porosity_tolerance: f64,
    pub material: Material,
    pub wall: WallParams,
    /// PFC local damping α, 0 ≤ α < 1.
    #[serde(default = "d_damping")]
    pub damping: f64,
    /// Gravity (gx, gy), m/s².
    #[serde(default = "d_gravity")]
    pub gravity: [f64; 2],
    /// Time step safety factor on the critical estimate, 0 < s ≤ 1.
    #[serde(default = "d_dt_safety")]
    pub dt_safety: f64,
    /// Overlap / radius beyond which the run is stopped as unstable.
    #[serde(default = "d_max_overlap")]
    pub max_overlap_ratio: f64,
    #[serde(default = "d_expansions")]
    pub expansion_stages: u32,
    #[serde(default = "d_steps_per_expansion")]
    pub steps_per_expansion: u64,
    /// Radius fraction at which centres are placed, 0 < f ≤ 1.
    #[serde(default = "d_initial_fraction")]
    pub initial_radius_fraction: f64,
    /// Equilibrate until the mean unbalanced-force ratio is below this.
    #[serde(default = "d_ufr")]
    pub ufr_tolerance: f64,
    /// Step budget of the equilibration; not reaching the tolerance is an error.
    #[serde(default = "d_max_steps")]
    pub max_steps: u64,
    /// Record telemetry every this many steps.
    #[serde(default = "d_every")]
    pub telemetry_every: u64,
    /// Equilibrate after building (always for generated samples; optional
    /// for explicit lists, so a test scene can be set up exactly).
    #[serde(default = "d_true")]
    pub equilibrate: bool,
    /// Explicit particle list; when given, no sample is generated.
    #[serde(default)]
    pub particles: Vec<ExplicitParticle>,
}

impl PrepareParams {
    /// A generated sample with every optional parameter at its default.
    pub fn new(width: f64, height: f64, material: Material, wall: WallParams) -> Self {
        PrepareParams {
            seed: d_seed(),
            width,
            height,
            r_min: 0.0,
            r_max: 0.0,
            porosity: d_porosity(),
            porosity_tolerance: d_porosity_tolerance(),
            material,
            wall,
            damping: d_damping(),
            gravity: d_gravity(),
            dt_safety: d_dt_safety(),
            max_overlap_ratio: d_max_overlap(),
            expansion_stages: d_expansions(),
            steps_per_expansion: d_steps_per_expansion(),
            initial_radius_fraction: d_initial_fraction(),
            ufr_tolerance: d_ufr(),
            max_steps: d_max_steps(),
            telemetry_every: d_every(),
            equilibrate: d_true(),
            particles: Vec::new(),
        }
    }

    pub fn validate(&self) -> Result<()> {
        check::positive("width", self.width)?;
        check::positive("height", self.height)?;
        check::positive("material.kn", self.material.kn)?;
        check::positive("material.ks", self.material.ks)?;
        check::non_negative("material.friction", self.material.friction)?;
        check::positive("material.density", self.material.density)?;
        check::positive("wall.kn", self.wall.kn)?;
        check::non_negative("wall.ks", self.wall.ks)?;
        check::non_negative("wall.friction", self.wall.friction)?;
        check::in_range("damping", self.damping, 0.0, 1.0)?;
        check::finite("gravity[0]", self.gravity[0])?;
        check::finite("gravity[1]", self.gravity[1])?;
        check::in_range("dt_safety", self.dt_safety, 1e-6, 10.0 + f64::EPSILON)?;
        check::positive("max_overlap_ratio", self.max_overlap_ratio)?;
        check::positive("ufr_tolerance", self.ufr_tolerance)?;
        if self.telemetry_every == 0 {
            bail!("`telemetry_every` = 0 must be ≥ 1");
        }
        if self.particles.is_empty() {
            check::positive("r_min", self.r_min)?;
            check::positive("r_max", self.r_max)?;
            if self.r_max < self.r_min {
                bail!(
                    "`r_max` = {} is smaller than `r_min` = {}",
                    self.r_max,
                    self.r_min
                );
            }
            if !(self.porosity > 0.0 && self.porosity < 1.0) {
                bail!("`porosity` = {} is out of range (0, 1)", self.porosity);
            }
            if self.r_min == self.r_max && self.porosity < HEXAGONAL_POROSITY {
                bail!(
                    "`porosity` = {} is denser than equal disks can pack (hexagonal packing: {HEXAGONAL_POROSITY:.4})",
                    self.porosity
                );
            }
            check::in_range("porosity_tolerance", self.porosity_tolerance, 0.0, 1.0)?;
            if self.expansion_stages == 0 {
                bail!("`expansion_stages` = 0 must be ≥ 1");
            }
            let f = self.initial_radius_fraction;
            if !(f > 0.0 && f <= 1.0) {
                bail!("`initial_radius_fraction` = {f} is out of range (0, 1]");
            }
            if 2.0 * self.r_max > self.width.min(self.height) {
                bail!(
                    "`r_max` = {} does not fit the box {} × {}",
                    self.r_max,
                    self.width,
                    self.height
                );
            }
        }
        for (k, p) in self.particles.iter().enumerate() {
            let key = |f: &str| format!("particles[{k}].{f}");
            check::finite(&key("x"), p.x)?;
            check::finite(&key("y"), p.y)?;
            check::positive(&key("r"), p.r)?;
            check::finite(&key("vx"), p.vx)?;
            check::finite(&key("vy"), p.vy)?;
            check::finite(&key("omega"), p.omega)?;
        }
        Ok(())
    }
}

/// Build the scene (and equilibrate it) from the parameters.
pub fn run(p: &PrepareParams, tel: &mut TelemetryWriter) -> Result<Scene> {
    let mut rng = RngState::from_seed_u64(p.seed).generator();
    let mut particles = Particles::default();
    let explicit = !p.particles.is_empty();
    if explicit {
        for (k, e) in p.particles.iter().enumerate() {
            particles.push(
                k as u32,
                Vector2::new(e.x, e.y),
                Vector2::new(e.vx, e.vy),
                e.omega,
                e.r,
                p.material.density,
                KindId(0),
            );
            particles.fixed[k] = e.fixed;
        }
    } else {
        generate(p, &mut rng, &mut particles)?;
    }
    let kinds = vec![Kind::of_role(Role::Sediment, p.material.clone())];
    let mut scene = Scene {
        interactions: InteractionTable::linear_between(&kinds),
        particles,
        kinds,
        walls: WallSet::rectangle(p.width, p.height, p.wall.kn, p.wall.ks, p.wall.friction),
        contacts: ContactStore::default(),
        settings: Settings {
            damping: p.damping,
            gravity: Vector2::new(p.gravity[0], p.gravity[1]),
            dt_safety: p.dt_safety,
            max_overlap_ratio: p.max_overlap_ratio,
        },
        time: 0.0,
        step: 0,
        rng: RngState::capture(&rng),
        fixes: Vec::new(),
        clumps: Vec::new(),
        bonds: Vec::new(),
        next_id: 0,
    };
    scene.next_id = scene.particles.next_id();
    if explicit {
        check_explicit_layout(&scene, p.max_overlap_ratio)?;
    }
    if explicit && !p.equilibrate {
        return Ok(scene);
    }
    let final_radius = scene.particles.radius.clone();
    if !explicit {
        let f0 = p.initial_radius_fraction;
        for k in 1..=p.expansion_stages {
            let f = f0 * (1.0 / f0).powf(k as f64 / p.expansion_stages as f64);
            for (r, r_final) in scene.particles.radius.iter_mut().zip(&final_radius) {
                *r = r_final * f;
            }
            scene
                .particles
                .vel
                .iter_mut()
                .for_each(|v| *v = Vector2::zeros());
            scene.particles.omega.iter_mut().for_each(|w| *w = 0.0);
            tel.event(
                scene.step,
                "expansion",
                serde_json::json!({"stage": k, "radius_fraction": f}),
            )?;
            let dt = time_step(&scene).context("no free particle to integrate")?;
            cycle(
                &mut scene,
                dt,
                p.steps_per_expansion,
                p.telemetry_every,
                tel,
                |_, _| false,
            )?;
        }
        // Land exactly on the drawn radii (the last factor is 1 up to rounding).
        scene.particles.radius = final_radius;
    }
    let dt = time_step(&scene).context("no free particle to integrate")?;
    let tol = p.ufr_tolerance;
    let (steps, ok) = cycle(
        &mut scene,
        dt,
        p.max_steps,
        p.telemetry_every,
        tel,
        |_, s| s.unbalanced_ratio() < tol,
    )?;
    if !ok {
        bail!(
            "prepare did not equilibrate: unbalanced-force ratio still ≥ {tol} after max_steps = {} steps (raise `max_steps` or `ufr_tolerance`)",
            p.max_steps
        );
    }
    let reached = true_porosity(&scene);
    tel.event(
        scene.step,
        "equilibrated",
        serde_json::json!({"steps": steps, "porosity": reached}),
    )?;
    if !explicit && (reached - p.porosity).abs() > p.porosity_tolerance {
        bail!(
            "prepare reached porosity {reached:.4} (overlaps subtracted), not the target `porosity` = {} within `porosity_tolerance` = {}: {}",
            p.porosity,
            p.porosity_tolerance,
            if reached > p.porosity {
                "the disks cannot pack that dense; raise `porosity`"
            } else {
                "raise `porosity_tolerance` or change the radius range"
            }
        );
    }
    Ok(scene)
}

/// An explicit particle list must lie in the box and not overlap beyond
/// the instability bound: refused before any stepping, naming the
/// particles. Smaller overlaps are a legitimate initial condition (a pair
/// released from overlap).
fn check_explicit_layout(scene: &Scene, max_overlap_ratio: f64) -> Result<()> {
    let p = &scene.particles;
    let (w, h) = (scene.walls.width(), scene.walls.height());
    for i in 0..p.len() {
        let (c, r) = (p.pos[i], p.radius[i]);
        if !(c.x > 0.0 && c.x < w && c.y > 0.0 && c.y < h) {
            bail!(
                "`particles[{i}]` at ({}, {}) lies outside the box [0, {w}] × [0, {h}]",
                c.x,
                c.y
            );
        }
        let gap = c.x.min(w - c.x).min(c.y).min(h - c.y);
        if r - gap >= max_overlap_ratio * r {
            bail!(
                "`particles[{i}]` (r = {r}) overlaps a wall by {:.3} of its radius at step 0, beyond `max_overlap_ratio` = {max_overlap_ratio}",
                (r - gap) / r
            );
        }
    }
    // Sweep along x: pairs closer in x than the largest diameter.
    let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&a, &b| p.pos[a].x.total_cmp(&p.pos[b].x).then(a.cmp(&b)));
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if p.pos[j].x - p.pos[i].x > p.radius[i] + r_max {
                break;
            }
            let overlap = p.radius[i] + p.radius[j] - (p.pos[i] - p.pos[j]).norm();
            let r_small = p.radius[i].min(p.radius[j]);
            if overlap >= max_overlap_ratio * r_small {
                let (a, b) = (i.min(j), i.max(j));
                bail!(
                    "explicit particles: particle {a} and particle {b} overlap by {:.3} of the smaller radius at step 0, beyond `max_overlap_ratio` = {max_overlap_ratio}",
                    overlap / r_small
                );
            }
        }
    }
    Ok(())
}

/// Draw radii and place centres without overlap at the reduced radius.
fn generate(
    p: &PrepareParams,
    rng: &mut rand_chacha::ChaCha8Rng,
    out: &mut Particles,
) -> Result<()> {
    let target = (1.0 - p.porosity) * p.width * p.height;
    let mut radii = Vec::new();
    let mut area = 0.0;
    while area < target {
        let r = p.r_min + (p.r_max - p.r_min) * rng.random::<f64>();
        area += PI * r * r;
        radii.push(r);
    }
    let scale = (target / area).sqrt();
    radii.iter_mut().for_each(|r| *r *= scale);

    // Random sequential addition at the reduced radius, checked on a grid.
    let f0 = p.initial_radius_fraction;
    let cell = 2.0 * p.r_max * f0;
    let nx = ((p.width / cell).ceil() as usize).max(1);
    let ny = ((p.height / cell).ceil() as usize).max(1);
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    let mut placed: Vec<(Vector2<f64>, f64)> = Vec::with_capacity(radii.len());
    const ATTEMPTS: usize = 10_000;
    for (k, &r) in radii.iter().enumerate() {
        let rr = r * f0;
        let mut ok = None;
        for _ in 0..ATTEMPTS {
            let x = r + (p.width - 2.0 * r) * rng.random::<f64>();
            let y = r + (p.height - 2.0 * r) * rng.random::<f64>();
            let c = Vector2::new(x, y);
            let (cx, cy) = (
                ((x / cell) as usize).min(nx - 1),
                ((y / cell) as usize).min(ny - 1),
            );
            let free = (cy.saturating_sub(1)..=(cy + 1).min(ny - 1)).all(|yy| {
                (cx.saturating_sub(1)..=(cx + 1).min(nx - 1)).all(|xx| {
                    grid[yy * nx + xx].iter().all(|&o| {
                        let (po, ro) = placed[o as usize];
                        (po - c).norm() >= ro + rr
                    })
                })
            });
            if free {
                ok = Some((c, cy * nx + cx));
                break;
            }
        }
        let Some((c, cellid)) = ok else {
            bail!(
                "could not place particle {k} of {} without overlap in {ATTEMPTS} tries: lower `initial_radius_fraction` or raise `porosity`",
                radii.len()
            );
        };
        grid[cellid].push(k as u32);
        placed.push((c, rr));
        out.push(
            k as u32,
            c,
            Vector2::zeros(),
            0.0,
            r,
            p.material.density,
            KindId(0),
        );
    }
    Ok(())
}

impl Budgeted for PrepareParams {
    /// Generated: (1 − n) W H / (π E[r²]) disks, E[r²] of the uniform
    /// radius range; steps: the expansions and the equilibration budget.
    fn need(&self, _: f64, _: Option<&Scene>) -> Need {
        let steps =
            self.expansion_stages as f64 * self.steps_per_expansion as f64 + self.max_steps as f64;
        let from_steps = "`expansion_stages` × `steps_per_expansion` + `max_steps`";
        if !self.particles.is_empty() {
            return Need::new(
                self.particles.len() as f64,
                "`particles`",
                steps,
                from_steps,
            );
        }
        let (a, b) = (self.r_min, self.r_max);
        let mean_r2 = (a * a + a * b + b * b) / 3.0;
        let n = (1.0 - self.porosity) * self.width * self.height / (PI * mean_r2);
        Need::new(
            n,
            "`width` × `height` over the radius range `r_min`–`r_max`",
            steps,
            from_steps,
        )
    }
}

impl crate::model::integration::StageKnobs for PrepareParams {}
