//! Drawing particle scenes: filled disks, outlines and line segments (force
//! chains, force directions) in metre coordinates, to PNG and SVG alike.

use super::plot::{render, FAMILY};
use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

pub struct Disk {
    pub x: f64,
    pub y: f64,
    pub r: f64,
    pub fill: RGBColor,
}

/// Every disk of a particle set, coloured by `fill(index)`.
pub fn disks_of(p: &crate::model::Particles, fill: impl Fn(usize) -> RGBColor) -> Vec<Disk> {
    (0..p.len())
        .map(|i| Disk {
            x: p.pos[i].x,
            y: p.pos[i].y,
            r: p.radius[i],
            fill: fill(i),
        })
        .collect()
}

/// Sediment bodies (clay plates) coloured per clump, as in the thesis'
/// p3 figures; a free disk is grey. `strength` < 1 pales the colour
/// towards white (so force lines drawn over it stay readable).
pub fn body_colour(clump: Option<u32>, strength: f64) -> RGBColor {
    const BODIES: [RGBColor; 6] = [
        RGBColor(150, 80, 50),
        RGBColor(205, 170, 60),
        RGBColor(150, 150, 150),
        RGBColor(185, 110, 70),
        RGBColor(225, 205, 120),
        RGBColor(110, 110, 110),
    ];
    let c = match clump {
        Some(c) => BODIES[c as usize % BODIES.len()],
        None => RGBColor(190, 185, 175),
    };
    let pale = |v: u8| (255.0 - (255.0 - v as f64) * strength).round() as u8;
    RGBColor(pale(c.0), pale(c.1), pale(c.2))
}

/// A rod from `a` to `b` (metres) of half-width `r` (metres): a plate's
/// body between its end members, so that with its disks drawn over it
/// the plate reads as one rounded rod.
pub struct Rod {
    pub a: (f64, f64),
    pub b: (f64, f64),
    pub r: f64,
    pub fill: RGBColor,
}

/// One rod per rigid clump of `s`: between its two members farthest apart,
/// as wide as its smallest member, in its body colour.
pub fn plate_rods(s: &crate::model::Scene, strength: f64) -> Vec<Rod> {
    let p = &s.particles;
    let mut members: std::collections::BTreeMap<u32, Vec<usize>> = Default::default();
    for i in 0..p.len() {
        if let Some(c) = p.clump[i] {
            members.entry(c).or_default().push(i);
        }
    }
    members
        .into_iter()
        .filter(|(_, m)| m.len() > 1)
        .map(|(c, m)| {
            let mut far = (m[0], m[0], -1.0);
            for (k, &i) in m.iter().enumerate() {
                for &j in &m[k + 1..] {
                    let d = (p.pos[i] - p.pos[j]).norm();
                    if d > far.2 {
                        far = (i, j, d);
                    }
                }
            }
            let r = m.iter().map(|&i| p.radius[i]).fold(f64::INFINITY, f64::min);
            Rod {
                a: (p.pos[far.0].x, p.pos[far.0].y),
                b: (p.pos[far.1].x, p.pos[far.1].y),
                r,
                fill: body_colour(Some(c), strength),
            }
        })
        .collect()
}

/// A segment in metres with a width in units of the mean disk radius in
/// pixels (0 = one pixel).
pub struct Segment {
    pub a: (f64, f64),
    pub b: (f64, f64),
    pub color: RGBColor,
    pub width: f64,
}

/// Contact and bond forces as segments between the disk centres: black
/// compression, red tension, width ∝ |normal force| up to `max_width`
/// (in mean-radius pixels, see [`Segment`]). Unbonded contacts carry
/// compression only; bonds either sign.
pub fn force_segments(s: &crate::model::Scene, max_width: f64) -> Vec<Segment> {
    force_segments_where(s, max_width, |_, _| true).0
}

/// [`force_segments`] of the contacts and bonds between particles `keep`
/// accepts, with the largest force among them (N/m: the widest line).
pub fn force_segments_where(
    s: &crate::model::Scene,
    max_width: f64,
    keep: impl Fn(u32, u32) -> bool,
) -> (Vec<Segment>, f64) {
    let p = &s.particles;
    let fmax = s
        .contacts
        .pairs
        .iter()
        .filter(|k| keep(k.i, k.j))
        .map(|k| k.fn_.abs())
        .chain(
            s.bonds
                .iter()
                .filter(|b| keep(b.i, b.j))
                .map(|b| b.fn_.abs()),
        )
        .fold(0.0, f64::max)
        .max(1e-300);
    let line = |i: u32, j: u32, f: f64| {
        let (a, b) = (p.pos[i as usize], p.pos[j as usize]);
        Segment {
            a: (a.x, a.y),
            b: (b.x, b.y),
            color: if f < 0.0 {
                RGBColor(210, 30, 30)
            } else {
                RGBColor(0, 0, 0)
            },
            width: max_width * f.abs() / fmax,
        }
    };
    let mut segments: Vec<Segment> = s
        .contacts
        .pairs
        .iter()
        .filter(|k| k.fn_ > 0.0 && keep(k.i, k.j))
        .map(|k| line(k.i, k.j, k.fn_))
        .collect();
    segments.extend(
        s.bonds
            .iter()
            .filter(|b| keep(b.i, b.j))
            .map(|b| line(b.i, b.j, b.fn_)),
    );
    (segments, fmax)
}

/// (x0, x1, y0, y1) of the box of `s`: its left, right, bottom and top
/// walls.
pub fn box_bounds(s: &crate::model::Scene) -> (f64, f64, f64, f64) {
    use crate::model::walls::{BOTTOM, LEFT, RIGHT, TOP};
    let w = &s.walls.walls;
    (
        w[LEFT].position,
        w[RIGHT].position,
        w[BOTTOM].position,
        w[TOP].position,
    )
}

