//! Hydrate grown in a pore of coarse and of fine sediment (pipeline
//! `pore_growth.toml`): p2-f16 (sand ≈ 0.091 mm and silt ≈ 0.0091 mm,
//! whole samples at one scale bar and pore details) and p1-f4 / p1-f5
//! (coarse and 5× finer, force directions in the hydrate disks).
//!
//! The finer samples are the same compressed packing scaled (stage
//! `scale`: the very pores, not a packing redrawn at another size) and
//! the area rate scaled by factor^-1.5 (the hydrate's time step goes with
//! σ^1.5, so every size takes the same number of steps to grow the same
//! relative hydrate area). Every figure runs [`SEEDS`] (packing and growth
//! draws): the panels show the first, the CSV has every sample and the
//! paired differences finer − coarser with their 95 % intervals. The
//! measures: the hydrate body's compactness C = A / (2π R_g²) (1 for a
//! round body, lower when it reaches into pore corners), its aspect ratio,
//! and the mean (outward) displacement of the grains within two mean grain
//! diameters of the nucleus during growth, in grain radii.

use super::compression::SEDIMENT;
use super::plot::write_table;
use super::scene_plot::{disks_of, scene_figure, ScenePlot, Segment};
use super::shells::HYDRATE;
use super::FigureContext;
use crate::analysis::hydrate_shape::{cluster_shape, grain_motion, ClusterShape, GrainMotion};
use crate::analysis::statistics::mean_ci95;
use crate::engine::{step, time_step, Workspace};
use crate::experiments::pressure_tensor::mie_pairs;
use crate::model::integration::StageKnobs;
use crate::model::walls::{BOTTOM, LEFT, RIGHT, TOP};
use crate::model::{Role, Scene};
use crate::pipeline::{PipelineSpec, Scale};
use crate::registry::StageParams;
use anyhow::{bail, Context, Result};
use nalgebra::Vector2;
use plotters::style::{RGBColor, BLACK};

const PIPELINE: &str = "pore_growth.toml";

/// Packing and growth seeds of every pore-growth figure; the panels show
/// the first. Smoke scale runs the first two (a paired interval still).
pub const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

fn seeds(ctx: &FigureContext) -> &'static [u64] {
    match ctx.scale {
        Scale::Full => &SEEDS,
        Scale::Smoke => &SEEDS[..2],
    }
}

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

