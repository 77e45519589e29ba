//! Figures that are calculations, no particle dynamics: t-f2 (hydrate
//! stability zone), p1-f3 (the 2004 potential), p2-f1 (Mie exponent
//! survey), p2-f2 (separating a close packing), p2-f5 (splitting geometry).

use super::plot::{line_figure, write_csv, Panel, Series};
use super::scene_plot::{scene_figure, Disk, ScenePlot, Segment};
use super::shells::HYDRATE;
use super::FigureContext;
use crate::analysis::hydrate_stability::{equilibrium_temperature, Ocean};
use crate::experiments::lattice::site;
use anyhow::Result;
use plotters::style::RGBColor;

const PALETTE: [RGBColor; 6] = [
    RGBColor(200, 40, 40),
    RGBColor(230, 140, 20),
    RGBColor(40, 140, 60),
    RGBColor(30, 60, 170),
    RGBColor(120, 40, 150),
    RGBColor(90, 90, 90),
];

pub fn stability_zone(ctx: &FigureContext, id: &str) -> Result<()> {
    let o = Ocean::default();
    let depths = [500.0, 1000.0, 2000.0, 3000.0];
    let z_max = 4000.0;
    let boundary: Vec<(f64, f64)> = (0..=400)
        .map(|k| {
            let z = z_max * k as f64 / 400.0;
            (equilibrium_temperature(o.pressure(z)), z)
        })
        .filter(|p| p.0 < 40.0)
        .collect();
    let mut series = vec![Series::line(
        "CH4 hydrate phase boundary, seawater",
        boundary,
        RGBColor(0, 0, 0),
    )];
    let mut notes = Vec::new();
    for (k, &d) in depths.iter().enumerate() {
        let base = d + o.ghsz_thickness(d);
        let pts = (0..=200)
            .map(|j| {
                let z = (base + 300.0) * j as f64 / 200.0;
                (o.temperature(z, d), z)
            })
            .collect();
        series.push(Series::line(
            format!("seafloor at {d:.0} m"),
            pts,
            PALETTE[k],
        ));
        notes.push((
            o.temperature(base, d) + 0.6,
            base,
            format!("BGHZ {:.0} m bsf", base - d),
        ));
    }
    let temps = Panel {
        title: "Methane hydrate stability: phase boundary and temperature profiles".into(),
        x_label: "temperature (°C)".into(),
        y_label: "depth below sea level (m)".into(),
        x_range: (-2.0, 30.0),
        y_range: (0.0, z_max),
        series,
        notes,
        flip_y: true,
        ..Default::default()
    };
    let wd: Vec<f64> = (0..=60).map(|k| 50.0 * k as f64).collect();
    let thick: Vec<(f64, f64)> = wd.iter().map(|&d| (d, o.ghsz_thickness(d))).collect();
    // Shallowest stable water depth, to 1 m.
    let onset = (0..3000)
        .map(f64::from)
        .find(|&d| o.ghsz_thickness(d) > 0.0)
        .unwrap_or(f64::NAN);
    let mut th = Panel {
        title: format!(
            "Thickness of the gas hydrate stability zone (stable from ≈ {onset:.0} m water depth)"
        ),
        x_label: "water depth (m)".into(),
        y_label: "GHSZ thickness below seafloor (m)".into(),
        x_range: (0.0, 3000.0),
        series: vec![Series::line(
            "Dickens & Quinby-Hunt (1994), 30 K/km",
            thick.clone(),
            RGBColor(30, 60, 170),
        )],
        ..Default::default()
    };
    th.fit_y(0.05);
    line_figure(&ctx.out, id, &[temps, th])?;
    let rows: Vec<Vec<f64>> = thick
        .iter()
        .map(|&(d, t)| {
            vec![
                d,
                t,
                o.water_temperature(d),
                equilibrium_temperature(o.pressure(d)),
            ]
        })
        .collect();
    write_csv(
        &ctx.out,
        id,
        &[
            "water_depth_m",
            "ghsz_thickness_m",
            "seafloor_temperature_C",
            "equilibrium_temperature_C",
        ],
        &rows,
    )
}

