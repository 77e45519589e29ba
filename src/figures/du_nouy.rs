//! p2-f11 … p2-f15: the du Noüy ring experiment (pipeline `du_nouy.toml`).

use super::plot::{line_figure, render, write_csv, Panel, Series, FAMILY};
use super::scene_plot::{disks_of, scene_figure, ScenePlot};
use super::shells::HYDRATE;
use super::FigureContext;
use crate::analysis::statistics::{autocorrelation, exp_fit_half_life, mean_sd, moving_average};
use crate::experiments::du_nouy::{ProbeLayers, TOPIC};
use crate::pipeline::Scale;
use crate::telemetry::read_records;
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

const PIPELINE: &str = "du_nouy.toml";

struct Run {
    records: Vec<ProbeLayers>,
    bottom_layers: usize,
    gamma: f64,
    scene: crate::model::Scene,
}

fn load(ctx: &FigureContext) -> Result<Run> {
    load_with(ctx, &[])
}

/// The du Noüy run at the context's scale with extra `--set`s.
fn load_with(ctx: &FigureContext, sets: &[String]) -> Result<Run> {
    let id = FigureContext::stage_id(&ctx.pipeline_with(PIPELINE, sets)?, "du_nouy")?;
    let c = ctx.cache().load(&id)?;
    let params: serde_json::Value = serde_json::from_str(&c.provenance.params_json)?;
    Ok(Run {
        records: read_records(&ctx.cache().telemetry(&id)?, TOPIC)?,
        bottom_layers: params["DuNouy"]["bottom_layers"].as_u64().unwrap_or(0) as usize,
        gamma: params["DuNouy"]["gamma"].as_f64().unwrap_or(f64::NAN),
        scene: c.scene,
    })
}

/// (step, γ from attractive force, γ from total force) over the hold phase.
fn series(run: &Run) -> Vec<(f64, f64, f64)> {
    run.records
        .iter()
        .filter(|r| r.phase == "hold")
        .map(|r| {
            let (a, t) = r.surface_energy(run.bottom_layers);
            (r.step as f64, a, t)
        })
        .collect()
}

pub fn setup(ctx: &FigureContext, id: &str) -> Result<()> {
    let run = load(ctx)?;
    let s = &run.scene;
    let p = &s.particles;
    let disks = disks_of(p, |i| {
        if p.fixed[i] {
            HYDRATE
        } else {
            RGBColor(150, 170, 205)
        }
    });
    let plot = ScenePlot {
        rods: Vec::new(),
        scale_bar: None,
        title: format!(
            "du Noüy set-up: {} free agitated disks, rigid probe (final state)",
            p.fixed.iter().filter(|f| !**f).count()
        ),
        bounds: (0.0, s.walls.width(), 0.0, s.walls.height()),
        disks,
        dashed: vec![],
        segments: vec![],
        key: Vec::new(),
    };
    scene_figure(&ctx.out, id, 900, &plot)?;
    let rows: Vec<Vec<f64>> = (0..p.len())
        .map(|i| vec![p.pos[i].x, p.pos[i].y, p.radius[i], p.fixed[i] as u8 as f64])
        .collect();
    write_csv(&ctx.out, id, &["x_m", "y_m", "r_m", "probe"], &rows)
}

