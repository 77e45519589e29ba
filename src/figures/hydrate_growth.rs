//! Hydrate grown in a pore of coarse and of fine sediment (pipeline
//! `pore_growth.toml`): p2-f16 (sand ≈ 0.091 mm and silt ≈ 0.0091 mm,
//! whole samples at one scale bar and pore details) and p1-f4 / p1-f5
//! (coarse and 5× finer, force directions in the hydrate disks).
//!
//! The finer samples are the same pipeline with every length of `prepare`
//! scaled (same seed: the same relative geometry) and the area rate scaled
//! inversely (the time step shrinks with the size, so the same number of
//! steps grows the same relative hydrate area). The measures, per sample,
//! in the CSV: the hydrate cluster's compactness C = A / (2π R_g²) (1 for a
//! round body, lower when it reaches into pore corners), its aspect ratio,
//! and the mean displacement of the grains within two mean grain diameters
//! of the nucleus during growth, in grain radii.

use super::compression::SEDIMENT;
use super::plot::write_csv;
use super::scene_plot::{disks_of, scene_figure, ScenePlot, Segment};
use super::shells::HYDRATE;
use super::FigureContext;
use crate::analysis::hydrate_shape::{cluster_shape, grain_motion, ClusterShape, GrainMotion};
use crate::engine::{step, time_step, Workspace};
use crate::model::walls::{BOTTOM, LEFT, RIGHT, TOP};
use crate::model::{Role, Scene};
use crate::pipeline::PipelineSpec;
use crate::registry::StageParams;
use anyhow::{bail, Context, Result};
use nalgebra::Vector2;
use plotters::style::{RGBColor, BLACK};

const PIPELINE: &str = "pore_growth.toml";

/// A grown sample: the grown state and its measures.
pub struct Grown {
    /// Length factor against the pipeline's (sand) sample.
    pub factor: f64,
    pub after: Scene,
    pub shape: ClusterShape,
    /// How the grains near the nucleus moved during growth.
    pub motion: GrainMotion,
    /// Mean grain radius, m.
    pub r_mean: f64,
}

fn grown(ctx: &FigureContext, factor: f64) -> Result<Grown> {
    grown_with(ctx, factor, None)
}

/// Run (or reuse) the pipeline with every length scaled by `factor`, and
/// with `seed` for both the packing and the growth draws if given.
pub fn grown_with(ctx: &FigureContext, factor: f64, seed: Option<u64>) -> Result<Grown> {
    let spec = PipelineSpec::load(&ctx.pipelines.join(PIPELINE), ctx.scale, &[])?;
    let mut sets = Vec::new();
    if let Some(seed) = seed {
        for s in &spec.stages {
            if matches!(s.params, StageParams::Prepare(_) | StageParams::Grow(_)) {
                sets.push(format!("{}.seed={seed}", s.label));
            }
        }
    }
    for s in &spec.stages {
        match &s.params {
            StageParams::Prepare(p) if factor != 1.0 => {
                for (k, v) in [
                    ("width", p.width),
                    ("height", p.height),
                    ("r_min", p.r_min),
                    ("r_max", p.r_max),
                ] {
                    sets.push(format!("{}.{k}={:e}", s.label, v * factor));
                }
            }
            StageParams::Grow(g) if factor != 1.0 => {
                sets.push(format!("{}.area_rate={:e}", s.label, g.area_rate / factor));
            }
            _ => {}
        }
    }
    let results = ctx.pipeline_with(PIPELINE, &sets)?;
    let cache = ctx.cache();
    let before = cache
        .load(&FigureContext::stage_id(&results, "compress")?)?
        .scene;
    let gid = FigureContext::stage_id(&results, "grow")?;
    let after = cache.load(&gid)?.scene;
    let shape = cluster_shape(&after, Role::Hydrate).context("no hydrate grown")?;
    let nucleus = crate::telemetry::read_events(&cache.telemetry(&gid)?)?
        .into_iter()
        .find(|e| e["event"] == "nucleation")
        .and_then(|e| {
            Some(Vector2::new(
                e["detail"]["x"].as_f64()?,
                e["detail"]["y"].as_f64()?,
            ))
        })
        .context("grow telemetry has no nucleation event")?;
    let p = &before.particles;
    let grains: Vec<usize> = (0..p.len())
        .filter(|&i| before.role_of(i) != Role::Hydrate)
        .collect();
    if grains.is_empty() {
        bail!("the compressed sample has no grains");
    }
    let r_mean = grains.iter().map(|&i| p.radius[i]).sum::<f64>() / grains.len() as f64;
    let motion = grain_motion(&before, &after, Role::Hydrate, nucleus, 4.0 * r_mean);
    Ok(Grown {
        factor,
        after,
        shape,
        motion,
        r_mean,
    })
}

