//! p2-f3 and p2-f4: the Mie 7-6 law of thesis p2 §2.4–2.5, evaluated from
//! `engine::mie_7_6` (a calculation, no particle dynamics).

use super::plot::{line_figure, write_csv, Panel, Series};
use super::FigureContext;
use crate::engine::mie_7_6::Mie76;
use anyhow::Result;
use plotters::style::RGBColor;

const GAMMA: f64 = 0.039;
/// Two disks of 1 m diameter: σ = r₁ + r₂ = 1 m.
const SIGMA: f64 = 1.0;
const BLUE: RGBColor = RGBColor(20, 60, 160);
const RED: RGBColor = RGBColor(190, 30, 30);
const GREY: RGBColor = RGBColor(120, 120, 120);

/// From 10 % overlap to twice the contact distance.
fn distances() -> Vec<f64> {
    (0..=1100)
        .map(|k| SIGMA * (0.9 + 1.1 * k as f64 / 1100.0))
        .collect()
}

pub fn potential_and_force(ctx: &FigureContext, id: &str) -> Result<()> {
    let m = Mie76::new(GAMMA, SIGMA);
    let r = distances();
    let pick = |f: &dyn Fn(f64) -> f64| r.iter().map(|&x| (x, f(x))).collect::<Vec<_>>();
    let mark = vec![(SIGMA, "σ = r1 + r2".to_string())];
    let mut pot = Panel {
        title: "Mie 7-6 potential, γ = 0.039 J/m², σ = 1 m".into(),
        x_label: "midpoint distance r (m)".into(),
        y_label: "potential w (J/m)".into(),
        x_range: (0.9, 2.0),
        y_range: (0.0, 0.0),
        series: vec![
            Series::line(
                "chosen: spring (r < σ) + Mie",
                pick(&|x| m.potential(x)),
                BLUE,
            ),
            Series::line("pure Mie 7-6", pick(&|x| m.mie_potential(x)), GREY),
        ],
        marks: mark.clone(),
        ..Default::default()
    };
    pot.y_range = (-0.045, 0.03);
    let mut force = Panel {
        title: "Force (positive = repulsive)".into(),
        x_label: "midpoint distance r (m)".into(),
        y_label: "force F = −dw/dr (N/m)".into(),
        x_range: (0.9, 2.0),
        y_range: (0.0, 0.0),
        series: vec![
            Series::line("chosen: 4× spring + Mie", pick(&|x| m.force(x)), RED),
            Series::line("pure Mie 7-6", pick(&|x| m.mie_force(x)), GREY),
        ],
        marks: mark,
        ..Default::default()
    };
    force.fit_y(0.05);
    line_figure(&ctx.out, id, &[pot, force])?;
    let rows: Vec<Vec<f64>> = r
        .iter()
        .map(|&x| {
            vec![
                x,
                m.potential(x),
                m.mie_potential(x),
                m.force(x),
                m.mie_force(x),
            ]
        })
        .collect();
    write_csv(
        &ctx.out,
        id,
        &[
            "r_m",
            "w_chosen_J_per_m",
            "w_mie_J_per_m",
            "F_chosen_N_per_m",
            "F_mie_N_per_m",
        ],
        &rows,
    )
}

pub fn stiffness(ctx: &FigureContext, id: &str) -> Result<()> {
    let m = Mie76::new(GAMMA, SIGMA);
    let r = distances();
    let pick = |f: &dyn Fn(f64) -> f64| r.iter().map(|&x| (x, f(x))).collect::<Vec<_>>();
    let mut p = Panel {
        title: format!(
            "Stiffness: D(σ) = 42γ/σ = {:.3} N/m², overlap spring 4 D(σ) = {:.3} N/m²",
            m.contact_stiffness(),
            m.overlap_stiffness()
        ),
        x_label: "midpoint distance r (m)".into(),
        y_label: "stiffness d²w/dr² (N/m²)".into(),
        x_range: (0.9, 2.0),
        y_range: (0.0, 0.0),
        series: vec![
            Series::line("chosen law", pick(&|x| m.stiffness(x)), BLUE),
            Series::line("pure Mie 7-6", pick(&|x| m.mie_stiffness(x)), GREY),
        ],
        marks: vec![(SIGMA, "σ".to_string())],
        ..Default::default()
    };
    p.fit_y(0.05);
    line_figure(&ctx.out, id, &[p])?;
    let rows: Vec<Vec<f64>> = r
        .iter()
        .map(|&x| vec![x, m.stiffness(x), m.mie_stiffness(x)])
        .collect();
    write_csv(
        &ctx.out,
        id,
        &["r_m", "D_chosen_N_per_m2", "D_mie_N_per_m2"],
        &rows,
    )
}