pub struct ScenePlot {
    pub title: String,
    /// (x0, x1, y0, y1) in metres.
    pub bounds: (f64, f64, f64, f64),
    /// Rigid bodies drawn as rods under their disks ([`plate_rods`]).
    pub rods: Vec<Rod>,
    pub disks: Vec<Disk>,
    /// Dashed outlines (x, y, r).
    pub dashed: Vec<(f64, f64, f64)>,
    pub segments: Vec<Segment>,
    /// A colour key under the frame: a swatch and a label per entry
    /// (empty = none).
    pub key: Vec<(RGBColor, String)>,
    /// A scale bar of this length (m), drawn under the frame (in a strip
    /// of its own, so it meets nothing drawn in the frame).
    pub scale_bar: Option<f64>,
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, s: &ScenePlot) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let strip_h = strip_height(s);
    let (root, strip) = if strip_h == 0 {
        (root, None)
    } else {
        let h = root.dim_in_pixel().1;
        let (frame, strip) = root.split_vertically(h - strip_h);
        (frame, Some(strip))
    };
    let (x0, x1, y0, y1) = s.bounds;
    let mut chart = ChartBuilder::on(&root)
        .caption(&s.title, (FAMILY, 18))
        .margin(10)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    let px_per_m = chart.plotting_area().dim_in_pixel().0 as f64 / (x1 - x0);
    chart
        .draw_series(s.rods.iter().map(|r| {
            let w = (2.0 * r.r * px_per_m * 0.97).round().max(1.0) as u32;
            PathElement::new(vec![r.a, r.b], r.fill.stroke_width(w))
        }))
        .map_err(err)?;
    chart
        .draw_series(s.disks.iter().map(|d| {
            Circle::new(
                (d.x, d.y),
                (d.r * px_per_m * 0.97).max(1.0) as i32,
                d.fill.filled(),
            )
        }))
        .map_err(err)?;
    for &(x, y, r) in &s.dashed {
        let n = 48;
        chart
            .draw_series((0..n).step_by(2).map(|k| {
                let a = |k: usize| std::f64::consts::TAU * k as f64 / n as f64;
                PathElement::new(
                    vec![
                        (x + r * a(k).cos(), y + r * a(k).sin()),
                        (x + r * a(k + 1).cos(), y + r * a(k + 1).sin()),
                    ],
                    BLACK.stroke_width(1),
                )
            }))
            .map_err(err)?;
    }
    let r_px = s.disks.iter().map(|d| d.r).sum::<f64>() / s.disks.len().max(1) as f64 * px_per_m;
    chart
        .draw_series(s.segments.iter().map(|g| {
            let w = (g.width * r_px).round().max(1.0) as u32;
            PathElement::new(vec![g.a, g.b], g.color.stroke_width(w))
        }))
        .map_err(err)?;
    if let Some(strip) = strip {
        // Over whatever disks reach past the frame's bottom edge.
        strip.fill(&WHITE).map_err(err)?;
        draw_key(&strip, &s.key).map_err(err)?;
        if let Some(bar) = s.scale_bar {
            let y = if s.key.is_empty() {
                17
            } else {
                KEY_STRIP as i32 + 17
            };
            // The frame's left edge in the root area (the chart's margin).
            let x0 = chart.plotting_area().get_base_pixel().0 - root.get_base_pixel().0;
            let len = (bar * px_per_m).round() as i32;
            strip
                .draw(&PathElement::new(
                    vec![(x0, y), (x0 + len, y)],
                    BLACK.stroke_width(5),
                ))
                .map_err(err)?;
            let font = (FAMILY, 16).into_font().color(&BLACK);
            strip
                .draw(&Text::new(
                    format!("{} µm", super::plot::tidy(bar * 1e6)),
                    (x0 + len + 12, y - 8),
                    font,
                ))
                .map_err(err)?;
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Height of the key strip under the frame, px.
const KEY_STRIP: u32 = 34;

/// The strips under the frame: the key's and the scale bar's, px.
fn strip_height(s: &ScenePlot) -> u32 {
    KEY_STRIP * (!s.key.is_empty() as u32 + s.scale_bar.is_some() as u32)
}

/// The colour key in a strip under the frame (it hides no data): a swatch
/// and a label per entry, left to right.
fn draw_key<DB: DrawingBackend>(
    strip: &DrawingArea<DB, Shift>,
    key: &[(RGBColor, String)],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut x = 12;
    for (c, label) in key {
        strip.draw(&Rectangle::new([(x, 9), (x + 18, 25)], c.filled()))?;
        strip.draw(&Rectangle::new(
            [(x, 9), (x + 18, 25)],
            BLACK.stroke_width(1),
        ))?;
        let font = (FAMILY, 16).into_font().color(&BLACK);
        strip.draw(&Text::new(label.clone(), (x + 24, 9), font))?;
        // ≈ 7 px per character at 16 px.
        x += 24 + (label.chars().count() as f64 * 7.2) as i32 + 20;
    }
    Ok(())
}

/// Write `<id>.png` and `<id>.svg`; `width` in pixels, height from the bounds.
pub fn scene_figure(out: &Path, id: &str, width: u32, s: &ScenePlot) -> Result<()> {
    let (x0, x1, y0, y1) = s.bounds;
    let h = ((width as f64 * (y1 - y0) / (x1 - x0)) as u32 + 40).clamp(200, 2 * width)
        + strip_height(s);
    render(out, id, (width, h), |r| draw(r, s), |r| draw(r, s))
}
