//! x-hydrate-gamma: the surface tension of the grown hydrate's fluid by
//! three measures — Kirkwood–Buff (periodic slab), Laplace (slope of
//! P_in − P_out against 1/R over free drops) and the du Noüy ring — and the
//! correction that makes the mechanical tension the input γ against
//! agitation, cutoff and thermostat (issue 18, items 3 and 4). Three
//! states: the growth state (rescaling thermostat, 0.3 well depths, its
//! calibrated correction: `tension_growth_state.toml`,
//! `du_nouy_growth_state.toml`), and for comparison 0.4 well depths at
//! correction 1.779 under the thesis' kicks with local damping
//! (`tension.toml`, `du_nouy_kicks.toml`) and under rescaling
//! (`tension_rescale.toml`); the calibrations `tension_calibration.toml`
//! (kicks) and `tension_calibration_rescale.toml`. Beside the mechanical
//! measures, the slab's capillary-wave tension.

use super::plot::{line_figure, write_table, Panel, Series};
use super::FigureContext;
use crate::analysis::statistics::{line_fit, mean_ci95, LineFit};
use crate::experiments::du_nouy::{ProbeLayers, TOPIC as DU_NOUY_TOPIC};
use crate::experiments::tension::{DropResult, SlabResult, DROP_TOPIC, SLAB_TOPIC};
use crate::pipeline::StageResult;
use crate::telemetry::read_records;
use anyhow::{bail, Context, Result};
use plotters::style::RGBColor;

const TENSION: &str = "tension.toml";
const TENSION_RESCALE: &str = "tension_rescale.toml";
const GROWTH_STATE: &str = "tension_growth_state.toml";
const DU_NOUY_KICKS: &str = "du_nouy_kicks.toml";
const DU_NOUY_GROWTH: &str = "du_nouy_growth_state.toml";
const CALIBRATIONS: [&str; 2] = [
    "tension_calibration.toml",
    "tension_calibration_rescale.toml",
];

const BLUE: RGBColor = RGBColor(40, 70, 150);
const RED: RGBColor = RGBColor(200, 40, 40);
const GREEN: RGBColor = RGBColor(30, 140, 60);
const GREY: RGBColor = RGBColor(110, 110, 110);
const ORANGE: RGBColor = RGBColor(220, 120, 20);
const PURPLE: RGBColor = RGBColor(120, 60, 160);

/// A stage's parameters from its provenance.
fn stage_params(ctx: &FigureContext, id: &str) -> Result<serde_json::Value> {
    let c = ctx.cache().load(id)?;
    Ok(serde_json::from_str(&c.provenance.params_json)?)
}

/// One number of a stage's `kind` params (`Tension`, `DuNouy`).
fn number(v: &serde_json::Value, id: &str, kind: &str, key: &str) -> Result<f64> {
    v[kind][key]
        .as_f64()
        .with_context(|| format!("stage {id}: no `{key}` in its {kind} params"))
}

/// One number of a stage's params, read from its provenance.
fn param(ctx: &FigureContext, id: &str, kind: &str, key: &str) -> Result<f64> {
    number(&stage_params(ctx, id)?, id, kind, key)
}

/// One tension pipeline: its state, slabs, drops and the drops' Laplace fit.
pub struct TensionRun {
    /// "kicks" or "rescale".
    pub thermostat: String,
    pub correction: f64,
    pub agitation: f64,
    pub slabs: Vec<SlabResult>,
    pub drops: Vec<DropResult>,
    pub fit: LineFit,
}

impl TensionRun {
    /// The state in a legend: thermostat, agitation, correction.
    pub fn label(&self) -> String {
        format!(
            "{} {} wd, corr. {:.3}",
            self.thermostat, self.agitation, self.correction
        )
    }
}

/// The du Noüy ring at one state: per seed (attractive, total) γ.
pub struct RingRun {
    pub thermostat: String,
    pub agitation: f64,
    pub correction: f64,
    pub seeds: Vec<(f64, f64)>,
}

/// The measures: the tension runs (kicks at 0.4, rescale at 0.4, the
/// growth state) and the du Noüy ring (kicks at 0.4, the growth state).
pub struct Measures {
    pub gamma_input: f64,
    pub runs: Vec<TensionRun>,
    pub rings: Vec<RingRun>,
}

