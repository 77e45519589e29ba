//! p3-f4: micro-to-macro calibration with the direct shear box (pipeline
//! `plates.toml` swept over inter-particle friction and normal stress; the
//! sweep members share the cache, so each friction prepares its sample once).
//! (a) a sheared sample with contact forces (black compression, red bond
//! tension), (b) stress ratio vs displacement, (c) peak shear stress vs
//! normal stress with the Mohr–Coulomb fit per friction, (d) the fitted
//! friction angle and (e) the cohesion vs inter-particle friction, and the
//! bond series of the calibration (p3 §4.1.1): (f) cohesion and (g)
//! friction angle vs bond strength at μ = 0.5, the target cohesion and the
//! bond strength that meets it (`p3-f4-calibration.csv`; the fabric study
//! `fabric_thesis.toml` bonds at that strength).

use super::plot::{line_figure, write_csv, Panel, Series};
use super::scene_plot::{
    body_colour, disks_of, force_segments, plate_rods, scene_figure, ScenePlot,
};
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
/// Bond strength (tensile = shear, N/m) of the friction series: the
/// pipeline's own value.
const BOND: f64 = 5.0;
/// The bond series at μ = 0.5 (N/m).
pub const BONDS: [f64; 6] = [0.1, 0.25, 0.5, 1.0, 2.0, 5.0];
/// Target drained cohesion of the host (Pa): a normally consolidated
/// clayey silt, as the hydrate host sediments are (README, "Fabric at the
/// thesis' protocol": the thesis names its sources, not their values).
pub const TARGET_COHESION: f64 = 10e3;
const PALETTE: [RGBColor; 3] = [
    RGBColor(200, 40, 40),
    RGBColor(40, 140, 60),
    RGBColor(30, 60, 170),
];

struct Test {
    friction: f64,
    bond: f64,
    stress: f64,
    id: String,
    records: Vec<ShearRecord>,
    peak: f64,
    residual: f64,
}