fn draw_shades<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, run: &Run) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let recs: Vec<&ProbeLayers> = run
        .records
        .iter()
        .filter(|r| r.phase != "equilibrate")
        .collect();
    let layers = recs.first().map_or(1, |r| r.attractive.len());
    let (s0, s1) = (
        recs.first().map_or(0, |r| r.step),
        recs.last().map_or(1, |r| r.step),
    );
    // Downward force positive; shade scale at the 98th percentile.
    let mut mags: Vec<f64> = recs
        .iter()
        .flat_map(|r| r.attractive.iter().map(|f| (-f).max(0.0)))
        .collect();
    mags.sort_by(f64::total_cmp);
    let top = mags
        .get(mags.len() * 98 / 100)
        .copied()
        .unwrap_or(1.0)
        .max(1e-300);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Attractive force per probe layer (darker = stronger downward pull)",
            (FAMILY, 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(s0 as f64..s1 as f64 + 1.0, 0.0..layers as f64)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("step")
        .y_desc("probe layer (bottom = 0)")
        .label_style((FAMILY, 13))
        .axis_desc_style((FAMILY, 15))
        .draw()
        .map_err(err)?;
    // One column of cells per bucket of steps (at most 600 columns).
    let bucket = (recs.len() / 600).max(1);
    chart
        .draw_series(recs.chunks(bucket).flat_map(|ch| {
            let x0 = ch[0].step as f64;
            let x1 = ch[ch.len() - 1].step as f64 + 1.0;
            (0..layers).map(move |l| {
                let f = ch.iter().map(|r| -r.attractive[l]).sum::<f64>() / ch.len() as f64;
                let shade = (255.0 * (1.0 - (f / top).clamp(0.0, 1.0))) as u8;
                Rectangle::new(
                    [(x0, l as f64), (x1, l as f64 + 1.0)],
                    RGBColor(shade, shade, shade).filled(),
                )
            })
        }))
        .map_err(err)?;
    // The evaluation window: hold phase, layers above the bottom end.
    if let (Some(h0), Some(h1)) = (
        recs.iter()
            .find(|r| r.phase == "hold")
            .map(|r| r.step as f64),
        recs.last().map(|r| r.step as f64),
    ) {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(h0, run.bottom_layers as f64), (h1, layers as f64)],
                RGBColor(200, 30, 30).stroke_width(2),
            )))
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}

pub fn layer_shades(ctx: &FigureContext, id: &str) -> Result<()> {
    let run = load(ctx)?;
    render(
        &ctx.out,
        id,
        (900, 600),
        |r| draw_shades(r, &run),
        |r| draw_shades(r, &run),
    )?;
    let rows: Vec<Vec<f64>> = run
        .records
        .iter()
        .filter(|r| r.phase != "equilibrate")
        .map(|r| {
            let mut v = vec![r.step as f64];
            v.extend(r.attractive.iter());
            v
        })
        .collect();
    let layers = rows.first().map_or(0, |r| r.len() - 1);
    let mut header: Vec<String> = vec!["step".into()];
    header.extend((0..layers).map(|l| format!("layer{l}_Fy_attr_N_per_m")));
    let h: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
    write_csv(&ctx.out, id, &h, &rows)
}

fn gamma_panel(title: String, pts_a: Vec<(f64, f64)>, pts_t: Vec<(f64, f64)>, gamma: f64) -> Panel {
    let x = (
        pts_a.first().map_or(0.0, |p| p.0),
        pts_a.last().map_or(1.0, |p| p.0),
    );
    let mut p = Panel {
        title,
        x_label: "step".into(),
        y_label: "surface energy γ = F/2 (J/m²)".into(),
        x_range: x,
        series: vec![
            Series::line("from total force", pts_t, RGBColor(150, 150, 150)),
            Series::line("from attractive force", pts_a, HYDRATE),
            Series::line(
                format!("input γ = {gamma}"),
                vec![(x.0, gamma), (x.1, gamma)],
                RGBColor(200, 30, 30),
            ),
        ],
        ..Default::default()
    };
    p.fit_y(0.05);
    p
}

pub fn surface_energy(ctx: &FigureContext, id: &str) -> Result<()> {
    let run = load(ctx)?;
    let s = series(&run);
    let a: Vec<(f64, f64)> = s.iter().map(|q| (q.0, q.1)).collect();
    let t: Vec<(f64, f64)> = s.iter().map(|q| (q.0, q.2)).collect();
    line_figure(
        &ctx.out,
        id,
        &[gamma_panel(
            "Surface energy from the probe forces".into(),
            a,
            t,
            run.gamma,
        )],
    )?;
    let rows: Vec<Vec<f64>> = s.iter().map(|q| vec![q.0, q.1, q.2]).collect();
    write_csv(
        &ctx.out,
        id,
        &["step", "gamma_attractive", "gamma_total"],
        &rows,
    )
}