impl Measures {
    /// The growth state's tension run.
    pub fn growth(&self) -> &TensionRun {
        &self.runs[2]
    }
}

/// Per seed: the ring's γ from the attractive force (the thesis' and the
/// du Noüy calibration's measure) and from the total force (with the
/// overlap springs), hold-phase means.
fn du_nouy_seeds(ctx: &FigureContext, file: &str) -> Result<RingRun> {
    let stages: Vec<StageResult> = ctx.pipeline(file)?;
    let v = stage_params(ctx, &stages[0].id)?;
    let mut ring = RingRun {
        thermostat: v["DuNouy"]["thermostat"]
            .as_str()
            .unwrap_or("kicks")
            .to_string(),
        agitation: number(&v, &stages[0].id, "DuNouy", "kinetic_energy")?,
        correction: number(&v, &stages[0].id, "DuNouy", "correction")?,
        seeds: Vec::new(),
    };
    for s in &stages {
        let recs: Vec<ProbeLayers> = read_records(&ctx.cache().telemetry(&s.id)?, DU_NOUY_TOPIC)?;
        let bottom = param(ctx, &s.id, "DuNouy", "bottom_layers").unwrap_or(0.0) as usize;
        let hold: Vec<(f64, f64)> = recs
            .iter()
            .filter(|r| r.phase == "hold")
            .map(|r| r.surface_energy(bottom))
            .collect();
        if hold.is_empty() {
            bail!("du Noüy stage {}: no hold phase recorded", s.label);
        }
        let n = hold.len() as f64;
        ring.seeds.push((
            hold.iter().map(|h| h.0).sum::<f64>() / n,
            hold.iter().map(|h| h.1).sum::<f64>() / n,
        ));
    }
    Ok(ring)
}

/// The tension stage of pipeline `file`.
fn tension_run(ctx: &FigureContext, file: &str) -> Result<TensionRun> {
    let id = FigureContext::stage_id(&ctx.pipeline(file)?, "tension")?;
    let tel = ctx.cache().telemetry(&id)?;
    let slabs: Vec<SlabResult> = read_records(&tel, SLAB_TOPIC)?;
    let drops: Vec<DropResult> = read_records(&tel, DROP_TOPIC)?;
    if slabs.is_empty() || drops.is_empty() {
        bail!("{file}: the tension stage recorded no slab or no drop");
    }
    let pts: Vec<(f64, f64)> = drops.iter().map(|d| (1.0 / d.radius, d.dp)).collect();
    let fit =
        line_fit(&pts).with_context(|| format!("{file}: Laplace fit: fewer than three drops"))?;
    let v = stage_params(ctx, &id)?;
    let thermostat = v["Tension"]["thermostat"]
        .as_str()
        .unwrap_or("kicks")
        .to_string();
    Ok(TensionRun {
        thermostat,
        correction: number(&v, &id, "Tension", "correction")?,
        agitation: number(&v, &id, "Tension", "agitation")?,
        slabs,
        drops,
        fit,
    })
}

pub fn measures(ctx: &FigureContext) -> Result<Measures> {
    let kicks = tension_run(ctx, TENSION)?;
    let rescale = tension_run(ctx, TENSION_RESCALE)?;
    if (kicks.correction, kicks.agitation) != (rescale.correction, rescale.agitation) {
        bail!(
            "{TENSION} and {TENSION_RESCALE} differ in `correction` or `agitation`: not one state"
        );
    }
    let growth = tension_run(ctx, GROWTH_STATE)?;
    if growth.thermostat != "rescale" {
        bail!("{GROWTH_STATE}: the growth state runs the rescaling thermostat");
    }
    let rings = vec![
        du_nouy_seeds(ctx, DU_NOUY_KICKS)?,
        du_nouy_seeds(ctx, DU_NOUY_GROWTH)?,
    ];
    for (ring, run, file) in [
        (&rings[0], &kicks, DU_NOUY_KICKS),
        (&rings[1], &growth, DU_NOUY_GROWTH),
    ] {
        if (&ring.thermostat, ring.agitation, ring.correction)
            != (&run.thermostat, run.agitation, run.correction)
        {
            bail!("{file}: not the state of its tension run ({})", run.label());
        }
    }
    Ok(Measures {
        gamma_input: kicks.slabs[0].gamma_input,
        runs: vec![kicks, rescale, growth],
        rings,
    })
}