fn run_test(ctx: &FigureContext, friction: f64, bond: f64, stress: f64) -> Result<Test> {
    let results = ctx.pipeline_with(PIPELINE, &sets_of(friction, bond, stress))?;
    let id = FigureContext::stage_id(&results, "shear")?;
    let tel = ctx.cache().telemetry(&id)?;
    let result = read_events(&tel)?
        .into_iter()
        .find(|e| e["event"] == "shear_result")
        .context("shear stage wrote no result")?;
    Ok(Test {
        friction,
        bond,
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

fn sets_of(friction: f64, bond: f64, stress: f64) -> Vec<String> {
    vec![
        format!("prepare.material.friction={friction}"),
        format!("bond.tensile_strength={bond}"),
        format!("bond.shear_strength={bond}"),
        format!("shear.normal_stress={stress}"),
    ]
}

/// Every (friction, bond) pair of the calibration: the friction series at
/// the pipeline's bond, then the bond series at μ = 0.5.
fn settings() -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = FRICTIONS.iter().map(|&f| (f, BOND)).collect();
    v.extend(BONDS.iter().filter(|&&b| b != BOND).map(|&b| (0.5, b)));
    v
}

/// The Mohr–Coulomb fit of the tests at one (friction, bond).
fn fit_of(tests: &[Test], friction: f64, bond: f64) -> Result<MohrCoulomb> {
    let pts: Vec<(f64, f64)> = tests
        .iter()
        .filter(|t| t.friction == friction && t.bond == bond)
        .map(|t| (t.stress, t.peak))
        .collect();
    MohrCoulomb::fit(&pts).context("two normal stresses at least")
}

/// The bond strength at which the cohesion meets `target`: linear
/// interpolation between the first two bracketing members of the series
/// (`true`), or, where no pair brackets it, the member whose cohesion is
/// closest (`false`; the host cannot reach the target with these bonds).
pub fn calibrated_bond(series: &[(f64, f64)], target: f64) -> Option<(f64, bool)> {
    let bracketed = series.windows(2).find_map(|w| {
        let ((b0, c0), (b1, c1)) = (w[0], w[1]);
        let inside = (c0 - target) * (c1 - target) <= 0.0 && c0 != c1;
        inside.then(|| (b0 + (target - c0) * (b1 - b0) / (c1 - c0), true))
    });
    bracketed.or_else(|| {
        series
            .iter()
            .min_by(|a, b| (a.1 - target).abs().total_cmp(&(b.1 - target).abs()))
            .map(|&(b, _)| (b, false))
    })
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
            .filter(|t| t.friction == f && t.bond == BOND)
            .map(|t| (t.stress, t.peak))
            .collect();
        let fit = fit_of(tests, f, BOND)?;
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
    // The runs are independent: run them `jobs` at a time first (the
    // loop below then reads them from the cache).
    let members: Vec<Vec<String>> = settings()
        .into_iter()
        .flat_map(|(f, b)| STRESSES.iter().map(move |&s| sets_of(f, b, s)))
        .collect();
    ctx.pipelines_with(PIPELINE, &members)?;
    let mut tests = Vec::new();
    for (f, b) in settings() {
        for &s in &STRESSES {
            tests.push(run_test(ctx, f, b, s)?);
        }
    }
    // (a) the friction-0.5, 100 kPa sample after shearing.
    let shown = tests
        .iter()
        .find(|t| t.friction == 0.5 && t.bond == BOND && t.stress == 100e3)
        .context("sweep member")?;
    let c = ctx.cache().load(&shown.id)?;
    let s = &c.scene;
    let p = &s.particles;
    let segments = force_segments(s, 0.8);
    let w = &s.walls.walls;
    let plot = ScenePlot {
        rods: plate_rods(s, 0.5),
        scale_bar: None,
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
        .filter(|t| t.friction == 0.5 && t.bond == BOND)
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
        title: format!("(b) shear stress vs displacement, μ = 0.5, bonds {BOND} N/m"),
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
    bond_series(ctx, id, &tests)?;
    let rows: Vec<Vec<f64>> = tests
        .iter()
        .map(|t| {
            let fit = fit_of(&tests, t.friction, t.bond).ok();
            vec![
                t.friction,
                t.bond,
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
            "bond_strength_N_per_m",
            "normal_stress_Pa",
            "peak_shear_Pa",
            "residual_shear_Pa",
            "friction_angle_deg",
            "cohesion_Pa",
        ],
        &rows,
    )
}

/// (f), (g): cohesion and friction angle against bond strength at μ = 0.5,
/// the target cohesion and the calibrated strength (`{id}fg.png`,
/// `{id}-calibration.csv`).
fn bond_series(ctx: &FigureContext, id: &str, tests: &[Test]) -> Result<()> {
    let fits: Vec<(f64, MohrCoulomb)> = BONDS
        .iter()
        .map(|&b| fit_of(tests, 0.5, b).map(|m| (b, m)))
        .collect::<Result<_>>()?;
    let cohesion: Vec<(f64, f64)> = fits.iter().map(|(b, m)| (*b, m.cohesion)).collect();
    let calibrated = calibrated_bond(&cohesion, TARGET_COHESION);
    let kpa: Vec<(f64, f64)> = cohesion.iter().map(|&(b, c)| (b, c / 1e3)).collect();
    let mut f = Panel {
        title: "(f) cohesion vs bond strength, μ = 0.5".into(),
        x_label: "bond strength, tensile = shear (N/m)".into(),
        y_label: "cohesion c (kPa)".into(),
        x_range: (0.0, BONDS[BONDS.len() - 1] * 1.05),
        series: vec![
            Series::line("fitted cohesion", kpa.clone(), PALETTE[0]),
            Series::markers("", kpa, PALETTE[0]),
            Series::line(
                format!("target {:.0} kPa", TARGET_COHESION / 1e3),
                vec![
                    (0.0, TARGET_COHESION / 1e3),
                    (BONDS[BONDS.len() - 1] * 1.05, TARGET_COHESION / 1e3),
                ],
                RGBColor(120, 120, 120),
            ),
        ],
        ..Default::default()
    };
    if let Some((b, bracketed)) = calibrated {
        let how = if bracketed {
            "calibrated"
        } else {
            "closest to target"
        };
        f.marks.push((b, format!("{how}: {b:.3} N/m")));
    }
    f.fit_y(0.1);
    let angle: Vec<(f64, f64)> = fits
        .iter()
        .map(|(b, m)| (*b, m.friction_angle_deg))
        .collect();
    let mut g = Panel {
        title: "(g) friction angle vs bond strength, μ = 0.5".into(),
        x_label: "bond strength, tensile = shear (N/m)".into(),
        y_label: "friction angle φ (°)".into(),
        x_range: (0.0, BONDS[BONDS.len() - 1] * 1.05),
        series: vec![
            Series::line("fitted friction angle", angle.clone(), PALETTE[2]),
            Series::markers("", angle, PALETTE[2]),
        ],
        ..Default::default()
    };
    g.fit_y(0.1);
    line_figure(&ctx.out, &format!("{id}fg"), &[f, g])?;
    let rows: Vec<Vec<f64>> = fits
        .iter()
        .map(|(b, m)| {
            vec![
                *b,
                m.cohesion,
                m.friction_angle_deg,
                m.r_squared,
                TARGET_COHESION,
                calibrated.map_or(f64::NAN, |c| c.0),
                calibrated.map_or(f64::NAN, |c| c.1 as u8 as f64),
            ]
        })
        .collect();
    write_csv(
        &ctx.out,
        &format!("{id}-calibration"),
        &[
            "bond_strength_N_per_m",
            "cohesion_Pa",
            "friction_angle_deg",
            "r_squared",
            "target_cohesion_Pa",
            "calibrated_bond_strength_N_per_m",
            "target_bracketed (1 interpolated; 0 the closest member)",
        ],
        &rows,
    )
}

#[cfg(test)]
mod tests {
    use super::calibrated_bond;

    #[test]
    fn the_calibrated_strength_interpolates_or_takes_the_closest_member() {
        let series = [(0.25, 4e3), (0.5, 8e3), (1.0, 16e3), (2.0, 30e3)];
        let (b, bracketed) = calibrated_bond(&series, 10e3).expect("inside");
        assert!((b - 0.625).abs() < 1e-12 && bracketed, "{b}");
        // Outside the series: the closest member, flagged.
        assert_eq!(calibrated_bond(&series, 1e3), Some((0.25, false)));
        assert_eq!(calibrated_bond(&series, 40e3), Some((2.0, false)));
        assert_eq!(calibrated_bond(&[], 1e3), None);
    }
}
