//! Figures of the compress stage (pipeline `oedometer.toml`): the
//! compression curve from telemetry and the compressed sample.

use super::plot::{line_figure, write_csv, Panel, Series};
use super::scene_plot::{disks_of, scene_figure, ScenePlot, Segment};
use super::FigureContext;
use crate::analysis::Summary;
use crate::model::walls::{BOTTOM, LEFT, RIGHT, TOP};
use crate::telemetry::{read_events, read_scalars};
use anyhow::Result;
use plotters::style::{RGBColor, BLACK};

/// Sediment colour (light, per the thesis captions).
pub const SEDIMENT: RGBColor = RGBColor(205, 200, 190);

const PIPELINE: &str = "oedometer.toml";

pub fn void_ratio_vs_stress(ctx: &FigureContext, id: &str) -> Result<()> {
    let results = ctx.pipeline(PIPELINE)?;
    let cid = FigureContext::stage_id(&results, "compress")?;
    let tel = ctx.cache().telemetry(&cid)?;
    let scalars = read_scalars(&tel)?;
    let levels: Vec<(f64, f64)> = read_events(&tel)?
        .iter()
        .filter(|e| e["event"] == "converged")
        .filter_map(|e| {
            Some((
                e["detail"]["stress_y"].as_f64()? / 1e3,
                e["detail"]["void_ratio"].as_f64()?,
            ))
        })
        .collect();
    let n = ctx.cache().load(&cid)?.scene.particles.len();
    // The path from the first recorded stress on, on a log stress axis.
    let x_lo = levels.first().map_or(1.0, |l| l.0) / 2.0;
    let path: Vec<(f64, f64)> = scalars
        .iter()
        .map(|s| (s.stress_top / 1e3, s.void_ratio))
        .filter(|p| p.0 >= x_lo)
        .collect();
    let x_hi = path.iter().chain(&levels).map(|p| p.0).fold(0.0, f64::max) * 1.3;
    let mut p = Panel {
        title: format!(
            "Oedometric servo compression, {} load levels ({n} disks)",
            levels.len()
        ),
        x_label: "vertical stress on the top wall σv (kPa, log scale)".into(),
        y_label: "void ratio e".into(),
        x_range: (x_lo, x_hi),
        y_range: (0.0, 0.0),
        series: vec![
            Series::line("stress path (every step)", path, RGBColor(150, 150, 150)),
            Series::markers("converged level", levels.clone(), RGBColor(0, 0, 0)),
        ],
        marks: vec![],
        log_x: true,
        ..Default::default()
    };
    p.fit_y(0.08);
    line_figure(&ctx.out, id, &[p])?;
    let rows: Vec<Vec<f64>> = levels.iter().map(|l| vec![l.0 * 1e3, l.1]).collect();
    write_csv(&ctx.out, id, &["stress_y_Pa", "void_ratio"], &rows)
}

pub fn sample(ctx: &FigureContext, id: &str) -> Result<()> {
    let results = ctx.pipeline(PIPELINE)?;
    let cid = FigureContext::stage_id(&results, "compress")?;
    let c = ctx.cache().load(&cid)?;
    let s = &c.scene;
    let p = &s.particles;
    let sum = Summary::of(s);
    let fmax = s
        .contacts
        .pairs
        .iter()
        .map(|k| k.fn_)
        .fold(0.0, f64::max)
        .max(1e-300);
    let plot = ScenePlot {
        rods: Vec::new(),
        scale_bar: None,
        title: format!(
            "Compressed sample: {} disks, n = {:.3}, σyy = {:.1} kPa",
            sum.particles,
            sum.porosity,
            sum.wall_stress[2] / 1e3
        ),
        bounds: (
            s.walls.walls[LEFT].position,
            s.walls.walls[RIGHT].position,
            s.walls.walls[BOTTOM].position,
            s.walls.walls[TOP].position,
        ),
        disks: disks_of(p, |_| SEDIMENT),
        dashed: vec![],
        // The strongest chain is drawn at 80 % of a mean disk radius.
        segments: s
            .contacts
            .pairs
            .iter()
            .filter(|k| k.fn_ > 0.0)
            .map(|k| {
                let (a, b) = (p.pos[k.i as usize], p.pos[k.j as usize]);
                Segment {
                    a: (a.x, a.y),
                    b: (b.x, b.y),
                    color: BLACK,
                    width: 0.8 * k.fn_ / fmax,
                }
            })
            .collect(),
        key: Vec::new(),
    };
    scene_figure(&ctx.out, id, if p.len() > 2000 { 1400 } else { 800 }, &plot)?;
    let rows: Vec<Vec<f64>> = (0..p.len())
        .map(|i| vec![p.id[i] as f64, p.pos[i].x, p.pos[i].y, p.radius[i]])
        .collect();
    write_csv(&ctx.out, id, &["id", "x_m", "y_m", "r_m"], &rows)
}