/// One calibration stage.
pub struct CalibrationStage {
    pub thermostat: String,
    pub agitation: f64,
    pub cutoff: f64,
    /// The correction it ran at.
    pub correction: f64,
    /// γ_KB per seed.
    pub gamma_kb: Vec<f64>,
}

/// The correction that makes a calibration stage's mean γ_KB the input
/// γ: c · γ / ⟨γ_KB⟩ (the tension is proportional to the correction), and
/// its 95 % interval from the mean's.
pub fn correction_for_input(r: &CalibrationStage, gamma: f64) -> (f64, f64) {
    let (m, ci) = mean_ci95(&r.gamma_kb);
    let c = r.correction * gamma / m;
    (c, c * ci / m)
}

/// Every stage of the calibration pipelines.
fn calibration(ctx: &FigureContext) -> Result<Vec<CalibrationStage>> {
    let mut out = Vec::new();
    for file in CALIBRATIONS {
        for s in ctx.pipeline(file)? {
            let slabs: Vec<SlabResult> = read_records(&ctx.cache().telemetry(&s.id)?, SLAB_TOPIC)?;
            let v = stage_params(ctx, &s.id)?;
            out.push(CalibrationStage {
                thermostat: v["Tension"]["thermostat"]
                    .as_str()
                    .unwrap_or("kicks")
                    .to_string(),
                agitation: number(&v, &s.id, "Tension", "agitation")?,
                cutoff: number(&v, &s.id, "Tension", "cutoff")?,
                correction: number(&v, &s.id, "Tension", "correction")?,
                gamma_kb: slabs.iter().map(|r| r.gamma_kb).collect(),
            });
        }
    }
    Ok(out)
}

/// A vertical error bar (unnamed: no legend entry).
fn bar(x: f64, y: f64, half: f64, color: RGBColor) -> Series {
    Series::line("", vec![(x, y - half), (x, y + half)], color)
}

/// Per run: (KB mean, 95 %), (capillary mean, 95 %) over its slabs.
fn slab_means(r: &TensionRun) -> ((f64, f64), (f64, f64)) {
    let kb: Vec<f64> = r.slabs.iter().map(|s| s.gamma_kb).collect();
    let cw: Vec<f64> = r.slabs.iter().map(|s| s.gamma_capillary).collect();
    (mean_ci95(&kb), mean_ci95(&cw))
}

