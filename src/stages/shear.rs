//! `shear`: direct shear box (thesis p3 §4.1.1, fig. 4a). The sample's box
//! is split at mid-height: the lower side walls stay, the upper side walls
//! and the rough top platen move at a constant velocity, while the platen's
//! servo holds the normal stress. `direction = "vertical"` first turns the
//! sample by 90° (the layering then stands upright), so the same box
//! measures the strength across the fabric — the anisotropy test.
//!
//! Shear stress τ = (F_upper-left − F_upper-right + platen drag) / L, with
//! L the box length; normal stress from the platen. Quasi-static criterion:
//! the inertial number I = γ̇ d̄ √(ρ/σ_n), γ̇ = v / H, must stay below
//! `max_inertial_number` (default 1e-3), else the stage refuses to run.

use super::cycle::cycle;
use crate::budget::{Budgeted, Need};
use crate::check;
use crate::engine::time_step;
use crate::model::walls::{BOTTOM, LEFT, RIGHT, TOP};
use crate::model::{ContactStore, Scene, Servo};
use crate::telemetry::TelemetryWriter;
use anyhow::{bail, Context, Result};
use nalgebra::Vector2;
use serde::{Deserialize, Serialize};

pub const TOPIC: &str = "/clathrate/shear";
const SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"clathrate.ShearRecord","type":"object","properties":{"step":{"type":"integer"},"displacement":{"type":"number","description":"m"},"shear_stress":{"type":"number","description":"Pa"},"normal_stress":{"type":"number","description":"Pa"},"dilation":{"type":"number","description":"top platen rise, m"}}}"#;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShearDirection {
    Horizontal,
    Vertical,
}

