//! p2-f8, p2-f9, p2-f10: the random-ensemble experiment (pipeline
//! `random_ensemble.toml`).

use super::plot::{line_figure, write_csv, Panel, Series};
use super::scene_plot::{disks_of, scene_figure, ScenePlot};
use super::shells::{force_directions, mie_forces, write_force_csv, HYDRATE};
use super::FigureContext;
use crate::experiments::random_ensemble::{ProbeTrace, RandomEnsembleResult, TOPIC, TRACE_TOPIC};
use crate::telemetry::read_records;
use anyhow::Result;
use plotters::style::RGBColor;
use std::collections::BTreeMap;

const PIPELINE: &str = "random_ensemble.toml";

fn stage(ctx: &FigureContext) -> Result<String> {
    FigureContext::stage_id(&ctx.pipeline(PIPELINE)?, "random_ensemble")
}

pub fn snapshot(ctx: &FigureContext, id: &str) -> Result<()> {
    let c = ctx.cache().load(&stage(ctx)?)?;
    let s = &c.scene;
    let p = &s.particles;
    let probe = p.len() - 1;
    let f = mie_forces(s);
    let (mut lo, mut hi) = (
        nalgebra::Vector2::repeat(f64::MAX),
        nalgebra::Vector2::repeat(f64::MIN),
    );
    for i in 0..p.len() {
        lo = lo.inf(&(p.pos[i].add_scalar(-p.radius[i])));
        hi = hi.sup(&(p.pos[i].add_scalar(p.radius[i])));
    }
    // The probe started at the centre of the square block, (c, c); it moved
    // along x only, so its y is c.
    let start = p.pos[probe].y;
    let disks = disks_of(p, |i| {
        if i == probe {
            HYDRATE
        } else {
            RGBColor(170, 170, 170)
        }
    });
    let pad = 0.05 * (hi.x - lo.x);
    let plot = ScenePlot {
        rods: Vec::new(),
        scale_bar: None,
        title: format!(
            "{} random disks (size ratio 1.3), probe moved out (dashed: start)",
            p.len() - 1
        ),
        bounds: (lo.x - pad, hi.x + pad, lo.y - pad, hi.y + pad),
        disks,
        dashed: vec![(start, start, p.radius[probe])],
        segments: force_directions(s, &f),
        key: Vec::new(),
    };
    scene_figure(&ctx.out, id, 900, &plot)?;
    write_force_csv(ctx, id, s, &f)
}

pub fn energy_vs_position(ctx: &FigureContext, id: &str) -> Result<()> {
    let cid = stage(ctx)?;
    let trace: Vec<ProbeTrace> = read_records(&ctx.cache().telemetry(&cid)?, TRACE_TOPIC)?;
    let c = ctx.cache().load(&cid)?;
    // Positions relative to the block's lower-left corner, in mm.
    let p = &c.scene.particles;
    let x0 = (0..p.len() - 1)
        .map(|i| p.pos[i].x - p.radius[i])
        .fold(f64::MAX, f64::min);
    let pts: Vec<(f64, f64)> = trace
        .iter()
        .map(|t| ((t.x - x0) * 1e3, t.energy * 1e6))
        .collect();
    let x_hi = pts.last().map_or(1.0, |q| q.0);
    let mut panel = Panel {
        title: format!(
            "Energy to move the probe out of {} random disks (cutoff 6σ)",
            p.len() - 1
        ),
        x_label: "probe position (mm from the block edge)".into(),
        y_label: "energy against attraction (µJ/m)".into(),
        x_range: (pts.first().map_or(0.0, |q| q.0), x_hi),
        series: vec![Series::line("Σ −F_att·Δx", pts.clone(), HYDRATE)],
        ..Default::default()
    };
    panel.fit_y(0.08);
    line_figure(&ctx.out, id, &[panel])?;
    let rows: Vec<Vec<f64>> = pts.iter().map(|&(x, e)| vec![x, e]).collect();
    write_csv(&ctx.out, id, &["position_mm", "energy_uJ_per_m"], &rows)
}

pub fn normalized_vs_size(ctx: &FigureContext, id: &str) -> Result<()> {
    let recs: Vec<RandomEnsembleResult> =
        read_records(&ctx.cache().telemetry(&stage(ctx)?)?, TOPIC)?;
    let palette = [
        RGBColor(0, 0, 0),
        RGBColor(30, 60, 170),
        RGBColor(200, 40, 40),
        RGBColor(40, 140, 60),
    ];
    // Mean over seeds per (cutoff, size), individual blocks as markers.
    let mut by_cutoff: BTreeMap<String, BTreeMap<u32, Vec<(f64, f64)>>> = BTreeMap::new();
    for r in recs.iter().filter(|r| r.study == "size") {
        let key = r
            .cutoff
            .map_or("no cutoff".to_string(), |c| format!("cutoff {c}σ"));
        by_cutoff
            .entry(key)
            .or_default()
            .entry(r.requested_disks)
            .or_default()
            .push((r.disks as f64, r.normalized));
    }
    let mut series = Vec::new();
    let mut rows = Vec::new();
    for (k, (name, sizes)) in by_cutoff.iter().enumerate() {
        let mean: Vec<(f64, f64)> = sizes
            .values()
            .map(|v| {
                let n = v.len() as f64;
                (
                    v.iter().map(|q| q.0).sum::<f64>() / n,
                    v.iter().map(|q| q.1).sum::<f64>() / n,
                )
            })
            .collect();
        for (req, v) in sizes {
            for q in v {
                rows.push(vec![k as f64, *req as f64, q.0, q.1]);
            }
        }
        series.push(Series::line(
            format!("{name} (mean of blocks)"),
            mean,
            palette[k % 4],
        ));
        series.push(Series::markers(
            "",
            sizes.values().flatten().cloned().collect(),
            palette[k % 4],
        ));
    }
    let n_max = recs.iter().map(|r| r.disks).max().unwrap_or(10) as f64;
    let mut a = Panel {
        title:
            "(a) normalised extraction energy vs ensemble size (thesis: ≈ 1.2, flat from 10–20 disks)"
                .into(),
        x_label: "disks in the ensemble (log scale)".into(),
        y_label: "E / (6 γ d_probe)".into(),
        x_range: (3.0, n_max * 1.5),
        series,
        log_x: true,
        ..Default::default()
    };
    a.fit_y(0.1);
    let probe: Vec<(f64, f64)> = recs
        .iter()
        .filter(|r| r.study == "probe")
        .map(|r| (r.probe_scale, r.normalized))
        .collect();
    let mut b = Panel {
        title: "(b) normalised extraction energy vs probe size (cutoff 6σ)".into(),
        x_label: "probe radius / mean radius".into(),
        y_label: "E / (6 γ d_probe)".into(),
        x_range: (0.7, 1.3),
        series: vec![Series::markers(
            "blocks",
            probe.clone(),
            RGBColor(30, 60, 170),
        )],
        ..Default::default()
    };
    b.fit_y(0.1);
    line_figure(&ctx.out, id, &[a, b])?;
    for r in recs.iter().filter(|r| r.study == "probe") {
        rows.push(vec![
            -r.probe_scale,
            r.requested_disks as f64,
            r.disks as f64,
            r.normalized,
        ]);
    }
    write_csv(
        &ctx.out,
        id,
        &[
            "series_or_minus_probe_scale",
            "requested_disks",
            "disks",
            "normalized_energy",
        ],
        &rows,
    )
}
