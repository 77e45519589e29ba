//! p2-f6 and p2-f7: the close-packed shells experiment (pipeline
//! `shells.toml`).

use super::plot::{line_figure, write_csv, Panel, Series};
use super::scene_plot::{scene_figure, Disk, ScenePlot, Segment};
use super::FigureContext;
use crate::engine::mie_7_6::pair_force;
use crate::experiments::lattice::half_plane_shells;
use crate::experiments::shells::{ShellsResult, TOPIC};
use crate::model::Scene;
use crate::telemetry::read_records;
use anyhow::Result;
use nalgebra::Vector2;
use plotters::style::RGBColor;

const PIPELINE: &str = "shells.toml";
/// Hydrate is drawn dark/blue (thesis captions).
pub const HYDRATE: RGBColor = RGBColor(40, 70, 150);

/// Net Mie force on every disk of a scene (every pair, no cutoff unless the
/// scene sets one) — for drawing force directions.
pub fn mie_forces(s: &Scene) -> Vec<Vector2<f64>> {
    let p = &s.particles;
    let st = &s.surface_tensions()[0];
    let g = st.effective_gamma();
    let mut f = vec![Vector2::zeros(); p.len()];
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = p.pos[j] - p.pos[i];
            let r = d.norm();
            let sigma = p.radius[i] + p.radius[j];
            if st.cutoff.is_some_and(|c| r >= c * sigma) {
                continue;
            }
            let fi = -pair_force(g, sigma, r).0 / r * d;
            f[i] += fi;
            f[j] -= fi;
        }
    }
    f
}

/// Segments from each disk centre along its force, 0.8 r long.
pub fn force_directions(s: &Scene, f: &[Vector2<f64>]) -> Vec<Segment> {
    let p = &s.particles;
    (0..p.len())
        .filter(|&i| f[i].norm() > 0.0)
        .map(|i| {
            let c = p.pos[i];
            let e = c + f[i] / f[i].norm() * 0.8 * p.radius[i];
            Segment {
                a: (c.x, c.y),
                b: (e.x, e.y),
                color: RGBColor(0, 0, 0),
                width: 0.07,
            }
        })
        .collect()
}

/// CSV of a drawn scene with the force on every disk.
pub fn write_force_csv(ctx: &FigureContext, id: &str, s: &Scene, f: &[Vector2<f64>]) -> Result<()> {
    let p = &s.particles;
    let rows: Vec<Vec<f64>> = (0..p.len())
        .map(|i| vec![p.pos[i].x, p.pos[i].y, p.radius[i], f[i].x, f[i].y])
        .collect();
    write_csv(
        &ctx.out,
        id,
        &["x_m", "y_m", "r_m", "fx_N_per_m", "fy_N_per_m"],
        &rows,
    )
}

pub fn geometry(ctx: &FigureContext, id: &str) -> Result<()> {
    let cid = FigureContext::stage_id(&ctx.pipeline(PIPELINE)?, "shells")?;
    let c = ctx.cache().load(&cid)?;
    let s = &c.scene;
    let p = &s.particles;
    let params: serde_json::Value = serde_json::from_str(&c.provenance.params_json)?;
    let figure_shells = params["Shells"]["figure_shells"].as_i64().unwrap_or(4) as i32;
    let shells = half_plane_shells(figure_shells);

    let n_shells = shells.iter().map(|x| x.2).max().unwrap_or(1);
    let d = 2.0 * p.radius[0];
    let mut disks = vec![Disk {
        x: p.pos[0].x,
        y: p.pos[0].y,
        r: p.radius[0],
        fill: HYDRATE,
    }];
    for (k, &(_, _, shell)) in shells.iter().enumerate() {
        // Inner shells darker.
        let t = (shell - 1) as f64 / n_shells.max(2) as f64;
        let v = (110.0 + 120.0 * t) as u8;
        disks.push(Disk {
            x: p.pos[k + 1].x,
            y: p.pos[k + 1].y,
            r: p.radius[k + 1],
            fill: RGBColor(v, v, v),
        });
    }
    let f = mie_forces(s);
    let half = (n_shells as f64 + 1.5) * d;
    let plot = ScenePlot {
        rods: Vec::new(),
        scale_bar: None,
        title: format!(
            "Probe pulled from a plane close-packed surface, {n_shells} shells (dashed: start)"
        ),
        bounds: (-half, half, -(n_shells as f64 * 0.87 + 1.0) * d, 2.5 * d),
        disks,
        dashed: vec![(0.0, 0.0, p.radius[0])],
        segments: force_directions(s, &f),
        key: Vec::new(),
    };
    scene_figure(&ctx.out, id, 900, &plot)?;
    write_force_csv(ctx, id, s, &f)
}

pub fn energy_vs_shells(ctx: &FigureContext, id: &str) -> Result<()> {
    let cid = FigureContext::stage_id(&ctx.pipeline(PIPELINE)?, "shells")?;
    let recs: Vec<ShellsResult> = read_records(&ctx.cache().telemetry(&cid)?, TOPIC)?;
    let mut steps: Vec<u64> = recs.iter().map(|r| r.steps).collect();
    steps.sort_unstable();
    steps.dedup();
    let mut analytic: Vec<(f64, f64)> = recs
        .iter()
        .map(|r| (r.shells as f64, r.energy_analytic))
        .collect();
    analytic.dedup();
    let palette = [
        RGBColor(200, 40, 40),
        RGBColor(230, 140, 20),
        RGBColor(40, 140, 60),
        RGBColor(30, 60, 170),
        RGBColor(120, 40, 150),
    ];
    let mut series: Vec<Series> = steps
        .iter()
        .enumerate()
        .map(|(k, &n)| {
            let pts = recs
                .iter()
                .filter(|r| r.steps == n)
                .map(|r| (r.shells as f64, r.energy_dem))
                .collect();
            Series::line(format!("DEM, {n} steps"), pts, palette[k % palette.len()])
        })
        .collect();
    series.push(Series::markers(
        "analytic (infinite separation)",
        analytic.clone(),
        RGBColor(0, 0, 0),
    ));
    let max_shells = analytic.len() as f64;
    let mut p = Panel {
        title: "Separation energy vs number of shells (γ = 1 J/m, d = 0.5 m)".into(),
        x_label: "number of shells".into(),
        y_label: "separation energy (J/m)".into(),
        x_range: (0.5, max_shells + 0.5),
        y_range: (0.0, 0.0),
        series,
        ..Default::default()
    };
    p.fit_y(0.08);
    line_figure(&ctx.out, id, &[p])?;
    let rows: Vec<Vec<f64>> = recs
        .iter()
        .map(|r| {
            vec![
                r.shells as f64,
                r.disks as f64,
                r.steps as f64,
                r.energy_dem,
                r.energy_analytic,
            ]
        })
        .collect();
    write_csv(
        &ctx.out,
        id,
        &[
            "shells",
            "disks",
            "steps",
            "energy_dem_J",
            "energy_analytic_J",
        ],
        &rows,
    )
}