fn d_dir() -> ShearDirection {
    ShearDirection::Horizontal
}
fn d_step() -> f64 {
    1e-4
}
fn d_total() -> f64 {
    0.1
}
fn d_inertial() -> f64 {
    1e-3
}
fn d_gain() -> f64 {
    0.9
}
fn d_wall_step() -> f64 {
    0.002
}
fn d_every() -> u64 {
    10
}
fn d_friction() -> f64 {
    0.5
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShearParams {
    /// Normal stress held on the top platen, Pa.
    pub normal_stress: f64,
    #[serde(default = "d_dir")]
    pub direction: ShearDirection,
    /// Upper-box displacement per step, in mean radii.
    #[serde(default = "d_step")]
    pub displacement_per_step: f64,
    /// Total displacement, as a fraction of the box length.
    #[serde(default = "d_total")]
    pub total_displacement: f64,
    #[serde(default = "d_inertial")]
    pub max_inertial_number: f64,
    /// Servo gain and speed cap of the platen (as in `compress`; a gain of
    /// 0.9 keeps the normal stress within ≈ 2 % while the sample dilates).
    #[serde(default = "d_gain")]
    pub gain: f64,
    #[serde(default = "d_wall_step")]
    pub max_wall_step: f64,
    /// Friction of the top and bottom platens (rough).
    #[serde(default = "d_friction")]
    pub platen_friction: f64,
    #[serde(default = "d_every")]
    pub telemetry_every: u64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShearRecord {
    pub step: u64,
    pub displacement: f64,
    pub shear_stress: f64,
    pub normal_stress: f64,
    pub dilation: f64,
}

impl ShearParams {
    pub fn validate(&self) -> Result<()> {
        check::positive("normal_stress", self.normal_stress)?;
        check::positive("displacement_per_step", self.displacement_per_step)?;
        check::positive("total_displacement", self.total_displacement)?;
        check::positive("max_inertial_number", self.max_inertial_number)?;
        if !(self.gain > 0.0 && self.gain <= 1.0) {
            bail!("`gain` = {} is out of range (0, 1]", self.gain);
        }
        check::positive("max_wall_step", self.max_wall_step)?;
        check::non_negative("platen_friction", self.platen_friction)?;
        if self.telemetry_every == 0 {
            bail!("`telemetry_every` = 0 must be ≥ 1");
        }
        Ok(())
    }
}

/// Turn the sample by −90° inside its box: (x, y) → (y, W − x).
fn rotate_quarter(s: &mut Scene) {
    let w = s.walls.walls[RIGHT].position;
    let rot = |v: Vector2<f64>| Vector2::new(v.y, -v.x);
    let p = &mut s.particles;
    for i in 0..p.len() {
        p.pos[i] = Vector2::new(p.pos[i].y, w - p.pos[i].x);
        p.vel[i] = rot(p.vel[i]);
        p.rot[i] -= std::f64::consts::FRAC_PI_2;
    }
    for c in s.clumps.iter_mut() {
        c.com = Vector2::new(c.com.y, w - c.com.x);
        c.vel = rot(c.vel);
        c.angle -= std::f64::consts::FRAC_PI_2;
    }
    let old: Vec<f64> = s.walls.walls.iter().map(|x| x.position).collect();
    // New left/right = old bottom/top; new bottom/top = W − old right/left.
    s.walls.walls[LEFT].position = old[BOTTOM];
    s.walls.walls[RIGHT].position = old[TOP];
    s.walls.walls[BOTTOM].position = w - old[RIGHT];
    s.walls.walls[TOP].position = w - old[LEFT];
    for w in 0..s.walls.walls.len() {
        s.walls.walls[w].velocity = 0.0;
        s.set_servo(w, None);
    }
    // Wall indices changed: contact history with walls (and the pair
    // frames) restart; the next step finds every contact again.
    s.contacts = ContactStore::default();
}

pub fn run(input: &Scene, p: &ShearParams, tel: &mut TelemetryWriter) -> Result<Scene> {
    if input.walls.walls.len() != 4 {
        bail!(
            "shear needs the four-wall box of prepare/compress (found {} walls)",
            input.walls.walls.len()
        );
    }
    let mut s = input.clone();
    if p.direction == ShearDirection::Vertical {
        rotate_quarter(&mut s);
    }
    let dt = time_step(&s).context("shear: no free particle to integrate")?;
    let pp = &s.particles;
    let r_mean = pp.radius.iter().sum::<f64>() / pp.len() as f64;
    let r_min = pp.radius.iter().cloned().fold(f64::INFINITY, f64::min);
    let density = pp.density.iter().sum::<f64>() / pp.len() as f64;
    let (len, height) = (s.walls.width(), s.walls.height());
    let v = p.displacement_per_step * r_mean / dt;
    let inertial = v / height * 2.0 * r_mean * (density / p.normal_stress).sqrt();
    if inertial > p.max_inertial_number {
        bail!(
            "shear rate too fast for quasi-static shearing: inertial number I = {inertial:.3e} > max_inertial_number = {} (lower `displacement_per_step` = {})",
            p.max_inertial_number,
            p.displacement_per_step
        );
    }
    // Split box: lower side walls below mid-height, upper halves above.
    let mid = 0.5 * (s.walls.walls[BOTTOM].position + s.walls.walls[TOP].position);
    for w in [LEFT, RIGHT] {
        let mut upper = s.walls.walls[w].clone();
        upper.name = format!("upper {}", upper.name);
        upper.extent = Some([mid, f64::INFINITY]);
        upper.velocity = v;
        s.walls.walls[w].extent = Some([f64::NEG_INFINITY, mid]);
        s.walls.walls.push(upper);
    }
    let (ul, ur) = (4, 5);
    for w in [BOTTOM, TOP] {
        s.walls.walls[w].friction = p.platen_friction;
        s.walls.walls[w].ks = s.walls.walls[w].kn;
    }
    s.walls.walls[TOP].tangential_velocity = v;
    s.set_servo(
        TOP,
        Some(Servo {
            target_stress: p.normal_stress,
            gain: p.gain,
            max_speed: p.max_wall_step * r_min / dt,
        }),
    );
    tel.add_channel(TOPIC, "clathrate.ShearRecord", SCHEMA)?;
    let steps = (p.total_displacement * len / (v * dt)).ceil() as u64;
    let top0 = s.walls.walls[TOP].position;
    let mut records = Vec::new();
    let every = p.telemetry_every;
    let mut k = 0u64;
    cycle(&mut s, dt, steps, u64::MAX, tel, |sc, st| {
        k += 1;
        if k.is_multiple_of(every) {
            // Force of the platen on the sample along +x is minus the
            // shear force on the disks along t = (−1, 0).
            let tau = (st.wall_force[ul] - st.wall_force[ur] - st.wall_shear[TOP]) / len;
            records.push(ShearRecord {
                step: sc.step,
                displacement: k as f64 * v * dt,
                shear_stress: tau,
                normal_stress: st.wall_stress[TOP],
                dilation: sc.walls.walls[TOP].position - top0,
            });
        }
        false
    })?;
    for r in &records {
        tel.record(TOPIC, r.step, r)?;
    }
    let peak = records
        .iter()
        .map(|r| r.shear_stress)
        .fold(f64::MIN, f64::max);
    let tail = &records[records.len() * 9 / 10..];
    let residual = tail.iter().map(|r| r.shear_stress).sum::<f64>() / tail.len().max(1) as f64;
    let worst = records
        .iter()
        .skip(records.len() / 20)
        .map(|r| ((r.normal_stress - p.normal_stress) / p.normal_stress).abs())
        .fold(0.0, f64::max);
    tel.event(
        s.step,
        "shear_result",
        serde_json::json!({
            "peak_shear_stress": peak,
            "residual_shear_stress": residual,
            "normal_stress": p.normal_stress,
            "max_normal_stress_deviation": worst,
            "inertial_number": inertial,
            "steps": steps,
        }),
    )?;
    Ok(s)
}

impl Budgeted for ShearParams {
    /// Steps = total displacement / displacement per step, known once the
    /// input's box and mean radius are.
    fn need(&self, n: f64, input: Option<&Scene>) -> Need {
        let steps = input.map_or(0.0, |s| {
            let p = &s.particles;
            let r_mean = p.radius.iter().sum::<f64>() / p.len().max(1) as f64;
            self.total_displacement * s.walls.width() / (self.displacement_per_step * r_mean)
        });
        Need::keeps(n, steps, "`total_displacement` / `displacement_per_step`")
    }
}

impl crate::model::integration::StageKnobs for ShearParams {}
