//! x-hydrate-melting: crystal, liquid or vapour against agitation for the
//! grown hydrate's disks (pipeline `melting.toml`, issue 18).

use super::plot::{line_figure, write_csv, Panel, Series};
use super::FigureContext;
use crate::experiments::melting::{MeltingResult, TOPIC};
use crate::telemetry::read_records;
use anyhow::{bail, Result};
use plotters::style::RGBColor;

const PIPELINE: &str = "melting.toml";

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

pub fn melting(ctx: &FigureContext, id: &str) -> Result<()> {
    let cid = FigureContext::stage_id(&ctx.pipeline(PIPELINE)?, "melting")?;
    let recs: Vec<MeltingResult> = read_records(&ctx.cache().telemetry(&cid)?, TOPIC)?;
    if recs.is_empty() {
        bail!("the melting stage recorded no run");
    }
    let (lo, hi) = recs.iter().fold((f64::MAX, f64::MIN), |(l, h), r| {
        (l.min(r.agitation), h.max(r.agitation))
    });
    let pad = 0.05 * (hi - lo).max(0.1);
    let fluid = window(&recs);
    let title_window = fluid.map_or("no fluid state found".to_string(), |(a, b)| {
        format!("fluid (moving on, condensed) at {a} … {b} well depths")
    });
    let mut agitations: Vec<f64> = recs.iter().map(|r| r.agitation).collect();
    agitations.sort_by(f64::total_cmp);
    agitations.dedup();
    // One panel: every seed's point, the mean over seeds, a threshold.
    let panel = |title: &str,
                 y_label: &str,
                 y: fn(&MeltingResult) -> f64,
                 threshold: Option<(f64, &str)>,
                 range: Option<(f64, f64)>,
                 log_y: bool| {
        let mean: Vec<(f64, f64)> = agitations
            .iter()
            .map(|&a| {
                let v: Vec<f64> = recs.iter().filter(|r| r.agitation == a).map(y).collect();
                (a, v.iter().sum::<f64>() / v.len() as f64)
            })
            .collect();
        let mut series = vec![
            Series::markers(
                "one seed",
                recs.iter().map(|r| (r.agitation, y(r))).collect(),
                RGBColor(40, 70, 150),
            ),
            Series::line("mean over seeds", mean, RGBColor(40, 70, 150)),
        ];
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
        // The window as a bracket over its agitations.
        if let Some((a, b)) = fluid {
            let (y0, y1) = p.y_range;
            let (bottom, top) = if log_y {
                (y0 * (y1 / y0).powf(0.02), y0 * (y1 / y0).powf(0.97))
            } else {
                (y0 + 0.02 * (y1 - y0), y0 + 0.97 * (y1 - y0))
            };
            p.series.push(Series::line(
                format!("fluid window {a} … {b}"),
                vec![(a, bottom), (a, top), (b, top), (b, bottom)],
                RGBColor(30, 140, 60),
            ));
        }
        p
    };
    line_figure(
        &ctx.out,
        id,
        &[
            panel(
                &format!("(a) hexatic order of the drop's interior; {title_window}"),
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
    let rows: Vec<Vec<f64>> = recs
        .iter()
        .map(|r| {
            vec![
                r.agitation,
                r.seed as f64,
                r.disks as f64,
                r.psi6,
                r.rms_displacement,
                r.diffusion,
                r.condensed_fraction,
                if r.fluid { 1.0 } else { 0.0 },
            ]
        })
        .collect();
    write_csv(
        &ctx.out,
        id,
        &[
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
