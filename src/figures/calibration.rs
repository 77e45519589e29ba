//! p3-f4: micro-to-macro calibration with the direct shear box (pipeline
//! `plates.toml` swept over inter-particle friction and normal stress; the
//! sweep members share the cache, so each friction prepares its sample once).
//! (a) a sheared sample with contact forces (black compression, red bond
//! tension), (b) stress ratio vs displacement, (c) peak shear stress vs
//! normal stress with the Mohr–Coulomb fit per friction, (d) the fitted
//! friction angle and (e) the cohesion vs inter-particle friction.

use super::plot::{line_figure, write_csv, Panel, Series};
use super::scene_plot::{body_colour, disks_of, force_segments, scene_figure, ScenePlot};
use super::FigureContext;
use crate::analysis::mohr_coulomb::MohrCoulomb;
use crate::model::walls::{BOTTOM, LEFT, RIGHT, TOP};
use crate::stages::shear::{ShearRecord, TOPIC};
use crate::telemetry::{read_events, read_records};
use anyhow::{Context, Result};
use plotters::style::RGBColor;

const PIPELINE: &str = "plates.toml";
const FRICTIONS: [f64; 3] = [0.3, 0.5, 0.7];
const STRESSES: [f64; 3] = [100e3, 200e3, 300e3];
const PALETTE: [RGBColor; 3] = [
    RGBColor(200, 40, 40),
    RGBColor(40, 140, 60),
    RGBColor(30, 60, 170),
];

struct Test {
    friction: f64,
    stress: f64,
    id: String,
    records: Vec<ShearRecord>,
    peak: f64,
    residual: f64,
}

fn run_test(ctx: &FigureContext, friction: f64, stress: f64) -> Result<Test> {
    let results = ctx.pipeline_with(PIPELINE, &sets_of(friction, stress))?;
    let id = FigureContext::stage_id(&results, "shear")?;
    let tel = ctx.cache().telemetry(&id)?;
    let result = read_events(&tel)?
        .into_iter()
        .find(|e| e["event"] == "shear_result")
        .context("shear stage wrote no result")?;
    Ok(Test {
        friction,
        stress,
        records: read_records(&tel, TOPIC)?,
        peak: result["detail"]["peak_shear_stress"]
            .as_f64()
            .unwrap_or(f64::NAN),
        residual: result["detail"]["residual_shear_stress"]
            .as_f64()
            .unwrap_or(f64::NAN),
        id,
    })
}

fn sets_of(friction: f64, stress: f64) -> Vec<String> {
    vec![
        format!("prepare.material.friction={friction}"),
        format!("shear.normal_stress={stress}"),
    ]
}

/// Panel (c) of p3-f4: peak shear stress against normal stress per
/// inter-particle friction, with each Mohr–Coulomb fit (also returned).
fn envelope_panel(tests: &[Test]) -> Result<(Panel, Vec<(f64, MohrCoulomb)>)> {
    // (c) peak shear stress vs normal stress with the envelopes.
    let mut c_series = Vec::new();
    let mut fits = Vec::new();
    for (k, &f) in FRICTIONS.iter().enumerate() {
        let pts: Vec<(f64, f64)> = tests
            .iter()
            .filter(|t| t.friction == f)
            .map(|t| (t.stress, t.peak))
            .collect();
        let fit = MohrCoulomb::fit(&pts).context("two normal stresses at least")?;
        let line = vec![
            (0.0, fit.shear_strength(0.0) / 1e3),
            (350.0, fit.shear_strength(350e3) / 1e3),
        ];
        c_series.push(Series::markers(
            format!("μ = {f}"),
            pts.iter().map(|p| (p.0 / 1e3, p.1 / 1e3)).collect(),
            PALETTE[k],
        ));
        c_series.push(Series::line(
            format!(
                "φ = {:.1}°, c = {:.0} kPa",
                fit.friction_angle_deg,
                fit.cohesion / 1e3
            ),
            line,
            PALETTE[k],
        ));
        fits.push((f, fit));
    }
    let mut c_panel = Panel {
        title: "(c) peak shear stress vs normal stress, Mohr–Coulomb fits".into(),
        x_label: "normal stress σn (kPa)".into(),
        y_label: "peak shear stress (kPa)".into(),
        x_range: (0.0, 350.0),
        series: c_series,
        ..Default::default()
    };
    c_panel.fit_y(0.05);
    Ok((c_panel, fits))
}

