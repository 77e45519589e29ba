//! x-hydrate-melting: crystal, liquid or vapour against agitation for the
//! grown hydrate's disks under the thesis' kicks (pipeline `melting.toml`)
//! and the rescaling thermostat growth runs (`melting_rescale.toml`),
//! issue 18.

use super::plot::{line_figure, write_table, Panel, Series};
use super::FigureContext;
use crate::experiments::melting::{MeltingResult, TOPIC};
use crate::pipeline::PipelineSpec;
use crate::registry::StageParams;
use crate::telemetry::read_records;
use anyhow::{bail, Context, Result};
use plotters::style::RGBColor;

const KICKS: &str = "melting.toml";
const RESCALE: &str = "melting_rescale.toml";
const GROWTH: &str = "pore_growth.toml";

/// The agitations (well depths) whose every seed is fluid, lowest and
/// highest: the liquid window.
pub fn window(recs: &[MeltingResult]) -> Option<(f64, f64)> {
    let mut a: Vec<f64> = recs.iter().map(|r| r.agitation).collect();
    a.sort_by(f64::total_cmp);
    a.dedup();
    let fluid: Vec<f64> = a
        .into_iter()
        .filter(|&x| recs.iter().filter(|r| r.agitation == x).all(|r| r.fluid))
        .collect();
    Some((*fluid.first()?, *fluid.last()?))
}

/// One melting pipeline's runs, named by its thermostat.
struct Sweep {
    thermostat: &'static str,
    colour: RGBColor,
    recs: Vec<MeltingResult>,
}

