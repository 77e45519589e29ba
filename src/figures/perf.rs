//! perf-mie-cutoff: cost against error of the Mie cutoff. The cost axis is
//! deterministic — interaction partners per disk in a close-packed liquid
//! (lattice sites within the cutoff), to which the Mie pass time is
//! proportional (`clathrate bench --errors` prints measured particle-steps/s
//! and ns per pair next to it) — so the figure is byte-reproducible.

use super::plot::{line_figure, write_csv, Panel, Series};
use super::FigureContext;
use crate::bench::cutoff_error;
use anyhow::Result;
use plotters::style::RGBColor;

/// Sites of a unit triangular lattice within distance `c` of the origin.
pub fn partners_within(c: f64) -> usize {
    let n = c.ceil() as i32 + 2;
    let mut k = 0;
    for q in -2 * n..=2 * n {
        for r in -2 * n..=2 * n {
            let x = q as f64 + 0.5 * r as f64;
            let y = 3f64.sqrt() / 2.0 * r as f64;
            let d = (x * x + y * y).sqrt();
            if d > 0.0 && d < c - 1e-9 {
                k += 1;
            }
        }
    }
    k
}

pub fn cutoff_tradeoff(ctx: &FigureContext, id: &str) -> Result<()> {
    let cutoffs = [1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0];
    let rows: Vec<Vec<f64>> = cutoffs
        .iter()
        .map(|&c| vec![c, partners_within(c) as f64, cutoff_error(c).abs()])
        .collect();
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r[1], r[2].max(1e-6) * 100.0))
        .collect();
    let notes = rows
        .iter()
        .map(|r| (r[1] * 1.05, r[2].max(1e-6) * 100.0, format!("{}σ", r[0])))
        .collect();
    let mut p = Panel {
        title: "Mie cutoff: cost vs error (close-packed separation energy, 40 shells)".into(),
        x_label: "interaction partners per disk (∝ Mie pass time), log".into(),
        y_label: "energy error vs no cutoff (%)".into(),
        x_range: (4.0, 400.0),
        series: vec![
            Series::line("", pts.clone(), RGBColor(120, 120, 120)),
            Series::markers("cutoff", pts, RGBColor(30, 60, 170)),
        ],
        notes,
        log_x: true,
        ..Default::default()
    };
    p.fit_y(0.08);
    line_figure(&ctx.out, id, &[p])?;
    write_csv(
        &ctx.out,
        id,
        &["cutoff_sigma", "partners_per_disk", "relative_energy_error"],
        &rows,
    )
}
