//! Figures of the compress stage (pipeline `oedometer.toml`): the
//! compression curve from telemetry and the compressed sample.

use super::plot::{line_figure, render, write_csv, Panel, Series, FAMILY};
use super::FigureContext;
use crate::analysis::Summary;
use crate::pipeline::Checkpoint;
use crate::telemetry::{read_events, read_scalars};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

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
    };
    p.fit_y(0.08);
    line_figure(&ctx.out, id, &[p])?;
    let rows: Vec<Vec<f64>> = levels.iter().map(|l| vec![l.0 * 1e3, l.1]).collect();
    write_csv(&ctx.out, id, &["stress_y_Pa", "void_ratio"], &rows)
}

fn draw_sample<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, c: &Checkpoint) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing: {e:?}");
    let s = &c.scene;
    let (w, h) = (s.walls.width(), s.walls.height());
    let (x0, y0) = (s.walls.walls[0].position, s.walls.walls[2].position);
    root.fill(&WHITE).map_err(err)?;
    let sum = Summary::of(s);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Compressed sample: {} disks, n = {:.3}, σyy = {:.1} kPa",
                sum.particles,
                sum.porosity,
                sum.wall_stress[2] / 1e3
            ),
            (FAMILY, 18),
        )
        .margin(10)
        .build_cartesian_2d(x0..x0 + w, y0..y0 + h)
        .map_err(err)?;
    let px_per_m = root.dim_in_pixel().0 as f64 / w;
    let p = &s.particles;
    chart
        .draw_series((0..p.len()).map(|i| {
            Circle::new(
                (p.pos[i].x, p.pos[i].y),
                (p.radius[i] * px_per_m * 0.97).max(1.0) as i32,
                RGBColor(205, 200, 190).filled(),
            )
        }))
        .map_err(err)?;
    let fmax = s
        .contacts
        .pairs
        .iter()
        .map(|k| k.fn_)
        .fold(0.0, f64::max)
        .max(1e-300);
    // The strongest chain is drawn at 80 % of a mean disk radius in pixels.
    let r_px = p.radius.iter().sum::<f64>() / p.len().max(1) as f64 * px_per_m;
    chart
        .draw_series(s.contacts.pairs.iter().filter(|k| k.fn_ > 0.0).map(|k| {
            let (a, b) = (p.pos[k.i as usize], p.pos[k.j as usize]);
            let width = (0.8 * r_px * k.fn_ / fmax).round().max(1.0) as u32;
            PathElement::new(vec![(a.x, a.y), (b.x, b.y)], BLACK.stroke_width(width))
        }))
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

pub fn sample(ctx: &FigureContext, id: &str) -> Result<()> {
    let results = ctx.pipeline(PIPELINE)?;
    let cid = FigureContext::stage_id(&results, "compress")?;
    let c = ctx.cache().load(&cid)?;
    let aspect = c.scene.walls.height() / c.scene.walls.width();
    let side = if c.scene.particles.len() > 2000 {
        1400
    } else {
        800
    };
    let size = (
        side,
        ((side as f64 * aspect) as u32 + 40).clamp(200, 2 * side),
    );
    render(
        &ctx.out,
        id,
        size,
        |r| draw_sample(r, &c),
        |r| draw_sample(r, &c),
    )?;
    let p = &c.scene.particles;
    let rows: Vec<Vec<f64>> = (0..p.len())
        .map(|i| vec![p.id[i] as f64, p.pos[i].x, p.pos[i].y, p.radius[i]])
        .collect();
    write_csv(&ctx.out, id, &["id", "x_m", "y_m", "r_m"], &rows)
}