pub fn gamma(ctx: &FigureContext, id: &str) -> Result<()> {
    let m = measures(ctx)?;
    let g = m.gamma_input;
    let colours = [BLUE, RED, GREEN];
    // (a) Laplace: ΔP against 1/R, x in 1/µm, every state.
    let inv_um = |r: f64| 1e-6 / r;
    let x_max = m
        .runs
        .iter()
        .flat_map(|r| r.drops.iter())
        .map(|d| inv_um(d.radius))
        .fold(0.0_f64, f64::max)
        * 1.15;
    let line = |k: f64, c: f64| vec![(0.0, c), (x_max, c + k * x_max * 1e6)];
    let mut a_series = Vec::new();
    for (r, &colour) in m.runs.iter().zip(&colours) {
        let (kb, _) = slab_means(r).0;
        a_series.push(Series::markers(
            format!("{}: one drop, bar = 2 se", r.label()),
            r.drops.iter().map(|d| (inv_um(d.radius), d.dp)).collect(),
            colour,
        ));
        for d in &r.drops {
            a_series.push(bar(inv_um(d.radius), d.dp, 2.0 * d.dp_se, colour));
        }
        a_series.push(Series::line(
            format!(
                "fit slope {:.4} +- {:.4} N/m, intercept {:.0} +- {:.0} Pa (95 %); Kirkwood-Buff {kb:.4} N/m",
                r.fit.slope, r.fit.slope_ci95, r.fit.intercept, r.fit.intercept_ci95
            ),
            line(r.fit.slope, r.fit.intercept),
            colour,
        ));
    }
    a_series.push(Series::line(
        format!("input gamma / R ({g} N/m)"),
        line(g, 0.0),
        GREY,
    ));
    let mut a = Panel {
        title: "(a) Laplace: P_in - P_out of free drops against 1/R, three states".into(),
        x_label: "1 / R, equimolar radius (1/um)".into(),
        y_label: "P_in - P_out (Pa)".into(),
        x_range: (0.0, x_max),
        series: a_series,
        ..Default::default()
    };
    a.fit_y(0.1);
    // Headroom above the data for the legend (seven long lines).
    a.y_range.1 += 1.1 * (a.y_range.1 - a.y_range.0);
    // (b) The measures side by side, with 95 % intervals: per state
    // Kirkwood-Buff, Laplace, capillary waves; then the du Noüy rings.
    let mut b_points = Vec::new();
    let mut b_seeds = Vec::new();
    for (k, r) in m.runs.iter().enumerate() {
        let x0 = 3.0 * k as f64;
        let ((kb_m, kb_ci), (cw_m, cw_ci)) = slab_means(r);
        b_points.push((x0 + 1.0, kb_m, kb_ci));
        b_points.push((x0 + 2.0, r.fit.slope, r.fit.slope_ci95));
        b_points.push((x0 + 3.0, cw_m, cw_ci));
        b_seeds.extend(r.slabs.iter().map(|s| (x0 + 1.15, s.gamma_kb)));
        b_seeds.extend(r.slabs.iter().map(|s| (x0 + 3.15, s.gamma_capillary)));
    }
    for (k, ring) in m.rings.iter().enumerate() {
        let x0 = 10.0 + 2.0 * k as f64;
        let attr: Vec<f64> = ring.seeds.iter().map(|d| d.0).collect();
        let total: Vec<f64> = ring.seeds.iter().map(|d| d.1).collect();
        let ((am, ac), (tm, tc)) = (mean_ci95(&attr), mean_ci95(&total));
        b_points.push((x0, am, ac));
        b_points.push((x0 + 1.0, tm, tc));
        b_seeds.extend(attr.iter().map(|&v| (x0 + 0.15, v)));
        b_seeds.extend(total.iter().map(|&v| (x0 + 1.15, v)));
    }
    let x_end = 9.5 + 2.0 * m.rings.len() as f64;
    let mut b_series = vec![Series::markers(
        "mean, bar = 95 % interval (seeds; the fit's for Laplace)",
        b_points.iter().map(|p| (p.0, p.1)).collect(),
        BLUE,
    )];
    for p in &b_points {
        b_series.push(bar(p.0, p.1, p.2, BLUE));
    }
    b_series.push(Series::markers("one seed", b_seeds, ORANGE));
    b_series.push(Series::line(
        format!("input gamma {g} N/m"),
        vec![(0.5, g), (x_end, g)],
        GREY,
    ));
    let mut b = Panel {
        title: format!(
            "(b) gamma: 1-3 {} {} wd, 4-6 {} {} wd, 7-9 growth state, 10-13 du Nouy",
            m.runs[0].thermostat,
            m.runs[0].agitation,
            m.runs[1].thermostat,
            m.runs[1].agitation,
        ),
        x_label: "1, 4, 7 Kirkwood-Buff; 2, 5, 8 Laplace; 3, 6, 9 capillary waves; du Nouy attractive 10 (kicks), 12 (growth); total 11, 13".into(),
        y_label: "surface tension gamma (N/m)".into(),
        x_range: (0.5, x_end),
        series: b_series,
        ..Default::default()
    };
    b.fit_y(0.15);
    // (c) The correction that makes γ_KB the input, against agitation.
    let cal = calibration(ctx)?;
    let mut c_series = Vec::new();
    for (thermostat, cutoff, color, dx) in [
        ("kicks", 3.0, BLUE, 0.0),
        ("kicks", 6.0, PURPLE, -0.01),
        ("rescale", 3.0, RED, 0.01),
    ] {
        let pts: Vec<(f64, f64, f64)> = cal
            .iter()
            .filter(|r| r.thermostat == thermostat && r.cutoff == cutoff)
            .map(|r| {
                let (mean, ci) = correction_for_input(r, g);
                (r.agitation + dx, mean, ci)
            })
            .collect();
        if pts.is_empty() {
            continue;
        }
        c_series.push(Series::markers(
            format!("{thermostat}, cutoff {cutoff} sigma, bar = 95 % interval over seeds"),
            pts.iter().map(|p| (p.0, p.1)).collect(),
            color,
        ));
        for p in &pts {
            c_series.push(bar(p.0, p.1, p.2, color));
        }
    }
    let (a_lo, a_hi) = cal.iter().fold((f64::MAX, f64::MIN), |(l, h), r| {
        (l.min(r.agitation), h.max(r.agitation))
    });
    let across = |v: f64| vec![(a_lo - 0.1, v), (a_hi + 0.1, v)];
    let growth = m.growth();
    c_series.push(Series::line(
        format!(
            "used by growth ({}, {} well depths): {:.4}",
            growth.thermostat, growth.agitation, growth.correction
        ),
        across(growth.correction),
        GREEN,
    ));
    c_series.push(Series::line(
        format!(
            "the 0.4 well-depth comparison states: {:.4}",
            m.runs[0].correction
        ),
        across(m.runs[0].correction),
        ORANGE,
    ));
    c_series.push(Series::line(
        "du Nouy calibration (0.7 well depths, 6 sigma): 0.6308",
        across(0.6308),
        GREY,
    ));
    let mut c = Panel {
        title: "(c) correction making the Kirkwood-Buff tension the input gamma".into(),
        x_label: "agitation (mean kinetic energy per disk, well depths)".into(),
        y_label: "correction (1)".into(),
        x_range: (a_lo - 0.1, a_hi + 0.1),
        series: c_series,
        ..Default::default()
    };
    c.fit_y(0.15);
    c.y_range.0 = 0.0;
    // (d) The slab's pressure profile (mean over seeds), growth state.
    let bins = growth.slabs[0].profile.len();
    let mean_col = |k: usize, col: usize| {
        growth.slabs.iter().map(|s| s.profile[k][col]).sum::<f64>() / growth.slabs.len() as f64
    };
    let prof: Vec<[f64; 3]> = (0..bins)
        .map(|k| {
            [
                growth.slabs[0].profile[k][0] * 1e6,
                mean_col(k, 1),
                mean_col(k, 2),
            ]
        })
        .collect();
    let mut d = Panel {
        title: format!(
            "(d) pressure across the slab at the growth state, mean of {} seeds (balance: P_N flat)",
            growth.slabs.len()
        ),
        x_label: "height from the band's centre y (um)".into(),
        y_label: "pressure (Pa)".into(),
        x_range: (prof[0][0], prof[bins - 1][0]),
        series: vec![
            Series::line(
                "P_N = P_yy",
                prof.iter().map(|p| (p[0], p[1])).collect(),
                BLUE,
            ),
            Series::line(
                "P_T = P_xx",
                prof.iter().map(|p| (p[0], p[2])).collect(),
                RED,
            ),
        ],
        ..Default::default()
    };
    d.fit_y(0.1);
    line_figure(&ctx.out, id, &[a, b, c, d])?;
    write_table(
        &ctx.out,
        id,
        &[
            "measure",
            "state",
            "thermostat",
            "seed",
            "agitation_well_depths",
            "cutoff_sigma",
            "correction",
            "radius_m",
            "value",
            "error_se_or_95pct",
        ],
        &csv_rows(&m, &cal),
    )
}