/// Run (or reuse) the pipeline with `seed` for both the packing and the
/// growth draws, the packing scaled by `factor`.
pub fn grown_with(ctx: &FigureContext, factor: f64, seed: u64) -> Result<Grown> {
    let spec = PipelineSpec::load(&ctx.pipelines.join(PIPELINE), ctx.scale, &[])?;
    let mut sets = Vec::new();
    for s in &spec.stages {
        if matches!(s.params, StageParams::Prepare(_) | StageParams::Grow(_)) {
            sets.push(format!("{}.seed={seed}", s.label));
        }
    }
    if !spec
        .stages
        .iter()
        .any(|s| matches!(s.params, StageParams::Scale(_)))
    {
        bail!("{PIPELINE} has no `scale` stage: the finer samples are its packing scaled");
    }
    if factor != 1.0 {
        for s in &spec.stages {
            match &s.params {
                StageParams::Scale(_) => sets.push(format!("{}.factor={factor:e}", s.label)),
                StageParams::Grow(g) => sets.push(format!(
                    "{}.area_rate={:e}",
                    s.label,
                    g.area_rate * factor.powf(-1.5)
                )),
                _ => {}
            }
        }
    }
    let results = ctx.pipeline_with(PIPELINE, &sets)?;
    let cache = ctx.cache();
    // The grains' reference positions: the packing as growth found it
    // (after `scale`, at this sample's size).
    let before = cache
        .load(&FigureContext::stage_id(&results, "scale")?)?
        .scene;
    let gid = FigureContext::stage_id(&results, "grow")?;
    let mut after = cache.load(&gid)?.scene;
    // The figure holds the grown state on (its force means): under the
    // grow stage's own settings (damping, time-step safety, overlap bound),
    // which the stage took off its output, not the scene's defaults.
    let knobs = spec
        .stages
        .iter()
        .find_map(|s| match &s.params {
            StageParams::Grow(g) => Some(g.integration(Some(&after))),
            _ => None,
        })
        .context("no grow stage")?;
    knobs.apply_settings(&mut after.settings);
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

/// The hydrate's own ("applied", thesis p1 f4) force on each hydrate disk:
/// the sum of its Mie 7-6 pair forces (attraction and the overlap spring)
/// in the grown state. Zero for a disk of another kind.
fn hydrate_forces(s: &Scene) -> Result<Vec<Vector2<f64>>> {
    let p = &s.particles;
    let kind = (0..p.len())
        .find(|&i| s.role_of(i) == Role::Hydrate)
        .map(|i| p.kind[i])
        .context("no hydrate disk")?;
    let pairs = mie_pairs(s, kind).context("the hydrate kind has no Mie law with a cutoff")?;
    let mut f = vec![Vector2::zeros(); p.len()];
    for t in pairs {
        // f > 0 repulsive: a is pushed away from b.
        let u = t.d / t.d.norm() * t.f;
        f[t.a] -= u;
        f[t.b] += u;
    }
    Ok(f)
}

/// A colour key: swatch and label per entry.
type Key = Vec<(RGBColor, String)>;

/// Steps the force field is averaged over.
const FORCE_STEPS: usize = 5000;

/// Arrow colours by the cell force's magnitude, weakest first.
const ARROW: [RGBColor; 3] = [
    RGBColor(255, 236, 110),
    RGBColor(255, 150, 30),
    RGBColor(215, 20, 20),
];

/// Time means over FORCE_STEPS steps of a copy of the grown state (the
/// agitated disks' forces fluctuate from step to step).
struct MeanForces {
    /// The hydrate's own force summed over the disks in each cell of a
    /// `cells` × `cells` grid (Eulerian cell sums), row by row.
    cell: Vec<Vector2<f64>>,
    /// Whether a hydrate disk was ever in the cell.
    seen: Vec<bool>,
    /// The hydrate's push on each particle: the normal forces of its
    /// hydrate contacts (the hydrate–grain contact has no friction); zero
    /// for hydrate disks.
    push: Vec<Vector2<f64>>,
}

fn mean_forces(s: &Scene, bounds: (f64, f64, f64, f64), cells: usize) -> Result<MeanForces> {
    let (x0, y0) = (bounds.0, bounds.2);
    let h = (bounds.1 - bounds.0) / cells as f64;
    let w = 1.0 / FORCE_STEPS as f64;
    let mut m = MeanForces {
        cell: vec![Vector2::zeros(); cells * cells],
        seen: vec![false; cells * cells],
        push: vec![Vector2::zeros(); s.particles.len()],
    };
    let mut copy = s.clone();
    let dt = time_step(&copy).context("no free particle")?;
    let mut ws = Workspace::default();
    for _ in 0..FORCE_STEPS {
        let hydrate = copy.has_role(Role::Hydrate);
        let p = &copy.particles;
        for c in &copy.contacts.pairs {
            let (i, j) = (c.i as usize, c.j as usize);
            if hydrate[i] == hydrate[j] {
                continue;
            }
            let n = (p.pos[j] - p.pos[i]).normalize() * (c.fn_ * w);
            if hydrate[i] {
                m.push[j] += n;
            } else {
                m.push[i] -= n;
            }
        }
        for (i, fi) in hydrate_forces(&copy)?.iter().enumerate() {
            if !hydrate[i] {
                continue;
            }
            let (cx, cy) = ((p.pos[i].x - x0) / h, (p.pos[i].y - y0) / h);
            if cx < 0.0 || cy < 0.0 || cx >= cells as f64 || cy >= cells as f64 {
                continue;
            }
            let c = cy as usize * cells + cx as usize;
            m.cell[c] += fi * w;
            m.seen[c] = true;
        }
        step(&mut copy, &mut ws, dt)?;
    }
    Ok(m)
}

/// An arrow from `tail` to `tip` with a head of two strokes at ±150° from
/// `head` (a vector along the shaft, as long as the strokes).
fn arrow(
    tail: Vector2<f64>,
    tip: Vector2<f64>,
    head: Vector2<f64>,
    color: RGBColor,
) -> [Segment; 3] {
    let seg = |from: Vector2<f64>, to: Vector2<f64>| Segment {
        a: (from.x, from.y),
        b: (to.x, to.y),
        color,
        width: 0.8,
    };
    let stroke = |angle: f64| {
        let (sn, cs) = f64::sin_cos(angle);
        tip + Vector2::new(head.x * cs - head.y * sn, head.x * sn + head.y * cs)
    };
    [
        seg(tail, tip),
        seg(tip, stroke(2.618)),
        seg(tip, stroke(-2.618)),
    ]
}

/// The mean forces (`mean_forces`) as arrows, with the key: per cell an
/// arrow of one length (direction) coloured by magnitude (three bins up to
/// the largest cell); per grain a black arrow from its centre, the largest
/// push 0.8 of its grain's radius long. In a fluid at rest a cell's mean
/// is the push of the rest of the body on it: zero in the bulk, outward
/// where the body presses on what holds it (grains), inward where it pulls.
fn force_arrows(
    s: &Scene,
    bounds: (f64, f64, f64, f64),
    cells: usize,
) -> Result<(Vec<Segment>, Key)> {
    let m = mean_forces(s, bounds, cells)?;
    let h = (bounds.1 - bounds.0) / cells as f64;
    let top = m.cell.iter().map(|v| v.norm()).fold(0.0, f64::max);
    if top == 0.0 {
        bail!("no hydrate force inside the frame");
    }
    // Bins: (0, top/9], (top/9, top/3], (top/3, top].
    let edges = [top / 9.0, top / 3.0, top];
    let mut segments = Vec::new();
    for (c, v) in m.cell.iter().enumerate() {
        let f = v.norm();
        if !m.seen[c] || f == 0.0 {
            continue;
        }
        let bin = edges.iter().position(|&e| f <= e).unwrap_or(2);
        let d = v / f * (0.42 * h);
        let centre = Vector2::new(
            bounds.0 + ((c % cells) as f64 + 0.5) * h,
            bounds.2 + ((c / cells) as f64 + 0.5) * h,
        );
        segments.extend(arrow(centre - d, centre + d, d * 0.45, ARROW[bin]));
    }
    let p = &s.particles;
    let strongest = m.push.iter().map(|v| v.norm()).fold(0.0, f64::max);
    for (i, v) in m.push.iter().enumerate() {
        let q = p.pos[i];
        let seen = q.x > bounds.0 && q.x < bounds.1 && q.y > bounds.2 && q.y < bounds.3;
        if strongest == 0.0 || v.norm() < 0.02 * strongest || !seen {
            continue;
        }
        let d = v / strongest * (0.8 * p.radius[i]);
        segments.extend(arrow(q, q + d, d * 0.25, BLACK));
    }
    let n_m = |v: f64| format!("{v:.2}");
    let key = vec![
        (HYDRATE, "hydrate".to_string()),
        (SEDIMENT, "grains".to_string()),
        (ARROW[0], format!("cell force ≤ {}", n_m(edges[0]))),
        (ARROW[1], format!("{}–{}", n_m(edges[0]), n_m(edges[1]))),
        (ARROW[2], format!("{}–{} N/m", n_m(edges[1]), n_m(edges[2]))),
        (BLACK, format!("grain push, max {} N/m", n_m(strongest))),
    ];
    Ok((segments, key))
}

/// Draw a grown sample inside `bounds`; the hydrate force field in a
/// `cells` grid when given; a black scale bar of `bar` m under the frame.
#[allow(clippy::too_many_arguments)]
fn draw(
    ctx: &FigureContext,
    id: &str,
    title: String,
    g: &Grown,
    bounds: (f64, f64, f64, f64),
    cells: Option<usize>,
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
    let (segments, key) = match cells {
        Some(n) => force_arrows(s, bounds, n)?,
        None => (
            Vec::new(),
            vec![
                (HYDRATE, "hydrate".to_string()),
                (SEDIMENT, "grains".to_string()),
            ],
        ),
    };
    let plot = ScenePlot {
        rods: Vec::new(),
        scale_bar: Some(bar),
        title,
        bounds,
        disks,
        dashed: vec![],
        segments,
        key,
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

/// The per-sample measures: (CSV name, value).
fn measures(g: &Grown) -> [(&'static str, f64); 8] {
    [
        ("mean_grain_diameter_m", 2.0 * g.r_mean),
        ("hydrate_disks", g.shape.disks as f64),
        ("hydrate_area_fraction", g.shape.area / g.after.box_area()),
        ("compactness", g.shape.compactness),
        ("aspect_ratio", g.shape.aspect_ratio),
        ("grain_displacement_radii", g.motion.displacement),
        ("grain_outward_radii", g.motion.radial),
        ("grains_measured", g.motion.grains as f64),
    ]
}

/// The measures whose paired difference tests a thesis claim.
const CONTRASTS: [&str; 4] = [
    "compactness",
    "aspect_ratio",
    "grain_outward_radii",
    "grain_displacement_radii",
];

const HEADER: [&str; 6] = [
    "measure",
    "length_factor",
    "seed",
    "value",
    "ci95_half_width",
    "n",
];

/// Every seed's sample at `factor`.
fn samples(ctx: &FigureContext, factor: f64) -> Result<Vec<Grown>> {
    seeds(ctx)
        .iter()
        .map(|&s| grown_with(ctx, factor, s))
        .collect()
}

fn value(g: &Grown, name: &str) -> f64 {
    measures(g)
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, v)| *v)
        .expect("a known measure")
}

/// CSV rows: every sample's measures (seed column = its seed), the mean
/// of each contrast measure per factor (seed = "mean"), and for a pair of
/// factors the paired difference finer − coarser (factor column =
/// "finer-coarser", seed = "paired").
fn rows(sets: &[(f64, &[Grown])]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for (factor, gs) in sets {
        for (g, seed) in gs.iter().zip(SEEDS) {
            for (name, v) in measures(g) {
                out.push(vec![
                    name.to_string(),
                    format!("{factor}"),
                    seed.to_string(),
                    format!("{v}"),
                    String::new(),
                    "1".into(),
                ]);
            }
        }
        for name in CONTRASTS {
            let v: Vec<f64> = gs.iter().map(|g| value(g, name)).collect();
            let (m, h) = mean_ci95(&v);
            out.push(vec![
                name.to_string(),
                format!("{factor}"),
                "mean".into(),
                format!("{m}"),
                format!("{h}"),
                v.len().to_string(),
            ]);
        }
    }
    if let [(_, coarse), (_, fine)] = sets {
        for name in CONTRASTS {
            let d: Vec<f64> = coarse
                .iter()
                .zip(fine.iter())
                .map(|(c, f)| value(f, name) - value(c, name))
                .collect();
            let (m, h) = mean_ci95(&d);
            out.push(vec![
                name.to_string(),
                "finer-coarser".into(),
                "paired".into(),
                format!("{m}"),
                format!("{h}"),
                d.len().to_string(),
            ]);
        }
    }
    out
}

/// Mean ± 95 % of a contrast measure over the samples, for titles.
fn pm(gs: &[Grown], name: &str) -> String {
    let v: Vec<f64> = gs.iter().map(|g| value(g, name)).collect();
    let (m, h) = mean_ci95(&v);
    format!("{m:.2} ± {h:.2}")
}

fn summary(name: &str, gs: &[Grown]) -> String {
    format!(
        "{name} {:.0} µm, {} seeds (95 %): C {}, grains out {} radii",
        2e6 * gs[0].r_mean,
        gs.len(),
        pm(gs, "compactness"),
        pm(gs, "grain_outward_radii"),
    )
}

/// p2-f16: sand and silt after growth (a, b; one scale bar), pore details
/// (c, d) — seed 1 drawn, every seed measured.
pub fn sand_and_silt(ctx: &FigureContext, id: &str) -> Result<()> {
    let sands = samples(ctx, 1.0)?;
    let silts = samples(ctx, 0.1)?;
    let (sand, silt) = (&sands[0], &silts[0]);
    // One absolute scale bar: a tenth of the sand sample's width.
    let bar = 0.1 * (box_of(&sand.after).1 - box_of(&sand.after).0);
    draw(
        ctx,
        &format!("{id}a"),
        format!("(a) {}; bar {:.0} µm", summary("sand", &sands), bar * 1e6),
        sand,
        box_of(&sand.after),
        None,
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
        format!("(b) {}; same bar", summary("silt", &silts)),
        silt,
        (cx - hw, cx + hw, cy - hh, cy + hh),
        None,
        bar,
    )?;
    draw(
        ctx,
        &format!("{id}c"),
        format!(
            "(c) sand pore, seed {}: C {:.2}; bar {:.0} µm",
            SEEDS[0],
            sand.shape.compactness,
            1e6 * sand.r_mean
        ),
        sand,
        detail_of(sand, 2.5 * sand.r_mean),
        None,
        sand.r_mean,
    )?;
    draw(
        ctx,
        &format!("{id}d"),
        format!(
            "(d) silt pore, seed {}: C {:.2}; bar {:.1} µm",
            SEEDS[0],
            silt.shape.compactness,
            1e6 * silt.r_mean
        ),
        silt,
        detail_of(silt, 2.5 * silt.r_mean),
        None,
        silt.r_mean,
    )?;
    write_table(
        &ctx.out,
        id,
        &HEADER,
        &rows(&[(1.0, &sands), (0.1, &silts)]),
    )
}

/// p1-f4 (coarse) and p1-f5 (5× finer): same packing scaled, same relative
/// hydrate area, the hydrate's own force in cells, bars of one absolute
/// length. p1-f5's CSV carries the paired contrast with p1-f4's samples.
fn coarse_or_fine(ctx: &FigureContext, id: &str, factor: f64) -> Result<()> {
    let coarse = samples(ctx, 1.0)?;
    let fine = if factor == 1.0 {
        None
    } else {
        Some(samples(ctx, factor)?)
    };
    let shown = fine.as_deref().unwrap_or(&coarse);
    let g = &shown[0];
    let bar = 0.5 * coarse[0].r_mean;
    let name = if factor == 1.0 { "coarse" } else { "5× finer" };
    draw(
        ctx,
        id,
        format!("{}; bar {:.1} µm", summary(name, shown), bar * 1e6),
        g,
        detail_of(g, 3.0 * g.r_mean),
        Some(24),
        bar,
    )?;
    let sets: Vec<(f64, &[Grown])> = match &fine {
        None => vec![(1.0, &coarse)],
        Some(f) => vec![(1.0, &coarse), (factor, f)],
    };
    write_table(&ctx.out, id, &HEADER, &rows(&sets))
}

pub fn coarse(ctx: &FigureContext, id: &str) -> Result<()> {
    coarse_or_fine(ctx, id, 1.0)
}

pub fn fine(ctx: &FigureContext, id: &str) -> Result<()> {
    coarse_or_fine(ctx, id, 0.2)
}