/// The 2004 potential (thesis p1 §2.1): w = −A r⁻³ + B r⁻⁶ with
/// A = 4γσ²/(7π), B = Aσ³/2 (minimum at σ; the printed form swaps the sign
/// labels, as for eq. 14 of p2), force F = −dw/dr = 6B r⁻⁷ − 3A r⁻⁴, and for
/// overlap a spring with the stiffness at contact, w''(σ) = 9A/σ⁵.
pub fn potential_2004(ctx: &FigureContext, id: &str) -> Result<()> {
    let (gamma, sigma) = (0.039, 1.0);
    let a = 4.0 * gamma * sigma * sigma / (7.0 * std::f64::consts::PI);
    let b = a * sigma.powi(3) / 2.0;
    let w = |r: f64| -a / r.powi(3) + b / r.powi(6);
    let f = |r: f64| 6.0 * b / r.powi(7) - 3.0 * a / r.powi(4);
    let k = 9.0 * a / sigma.powi(5);
    let w_all = |r: f64| {
        if r >= sigma {
            w(r)
        } else {
            w(sigma) + 0.5 * k * (r - sigma).powi(2)
        }
    };
    let f_all = |r: f64| if r >= sigma { f(r) } else { k * (sigma - r) };
    let r: Vec<f64> = (0..=1100)
        .map(|j| sigma * (0.9 + 1.1 * j as f64 / 1100.0))
        .collect();
    let mark = vec![(sigma, "σ".to_string())];
    let mut pot = Panel {
        title: "2004 potential (n = 3, m = 6), γ = 0.039 J/m², σ = 1 m".into(),
        x_label: "midpoint distance r (m)".into(),
        y_label: "potential w (J/m)".into(),
        x_range: (0.9, 2.0),
        series: vec![Series::line(
            "potential (spring for r < σ)",
            r.iter().map(|&x| (x, w_all(x))).collect(),
            HYDRATE,
        )],
        marks: mark.clone(),
        ..Default::default()
    };
    pot.fit_y(0.05);
    let mut force = Panel {
        title: "Force (positive = repulsive)".into(),
        x_label: "midpoint distance r (m)".into(),
        y_label: "force (N/m)".into(),
        x_range: (0.9, 2.0),
        series: vec![Series::line(
            "Mie force + PFC spring",
            r.iter().map(|&x| (x, f_all(x))).collect(),
            PALETTE[0],
        )],
        marks: mark,
        ..Default::default()
    };
    force.fit_y(0.05);
    line_figure(&ctx.out, id, &[pot, force])?;
    let rows: Vec<Vec<f64>> = r.iter().map(|&x| vec![x, w_all(x), f_all(x)]).collect();
    write_csv(&ctx.out, id, &["r_m", "w_J_per_m", "F_N_per_m"], &rows)
}