/// The CSV: one row per measured value.
fn csv_rows(m: &Measures, cal: &[CalibrationStage]) -> Vec<Vec<String>> {
    let g = m.gamma_input;
    let f = |v: f64| {
        if v.is_finite() {
            format!("{v}")
        } else {
            String::new()
        }
    };
    // One row: measure, state, thermostat, seed, then the numbers.
    let row = |what: &str, state: &str, th: &str, seed: Option<u64>, nums: [f64; 6]| {
        let mut v = vec![
            what.to_string(),
            state.to_string(),
            th.to_string(),
            seed.map_or(String::new(), |s| s.to_string()),
        ];
        v.extend(nums.iter().map(|&x| f(x)));
        v
    };
    let state_of = |k: usize| if k == 2 { "growth" } else { "comparison" };
    let nan = f64::NAN;
    let mut rows = Vec::new();
    for (k, r) in m.runs.iter().enumerate() {
        let (st, th, ag, cr) = (
            state_of(k),
            r.thermostat.as_str(),
            r.agitation,
            r.correction,
        );
        for s in &r.slabs {
            rows.push(row(
                "kirkwood_buff_gamma_N_per_m",
                st,
                th,
                Some(s.seed),
                [ag, 3.0, cr, nan, s.gamma_kb, s.gamma_kb_se],
            ));
            rows.push(row(
                "capillary_wave_gamma_N_per_m",
                st,
                th,
                Some(s.seed),
                [ag, 3.0, cr, nan, s.gamma_capillary, s.gamma_capillary_se],
            ));
        }
        for dr in &r.drops {
            rows.push(row(
                "laplace_dp_Pa",
                st,
                th,
                Some(dr.seed),
                [ag, 3.0, cr, dr.radius, dr.dp, dr.dp_se],
            ));
            rows.push(row(
                "drop_shape_capillary_gamma_N_per_m",
                st,
                th,
                Some(dr.seed),
                [
                    ag,
                    3.0,
                    cr,
                    dr.radius,
                    dr.gamma_capillary,
                    dr.gamma_capillary_se,
                ],
            ));
        }
        let ((kb_m, kb_ci), (cw_m, cw_ci)) = slab_means(r);
        for (what, v, e) in [
            ("kirkwood_buff_mean_and_95pct", kb_m, kb_ci),
            ("kirkwood_buff_over_input", kb_m / g, kb_ci / g),
            ("capillary_wave_mean_and_95pct", cw_m, cw_ci),
            ("laplace_slope_and_95pct", r.fit.slope, r.fit.slope_ci95),
            (
                "laplace_intercept_Pa_and_95pct",
                r.fit.intercept,
                r.fit.intercept_ci95,
            ),
            ("laplace_slope_over_kirkwood_buff", r.fit.slope / kb_m, nan),
        ] {
            rows.push(row(what, st, th, None, [ag, 3.0, cr, nan, v, e]));
        }
    }
    for (k, ring) in m.rings.iter().enumerate() {
        let st = if k == 1 { "growth" } else { "comparison" };
        let (th, ag, cr) = (ring.thermostat.as_str(), ring.agitation, ring.correction);
        for (s, v) in ring.seeds.iter().enumerate() {
            for (what, value) in [
                ("du_nouy_attractive_gamma_N_per_m", v.0),
                ("du_nouy_total_gamma_N_per_m", v.1),
            ] {
                let seed = Some(s as u64 + 1);
                rows.push(row(what, st, th, seed, [ag, 3.0, cr, nan, value, nan]));
            }
        }
        let attr: Vec<f64> = ring.seeds.iter().map(|d| d.0).collect();
        let total: Vec<f64> = ring.seeds.iter().map(|d| d.1).collect();
        let ((am, ac), (tm, tc)) = (mean_ci95(&attr), mean_ci95(&total));
        for (what, v, e) in [
            ("du_nouy_attractive_mean_and_95pct", am, ac),
            ("du_nouy_total_mean_and_95pct", tm, tc),
        ] {
            rows.push(row(what, st, th, None, [ag, 3.0, cr, nan, v, e]));
        }
    }
    for r in cal {
        let th = r.thermostat.as_str();
        for (k, v) in r.gamma_kb.iter().enumerate() {
            rows.push(row(
                "calibration_kirkwood_buff_gamma_N_per_m",
                "calibration",
                th,
                Some(k as u64 + 1),
                [r.agitation, r.cutoff, r.correction, nan, *v, nan],
            ));
        }
        let (c, ci) = correction_for_input(r, g);
        rows.push(row(
            "calibration_correction_for_input_gamma_and_95pct",
            "calibration",
            th,
            None,
            [r.agitation, r.cutoff, r.correction, nan, c, ci],
        ));
    }
    rows
}