pub fn moving_averages(ctx: &FigureContext, id: &str) -> Result<()> {
    let run = load(ctx)?;
    let s = series(&run);
    let w = 500.min(s.len().max(1));
    let steps: Vec<f64> = s.iter().map(|q| q.0).collect();
    let ma = moving_average(&s.iter().map(|q| q.1).collect::<Vec<_>>(), w);
    let mt = moving_average(&s.iter().map(|q| q.2).collect::<Vec<_>>(), w);
    let a: Vec<(f64, f64)> = steps
        .iter()
        .skip(w - 1)
        .cloned()
        .zip(ma.iter().cloned())
        .collect();
    let t: Vec<(f64, f64)> = steps
        .iter()
        .skip(w - 1)
        .cloned()
        .zip(mt.iter().cloned())
        .collect();
    line_figure(
        &ctx.out,
        id,
        &[gamma_panel(
            format!("Moving average of {w} values"),
            a.clone(),
            t.clone(),
            run.gamma,
        )],
    )?;
    let rows: Vec<Vec<f64>> = a.iter().zip(&t).map(|(p, q)| vec![p.0, p.1, q.1]).collect();
    write_csv(
        &ctx.out,
        id,
        &["step", "gamma_attractive_ma", "gamma_total_ma"],
        &rows,
    )
}

/// Seeds of the ensemble panel of p2-f15: 17–32 at full scale (part of the
/// check set of the calibrated correction, see pipeline/du_nouy.toml),
/// two at smoke scale (the tests regenerate the smoke figures).
fn ensemble_seeds(ctx: &FigureContext) -> Vec<u64> {
    match ctx.scale {
        Scale::Full => (17..=32).collect(),
        Scale::Smoke => (17..=18).collect(),
    }
}

/// Mean γ (attractive force, whole hold phase) of the pipeline run with
/// `seed`, at the context's scale.
fn seed_mean(ctx: &FigureContext, seed: u64) -> Result<f64> {
    let run = load_with(ctx, &[format!("du_nouy.seed={seed}")])?;
    let g: Vec<f64> = series(&run).iter().map(|q| q.1).collect();
    Ok(mean_sd(&g).0)
}

/// Panel (a) of the du Noüy statistics: the histogram of one run's γ
/// samples with the normal density of the same mean and sd (returned for
/// the CSV).
fn histogram_panel(g: &[f64], mean: f64, sd: f64, gamma: f64) -> (Panel, Vec<(f64, f64)>) {
    // (a) histogram with the normal density of the same mean and sd.
    let bins = 40;
    let (lo, hi) = (mean - 4.0 * sd, mean + 4.0 * sd);
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0.0; bins];
    for v in g {
        let b = ((v - lo) / width).floor();
        if b >= 0.0 && (b as usize) < bins {
            counts[b as usize] += 1.0;
        }
    }
    let n = g.len() as f64;
    let density: Vec<(f64, f64)> = counts
        .iter()
        .enumerate()
        .map(|(k, c)| (lo + (k as f64 + 0.5) * width, c / (n * width)))
        .collect();
    let normal: Vec<(f64, f64)> = (0..=200)
        .map(|k| {
            let x = lo + (hi - lo) * k as f64 / 200.0;
            (
                x,
                (-(x - mean).powi(2) / (2.0 * sd * sd)).exp()
                    / (sd * (2.0 * std::f64::consts::PI).sqrt()),
            )
        })
        .collect();
    let mut a = Panel {
        title: format!(
            "(a) one run: mean = {mean:.5} J/m², sd = {sd:.5} (input {})",
            gamma
        ),
        x_label: "surface energy from attractive force (J/m²)".into(),
        y_label: "probability density".into(),
        x_range: (lo, hi),
        series: vec![
            Series::markers("histogram", density.clone(), HYDRATE),
            Series::line("normal fit", normal, RGBColor(120, 120, 120)),
        ],
        marks: vec![(gamma, "input γ".into())],
        ..Default::default()
    };
    a.fit_y(0.05);
    (a, density)
}