/// Net force on every particle of the grown state (contacts, Mie), from one
/// force evaluation of a copy — the forces the checkpoint's state exerts.
fn forces(s: &Scene) -> Result<Vec<Vector2<f64>>> {
    let mut copy = s.clone();
    let dt = time_step(&copy).context("no free particle")?;
    let mut ws = Workspace::default();
    step(&mut copy, &mut ws, dt)?;
    Ok((0..s.particles.len()).map(|i| ws.force(i)).collect())
}

/// Draw a grown sample inside `bounds`; force directions in the hydrate
/// disks when `arrows`; a black scale bar of `bar` m in the bottom left.
fn draw(
    ctx: &FigureContext,
    id: &str,
    title: String,
    g: &Grown,
    bounds: (f64, f64, f64, f64),
    arrows: bool,
    bar: f64,
) -> Result<()> {
    let s = &g.after;
    let p = &s.particles;
    // Disks reaching past the top edge are left out: drawn, they would
    // cover the title above the frame.
    let inside = |i: usize| {
        let q = p.pos[i];
        q.x + p.radius[i] > bounds.0
            && q.x - p.radius[i] < bounds.1
            && q.y + p.radius[i] > bounds.2
            && q.y + p.radius[i] <= bounds.3
    };
    let disks = disks_of(p, |i| {
        if s.role_of(i) == Role::Hydrate {
            HYDRATE
        } else {
            SEDIMENT
        }
    })
    .into_iter()
    .enumerate()
    .filter(|(i, _)| inside(*i))
    .map(|(_, d)| d)
    .collect();
    let mut segments = Vec::new();
    if arrows {
        let f = forces(s)?;
        for (i, fi) in f.iter().enumerate() {
            if s.role_of(i) != Role::Hydrate || !inside(i) || fi.norm() == 0.0 {
                continue;
            }
            let d = fi / fi.norm() * p.radius[i];
            segments.push(Segment {
                a: (p.pos[i].x, p.pos[i].y),
                b: (p.pos[i].x + d.x, p.pos[i].y + d.y),
                color: BLACK,
                width: 0.0,
            });
        }
    }
    let (x0, y0) = (bounds.0, bounds.2);
    let (w, h) = (bounds.1 - bounds.0, bounds.3 - bounds.2);
    let y = y0 + 0.04 * h;
    segments.push(Segment {
        a: (x0 + 0.04 * w, y),
        b: (x0 + 0.04 * w + bar, y),
        color: RGBColor(0, 0, 0),
        width: 0.3,
    });
    let plot = ScenePlot {
        title,
        bounds,
        disks,
        dashed: vec![],
        segments,
    };
    scene_figure(&ctx.out, id, 900, &plot)
}

fn box_of(s: &Scene) -> (f64, f64, f64, f64) {
    let w = &s.walls.walls;
    (
        w[LEFT].position,
        w[RIGHT].position,
        w[BOTTOM].position,
        w[TOP].position,
    )
}

/// A square of `half` around the hydrate centroid.
fn detail_of(g: &Grown, half: f64) -> (f64, f64, f64, f64) {
    let c = g.shape.centroid;
    (c.x - half, c.x + half, c.y - half, c.y + half)
}