pub fn melting(ctx: &FigureContext, id: &str) -> Result<()> {
    let mut sweeps = Vec::new();
    for (file, thermostat, colour) in [
        (KICKS, "kicks", RGBColor(40, 70, 150)),
        (RESCALE, "rescale", RGBColor(220, 120, 20)),
    ] {
        let cid = FigureContext::stage_id(&ctx.pipeline(file)?, "melting")?;
        let recs: Vec<MeltingResult> = read_records(&ctx.cache().telemetry(&cid)?, TOPIC)?;
        if recs.is_empty() {
            bail!("{file}: the melting stage recorded no run");
        }
        sweeps.push(Sweep {
            thermostat,
            colour,
            recs,
        });
    }
    // The state the pore-growth pipeline grows its hydrate at.
    let growth = PipelineSpec::load(&ctx.pipelines.join(GROWTH), ctx.scale, &[])?
        .stages
        .iter()
        .find_map(|s| match &s.params {
            StageParams::Grow(g) => Some((g.kinetic_energy, g.thermostat)),
            _ => None,
        })
        .with_context(|| format!("{GROWTH}: no grow stage"))?;
    let growth_mark = (
        growth.0,
        format!("growth: {} {} wd", growth.1.name(), growth.0),
    );
    let all = || sweeps.iter().flat_map(|w| w.recs.iter());
    let (lo, hi) = all().fold((f64::MAX, f64::MIN), |(l, h), r| {
        (l.min(r.agitation), h.max(r.agitation))
    });
    let pad = 0.05 * (hi - lo).max(0.1);
    let window_text = |w: &Sweep| {
        window(&w.recs).map_or(format!("{}: no fluid state", w.thermostat), |(a, b)| {
            format!("{} {a} … {b}", w.thermostat)
        })
    };
    let title_window = format!(
        "fluid at {}",
        sweeps
            .iter()
            .map(window_text)
            .collect::<Vec<_>>()
            .join(", ")
    );
    // One panel: every seed's point and the mean over seeds per
    // thermostat, a threshold, each thermostat's window as a bracket.
    let panel = |title: &str,
                 y_label: &str,
                 y: fn(&MeltingResult) -> f64,
                 threshold: Option<(f64, &str)>,
                 range: Option<(f64, f64)>,
                 log_y: bool| {
        let mut series = Vec::new();
        for w in &sweeps {
            let mut agitations: Vec<f64> = w.recs.iter().map(|r| r.agitation).collect();
            agitations.sort_by(f64::total_cmp);
            agitations.dedup();
            let mean: Vec<(f64, f64)> = agitations
                .iter()
                .map(|&a| {
                    let v: Vec<f64> = w.recs.iter().filter(|r| r.agitation == a).map(y).collect();
                    (a, v.iter().sum::<f64>() / v.len() as f64)
                })
                .collect();
            series.push(Series::markers(
                format!("{}: one seed", w.thermostat),
                w.recs.iter().map(|r| (r.agitation, y(r))).collect(),
                w.colour,
            ));
            series.push(Series::line(
                format!("{}: mean over seeds", w.thermostat),
                mean,
                w.colour,
            ));
        }
        if let Some((t, name)) = threshold {
            series.push(Series::line(
                name,
                vec![(lo - pad, t), (hi + pad, t)],
                RGBColor(200, 40, 40),
            ));
        }
        let mut p = Panel {
            title: title.into(),
            x_label: "agitation (mean kinetic energy per disk, well depths)".into(),
            y_label: y_label.into(),
            x_range: (lo - pad, hi + pad),
            y_range: range.unwrap_or((0.0, 0.0)),
            series,
            log_y,
            ..Default::default()
        };
        if range.is_none() {
            p.fit_y(0.1);
        }
        let (x, name) = &growth_mark;
        p.series.push(Series::line(
            name.clone(),
            vec![(*x, p.y_range.0), (*x, p.y_range.1)],
            RGBColor(0, 0, 0),
        ));
        // Each window as a bracket over its agitations in the top quarter
        // (clear of the legends), the second inside the first so that both
        // show where they coincide.
        for (k, w) in sweeps.iter().enumerate() {
            let Some((a, b)) = window(&w.recs) else {
                continue;
            };
            let (y0, y1) = p.y_range;
            let (f_lo, f_hi) = (0.75 + 0.03 * k as f64, 0.97 - 0.03 * k as f64);
            let (bottom, top) = if log_y {
                (y0 * (y1 / y0).powf(f_lo), y0 * (y1 / y0).powf(f_hi))
            } else {
                (y0 + f_lo * (y1 - y0), y0 + f_hi * (y1 - y0))
            };
            p.series.push(Series::line(
                format!("{}: fluid window {a} … {b}", w.thermostat),
                vec![(a, bottom), (a, top), (b, top), (b, bottom)],
                if k == 0 {
                    RGBColor(30, 140, 60)
                } else {
                    RGBColor(120, 60, 160)
                },
            ));
        }
        p
    };
    line_figure(
        &ctx.out,
        id,
        &[
            panel(
                &format!("(a) hexatic order of the drop's interior; {title_window} wd"),
                "mean |psi6| (1)",
                |r| r.psi6,
                None,
                Some((0.0, 1.0)),
                false,
            ),
            panel(
                "(b) rms displacement of the drop's disks over the hold",
                "rms displacement (mean diameters)",
                |r| r.rms_displacement.max(1e-4),
                Some((0.5, "fluid: moves on, >= 0.5")),
                None,
                true,
            ),
            panel(
                "(c) share of the disks in the largest drop",
                "condensed fraction (1)",
                |r| r.condensed_fraction,
                Some((0.9, "fluid: condensed, >= 0.9")),
                Some((0.0, 1.05)),
                false,
            ),
        ],
    )?;
    let rows: Vec<Vec<String>> = sweeps
        .iter()
        .flat_map(|w| {
            w.recs.iter().map(|r| {
                let mut row = vec![w.thermostat.to_string()];
                row.extend(
                    [
                        r.agitation,
                        r.seed as f64,
                        r.disks as f64,
                        r.psi6,
                        r.rms_displacement,
                        r.diffusion,
                        r.condensed_fraction,
                    ]
                    .iter()
                    .map(|v| format!("{v}")),
                );
                row.push(if r.fluid { "1" } else { "0" }.to_string());
                row
            })
        })
        .collect();
    write_table(
        &ctx.out,
        id,
        &[
            "thermostat",
            "agitation_well_depths",
            "seed",
            "disks",
            "psi6",
            "rms_displacement_diameters",
            "diffusion_m2_per_s",
            "condensed_fraction",
            "fluid",
        ],
        &rows,
    )
}