/// Effective range and contact stiffness of the Mie potential
/// w = −A r⁻ᵃ + B r⁻ᵇ (a attractive, b repulsive exponent, b > a), scaled
/// like eqs. 12–13 to a minimum −γσ at σ: A = γσ^(a+1) b/(b−a),
/// B = (a/b) A σ^(b−a). Stiffness at contact w''(σ) = a b γ/σ. The range
/// r½ solves E(r½) = E(σ)/2 with E(x) = ∫ₓ^∞ w 2πρ dρ (eqs. 6–7).
pub fn mie_range_and_stiffness(a: i32, b: i32) -> (f64, f64) {
    let (af, bf) = (a as f64, b as f64);
    let big_a = bf / (bf - af);
    let big_b = af / bf * big_a;
    // σ = γ = 1: E(x) = 2π[−A x^(2−a)/(a−2) + B x^(2−b)/(b−2)].
    let e = |x: f64| -big_a * x.powf(2.0 - af) / (af - 2.0) + big_b * x.powf(2.0 - bf) / (bf - 2.0);
    let half = 0.5 * e(1.0);
    let (mut lo, mut hi) = (1.0, 2.0);
    while e(hi) < half {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if e(mid) < half {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    (0.5 * (lo + hi), af * bf)
}

pub fn exponent_survey(ctx: &FigureContext, id: &str) -> Result<()> {
    let mut rows = Vec::new();
    let mut all = Vec::new();
    let mut notes = Vec::new();
    for a in 3..=12 {
        for b in a + 1..=12 {
            let (r_half, k) = mie_range_and_stiffness(a, b);
            rows.push(vec![a as f64, b as f64, k, r_half]);
            all.push((k, r_half));
            if [(6, 7), (7, 8), (6, 12), (3, 4)].contains(&(a, b)) {
                notes.push((k + 2.0, r_half, format!("({a},{b})")));
            }
        }
    }
    let pick = |a: i32, b: i32| {
        let (r, k) = mie_range_and_stiffness(a, b);
        vec![(k, r)]
    };
    let mut p = Panel {
        title: "Mie potentials −A r^-a + B r^-b, a < b ≤ 12: range vs stiffness".into(),
        x_label: "stiffness at contact (γ/σ)".into(),
        y_label: "effective range r½ (σ)".into(),
        x_range: (0.0, 140.0),
        series: vec![
            Series::markers("exponent pair (a, b)", all, RGBColor(120, 120, 120)),
            Series::markers("chosen (6,7)", pick(6, 7), PALETTE[0]),
            Series::markers("alternative (7,8)", pick(7, 8), PALETTE[3]),
        ],
        notes,
        ..Default::default()
    };
    p.fit_y(0.06);
    line_figure(&ctx.out, id, &[p])?;
    write_csv(
        &ctx.out,
        id,
        &[
            "a_attractive",
            "b_repulsive",
            "stiffness_gamma_per_sigma",
            "r_half_sigma",
        ],
        &rows,
    )
}

pub fn close_packed_separation(ctx: &FigureContext, id: &str) -> Result<()> {
    let d = 1.0;
    let gap = 0.6 * d;
    let mut disks = Vec::new();
    let mut rows = Vec::new();
    // Rows r = −2..3 of a close packing; the rows r ≤ 0 are lifted by `gap`.
    let focus = (0, 0);
    let lost = [(0, 1), (-1, 1)];
    for r in -2..=3 {
        for q in -4..=4 {
            let mut c = site(q - r / 2, r, d);
            if r <= 0 {
                c.y += gap;
            }
            let fill = if (q - r / 2, r) == focus {
                RGBColor(90, 90, 90)
            } else if lost.contains(&(q - r / 2, r)) {
                RGBColor(200, 200, 200)
            } else {
                RGBColor(150, 150, 150)
            };
            rows.push(vec![c.x, c.y, d / 2.0]);
            disks.push(Disk {
                x: c.x,
                y: c.y,
                r: 0.49 * d,
                fill,
            });
        }
    }
    let f = site(focus.0, focus.1, d) + nalgebra::Vector2::new(0.0, gap);
    let segments = lost
        .iter()
        .map(|&(q, r)| {
            let t = site(q, r, d);
            Segment {
                a: (f.x, f.y),
                b: (t.x, t.y),
                color: RGBColor(0, 0, 0),
                width: 0.05,
            }
        })
        .collect();
    let plot = ScenePlot {
        rods: Vec::new(),
        scale_bar: None,
        title: "Separating a close packing: every disk loses 2 of its 6 neighbours".into(),
        bounds: (-4.5 * d, 4.5 * d, -3.2 * d, 2.8 * d),
        disks,
        dashed: vec![],
        segments,
        key: Vec::new(),
    };
    scene_figure(&ctx.out, id, 900, &plot)?;
    write_csv(&ctx.out, id, &["x_m", "y_m", "r_m"], &rows)
}

pub use crate::model::topology::child_radius_ratio;

pub fn splitting(ctx: &FigureContext, id: &str) -> Result<()> {
    // (a) parent disk and its three children, tangent to it and to each other.
    let rho = child_radius_ratio(3);
    let mut disks = vec![Disk {
        x: 0.0,
        y: 0.0,
        r: 1.0,
        fill: RGBColor(205, 205, 205),
    }];
    for k in 0..3 {
        let a = std::f64::consts::TAU * k as f64 / 3.0 + std::f64::consts::FRAC_PI_2;
        let c = 1.0 - rho;
        disks.push(Disk {
            x: c * a.cos(),
            y: c * a.sin(),
            r: rho,
            fill: HYDRATE,
        });
    }
    let plot = ScenePlot {
        rods: Vec::new(),
        scale_bar: None,
        title: format!("Splitting: parent and three children (radius ratio {rho:.4})"),
        bounds: (-1.2, 1.2, -1.2, 1.2),
        disks,
        dashed: vec![],
        segments: vec![],
        key: Vec::new(),
    };
    scene_figure(&ctx.out, &format!("{id}a"), 600, &plot)?;
    // (b) area-fill ratio (1 − n ρ²) and radius ratio vs number of children.
    let n: Vec<u32> = (1..=10).collect();
    let fill: Vec<(f64, f64)> = n
        .iter()
        .map(|&k| (k as f64, 1.0 - k as f64 * child_radius_ratio(k).powi(2)))
        .collect();
    let ratio: Vec<(f64, f64)> = n
        .iter()
        .map(|&k| (k as f64, child_radius_ratio(k)))
        .collect();
    let p = Panel {
        title: "Choosing the number of children".into(),
        x_label: "number of children".into(),
        y_label: "ratio".into(),
        x_range: (0.5, 10.5),
        y_range: (0.0, 1.05),
        series: vec![
            Series::line(
                "area fill ratio (parent − children) / parent",
                fill.clone(),
                PALETTE[0],
            ),
            Series::line("radius ratio child / parent", ratio.clone(), PALETTE[3]),
            Series::markers("", fill.clone(), PALETTE[0]),
            Series::markers("", ratio.clone(), PALETTE[3]),
        ],
        marks: vec![(3.0, "3 children (chosen)".into())],
        ..Default::default()
    };
    line_figure(&ctx.out, &format!("{id}b"), &[p])?;
    let rows: Vec<Vec<f64>> = n
        .iter()
        .map(|&k| vec![k as f64, fill[k as usize - 1].1, ratio[k as usize - 1].1])
        .collect();
    write_csv(
        &ctx.out,
        id,
        &["children", "area_fill_ratio", "radius_ratio"],
        &rows,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chosen_pair_has_stiffness_42_and_lj_is_stiffer() {
        let (r67, k67) = mie_range_and_stiffness(6, 7);
        assert_eq!(k67, 42.0);
        let (r612, k612) = mie_range_and_stiffness(6, 12);
        assert!(k612 > k67 && r612 < r67);
        assert!(r67 > 1.0 && r67 < 2.0);
    }

    #[test]
    fn area_fill_breaks_at_three_and_seven_children() {
        let fill = |n| 1.0 - n as f64 * child_radius_ratio(n).powi(2);
        // The big drops are 2 → 3 and 6 → 7; 3..6 is nearly flat.
        let drop = |n: u32| fill(n) - fill(n + 1);
        assert!(drop(2) > 0.1 && drop(6) > 0.1);
        for n in 3..6 {
            assert!(drop(n).abs() < 0.05, "n = {n}: {}", drop(n));
        }
    }
}