pub fn statistics(ctx: &FigureContext, id: &str) -> Result<()> {
    let run = load(ctx)?;
    let g: Vec<f64> = series(&run).iter().map(|q| q.1).collect();
    let (mean, sd) = mean_sd(&g);
    let (a, density) = histogram_panel(&g, mean, sd, run.gamma);
    // (b) autocorrelation with exponential fit.
    let lags = 60.min(g.len() / 4).max(2);
    let ac = autocorrelation(&g, lags);
    let (tau, half) = exp_fit_half_life(&ac);
    let ac_pts: Vec<(f64, f64)> = ac.iter().enumerate().map(|(k, v)| (k as f64, *v)).collect();
    let fit: Vec<(f64, f64)> = (0..lags)
        .map(|k| (k as f64, (-(k as f64) / tau).exp()))
        .collect();
    let dt = run.scene.time / run.scene.step.max(1) as f64;
    let mut b = Panel {
        title: format!(
            "(b) autocorrelation: T½ = {half:.1} steps = {:.3e} s",
            half * dt
        ),
        x_label: "lag (steps)".into(),
        y_label: "autocorrelation".into(),
        x_range: (0.0, lags as f64),
        series: vec![
            Series::markers("autocorrelation", ac_pts.clone(), HYDRATE),
            Series::line("exponential fit", fit, RGBColor(120, 120, 120)),
        ],
        marks: vec![(half, "T½".into())],
        ..Default::default()
    };
    b.fit_y(0.05);
    // (c) the ensemble: one run scatters by ≈ 10 % (how far the wetting
    // film climbs), so the mean the thesis compares is an ensemble's.
    let seeds = ensemble_seeds(ctx);
    // Independent runs: `jobs` at a time, then read from the cache.
    let members: Vec<Vec<String>> = seeds
        .iter()
        .map(|s| vec![format!("du_nouy.seed={s}")])
        .collect();
    ctx.pipelines_with(PIPELINE, &members)?;
    let means: Vec<(f64, f64)> = seeds
        .iter()
        .map(|&s| Ok((s as f64, seed_mean(ctx, s)?)))
        .collect::<Result<_>>()?;
    let vals: Vec<f64> = means.iter().map(|m| m.1).collect();
    let (e_mean, e_sd) = mean_sd(&vals);
    let se = e_sd / (vals.len() as f64).sqrt();
    let (s0, s1) = (seeds[0] as f64, seeds[seeds.len() - 1] as f64);
    let mut c = Panel {
        title: format!(
            "(c) {} seeds: mean = {e_mean:.5} ± {se:.5} J/m² (s.e.), {:+.1} % vs input; sd {e_sd:.5}",
            vals.len(),
            100.0 * (e_mean - run.gamma) / run.gamma
        ),
        x_label: "seed".into(),
        y_label: "mean surface energy of the run (J/m²)".into(),
        x_range: (s0 - 1.0, s1 + 1.0),
        series: vec![
            Series::markers("one run", means.clone(), HYDRATE),
            Series::line(
                "ensemble mean",
                vec![(s0, e_mean), (s1, e_mean)],
                RGBColor(120, 120, 120),
            ),
            Series::line(
                "input γ",
                vec![(s0, run.gamma), (s1, run.gamma)],
                RGBColor(190, 50, 40),
            ),
        ],
        ..Default::default()
    };
    c.fit_y(0.1);
    // Headroom for the legend above the scattered runs.
    c.y_range.1 += 0.45 * (c.y_range.1 - c.y_range.0);
    line_figure(&ctx.out, id, &[a, b, c])?;
    let mut rows: Vec<Vec<f64>> = density.iter().map(|&(x, d)| vec![0.0, x, d]).collect();
    rows.extend(ac_pts.iter().map(|&(k, v)| vec![1.0, k, v]));
    rows.push(vec![2.0, mean, sd]);
    rows.push(vec![3.0, tau, half]);
    rows.extend(means.iter().map(|&(s, m)| vec![4.0, s, m]));
    rows.push(vec![5.0, e_mean, se]);
    write_csv(
        &ctx.out,
        id,
        &[
            "part (0 hist; 1 acf; 2 mean_sd; 3 tau_half; 4 seed_mean; 5 ensemble_mean_se)",
            "x",
            "y",
        ],
        &rows,
    )
}