pub fn shear_calibration(ctx: &FigureContext, id: &str) -> Result<()> {
    // The nine runs are independent: run them `jobs` at a time first (the
    // loop below then reads them from the cache).
    let members: Vec<Vec<String>> = FRICTIONS
        .iter()
        .flat_map(|&f| STRESSES.iter().map(move |&s| sets_of(f, s)))
        .collect();
    ctx.pipelines_with(PIPELINE, &members)?;
    let mut tests = Vec::new();
    for &f in &FRICTIONS {
        for &s in &STRESSES {
            tests.push(run_test(ctx, f, s)?);
        }
    }
    // (a) the friction-0.5, 100 kPa sample after shearing.
    let shown = tests
        .iter()
        .find(|t| t.friction == 0.5 && t.stress == 100e3)
        .context("sweep member")?;
    let c = ctx.cache().load(&shown.id)?;
    let s = &c.scene;
    let p = &s.particles;
    let segments = force_segments(s, 0.8);
    let w = &s.walls.walls;
    let plot = ScenePlot {
        title: format!(
            "(a) sheared plate sample, μ = 0.5, σn = 100 kPa: {} bonds intact",
            s.bonds.len()
        ),
        bounds: (
            w[LEFT].position,
            w.iter()
                .map(|x| x.position)
                .fold(w[RIGHT].position, f64::max),
            w[BOTTOM].position,
            w[TOP].position,
        ),
        disks: disks_of(p, |i| body_colour(p.clump[i], 0.5)),
        dashed: vec![],
        segments,
        key: Vec::new(),
    };
    scene_figure(&ctx.out, &format!("{id}a"), 900, &plot)?;

    // (b) stress ratio vs displacement (friction 0.5).
    let length = s.walls.width();
    let b_series = tests
        .iter()
        .filter(|t| t.friction == 0.5)
        .enumerate()
        .map(|(k, t)| {
            let pts = t
                .records
                .iter()
                .map(|r| (r.displacement / length * 100.0, r.shear_stress / 1e3))
                .collect();
            Series::line(
                format!("σn = {:.0} kPa", t.stress / 1e3),
                pts,
                PALETTE[k % 3],
            )
        })
        .collect();
    let mut b = Panel {
        title: "(b) shear stress vs displacement, μ = 0.5".into(),
        x_label: "displacement / box length (%)".into(),
        y_label: "shear stress τ (kPa)".into(),
        x_range: (0.0, 10.0),
        series: b_series,
        ..Default::default()
    };
    b.fit_y(0.05);
    let (c_panel, fits) = envelope_panel(&tests)?;
    // (d) micro → macro.
    let angle: Vec<(f64, f64)> = fits
        .iter()
        .map(|(f, m)| (*f, m.friction_angle_deg))
        .collect();
    let cohesion: Vec<(f64, f64)> = fits.iter().map(|(f, m)| (*f, m.cohesion / 1e3)).collect();
    // One quantity per axis: the angle and the cohesion in two panels.
    let mut d = Panel {
        title: "(d) micro to macro: friction angle vs inter-particle friction".into(),
        x_label: "inter-particle friction μ".into(),
        y_label: "friction angle φ (°)".into(),
        x_range: (0.2, 0.8),
        series: vec![
            Series::line("friction angle φ", angle.clone(), PALETTE[2]),
            Series::markers("", angle, PALETTE[2]),
        ],
        ..Default::default()
    };
    d.fit_y(0.1);
    let mut e = Panel {
        title: "(e) micro to macro: cohesion vs inter-particle friction".into(),
        x_label: "inter-particle friction μ".into(),
        y_label: "cohesion c (kPa)".into(),
        x_range: (0.2, 0.8),
        series: vec![
            Series::line("cohesion c", cohesion.clone(), PALETTE[0]),
            Series::markers("", cohesion, PALETTE[0]),
        ],
        ..Default::default()
    };
    e.fit_y(0.1);
    line_figure(&ctx.out, &format!("{id}bcde"), &[b, c_panel, d, e])?;
    let rows: Vec<Vec<f64>> = tests
        .iter()
        .map(|t| {
            let fit = fits.iter().find(|x| x.0 == t.friction).map(|x| x.1);
            vec![
                t.friction,
                t.stress,
                t.peak,
                t.residual,
                fit.map_or(f64::NAN, |m| m.friction_angle_deg),
                fit.map_or(f64::NAN, |m| m.cohesion),
            ]
        })
        .collect();
    write_csv(
        &ctx.out,
        id,
        &[
            "friction",
            "normal_stress_Pa",
            "peak_shear_Pa",
            "residual_shear_Pa",
            "friction_angle_deg",
            "cohesion_Pa",
        ],
        &rows,
    )
}