fn measure_row(g: &Grown) -> Vec<f64> {
    vec![
        g.factor,
        2.0 * g.r_mean,
        g.shape.disks as f64,
        g.shape.area / g.after.box_area(),
        g.shape.compactness,
        g.shape.aspect_ratio,
        g.motion.displacement,
        g.motion.radial,
        g.motion.grains as f64,
    ]
}

const MEASURES: [&str; 9] = [
    "length_factor",
    "mean_grain_diameter_m",
    "hydrate_disks",
    "hydrate_area_fraction",
    "compactness",
    "aspect_ratio",
    "grain_displacement_radii",
    "grain_outward_radii",
    "grains_measured",
];

fn summary(name: &str, g: &Grown) -> String {
    format!(
        "{name} {:.0} µm: C {:.2}, R {:.2}, grains out {:.3} radii",
        2e6 * g.r_mean,
        g.shape.compactness,
        g.shape.aspect_ratio,
        g.motion.radial
    )
}

/// p2-f16: sand and silt after growth (a, b; one scale bar), pore details
/// (c, d).
pub fn sand_and_silt(ctx: &FigureContext, id: &str) -> Result<()> {
    let sand = grown(ctx, 1.0)?;
    let silt = grown(ctx, 0.1)?;
    // One absolute scale bar: a tenth of the sand sample's width.
    let bar = 0.1 * (box_of(&sand.after).1 - box_of(&sand.after).0);
    draw(
        ctx,
        &format!("{id}a"),
        format!("(a) {}; bar {:.0} µm", summary("sand", &sand), bar * 1e6),
        &sand,
        box_of(&sand.after),
        false,
        bar,
    )?;
    // The silt sample drawn in a frame of the sand's size, so the bar and
    // the grains are to the same scale as (a).
    let sb = box_of(&silt.after);
    let (cx, cy) = (0.5 * (sb.0 + sb.1), 0.5 * (sb.2 + sb.3));
    let (hw, hh) = (
        0.5 * (box_of(&sand.after).1 - box_of(&sand.after).0),
        0.5 * (box_of(&sand.after).3 - box_of(&sand.after).2),
    );
    draw(
        ctx,
        &format!("{id}b"),
        format!("(b) {}; same bar", summary("silt", &silt)),
        &silt,
        (cx - hw, cx + hw, cy - hh, cy + hh),
        false,
        bar,
    )?;
    draw(
        ctx,
        &format!("{id}c"),
        format!(
            "(c) sand pore detail; bar {:.1} µm",
            4e6 * sand.r_mean / 4.0
        ),
        &sand,
        detail_of(&sand, 2.5 * sand.r_mean),
        false,
        sand.r_mean,
    )?;
    draw(
        ctx,
        &format!("{id}d"),
        format!("(d) silt pore detail; bar {:.2} µm", 1e6 * silt.r_mean),
        &silt,
        detail_of(&silt, 2.5 * silt.r_mean),
        false,
        silt.r_mean,
    )?;
    write_csv(
        &ctx.out,
        id,
        &MEASURES,
        &[measure_row(&sand), measure_row(&silt)],
    )
}

/// p1-f4 (coarse) and p1-f5 (5× finer): same relative geometry and hydrate
/// area, force directions in the hydrate disks, bars of one absolute length.
fn coarse_or_fine(ctx: &FigureContext, id: &str, factor: f64) -> Result<()> {
    let g = grown(ctx, factor)?;
    let coarse_r = if factor == 1.0 {
        g.r_mean
    } else {
        g.r_mean / factor
    };
    let bar = 0.5 * coarse_r;
    let name = if factor == 1.0 { "coarse" } else { "5× finer" };
    draw(
        ctx,
        id,
        format!("{}; bar {:.1} µm", summary(name, &g), bar * 1e6),
        &g,
        detail_of(&g, 3.0 * g.r_mean),
        true,
        bar,
    )?;
    write_csv(&ctx.out, id, &MEASURES, &[measure_row(&g)])
}

pub fn coarse(ctx: &FigureContext, id: &str) -> Result<()> {
    coarse_or_fine(ctx, id, 1.0)
}

pub fn fine(ctx: &FigureContext, id: &str) -> Result<()> {
    coarse_or_fine(ctx, id, 0.2)
}
