//! Early and late hydrate growth in the virtual oedometer (thesis p1
//! §2.2.2, pipeline `oedometer_thesis.toml`): p1-f6 (the sample after
//! late growth), p1-f7 (void ratio vs vertical stress), p1-f8 (deviatoric
//! vs mean stress), p1-principal (the major principal stress direction
//! along both paths), each with the thesis' claims measured in its CSV.
//!
//! Paths: the wall stresses and the void ratio from every telemetry record
//! of the stages of a branch (smoothed over a few records: the agitated
//! hydrate makes the wall stresses noisy), the Love–Weber tensor of the
//! contacts and bonds at every checkpoint. The void ratio is the
//! sediment's, e = (box − grains) / grains: hydrate fills pore space.
//!
//! Where the thesis ran one sample, `make figures-sweep` (`p1-seeds`)
//! runs the packing and growth seeds 1 … 5 and reports each claim's mean
//! and spread, and tests each claim on a paired number (`p1-seeds-claims.csv`).

use super::claims::Side;
use super::plot::{line_figure, write_csv, write_table, Panel, Series};
use super::scene_plot::{box_bounds, disks_of, force_segments_where, scene_figure, ScenePlot};
use super::shells::HYDRATE;
use super::FigureContext;
use crate::analysis::statistics::{mean_ci95, mean_sample_sd, moving_average};
use crate::analysis::stress::contact_stress;
use crate::model::{Role, Scene};
use crate::pipeline::spec::Override;
use crate::pipeline::{PipelineSpec, Scale, StageResult};
use crate::stages::grow::{GrowthRecord, TOPIC as GROWTH};
use crate::telemetry::{read_records, read_scalars};
use anyhow::{Context, Result};
use plotters::style::RGBColor;
use std::f64::consts::PI;

const PIPELINE: &str = "oedometer_thesis.toml";
const SMOOTH: usize = 25;
const EARLY: RGBColor = RGBColor(200, 60, 30);
const LATE: RGBColor = RGBColor(30, 80, 180);
const REFERENCE: RGBColor = RGBColor(120, 120, 120);

#[derive(Clone, Copy, PartialEq, Eq)]
enum Branch {
    Early,
    Late,
    Reference,
}

impl Branch {
    const ALL: [Branch; 3] = [Branch::Early, Branch::Late, Branch::Reference];
    fn name(self) -> &'static str {
        match self {
            Branch::Early => "early (grow at 1 kPa, then load)",
            Branch::Late => "late (load, then grow at 160 kPa)",
            Branch::Reference => "reference (load, no hydrate)",
        }
    }
    fn colour(self) -> RGBColor {
        match self {
            Branch::Early => EARLY,
            Branch::Late => LATE,
            Branch::Reference => REFERENCE,
        }
    }
    /// The stage labels of the branch from the settled sample on.
    fn labels(self, spec: &PipelineSpec) -> Vec<String> {
        let last = match self {
            Branch::Early => "early_load_5",
            Branch::Late => "late_grow_4",
            Branch::Reference => "reference_load_5",
        };
        let mut at = spec.stages.iter().position(|s| s.label == last);
        let mut out = Vec::new();
        while let Some(i) = at {
            out.push(spec.stages[i].label.clone());
            if spec.stages[i].label == "settle" {
                break;
            }
            at = spec.input_of(i);
        }
        out.reverse();
        out
    }
}

/// One state along a path.
#[derive(Clone, Copy, Default)]
struct Point {
    sv: f64,
    sh: f64,
    e: f64,
}

impl Point {
    fn q(&self) -> f64 {
        self.sv - self.sh
    }
    fn p(&self) -> f64 {
        0.5 * (self.sv + self.sh)
    }
}

/// A checkpoint along a path: walls, Love–Weber principal direction.
#[derive(Clone)]
struct Station {
    label: String,
    walls: Point,
    /// Major principal stress angle from vertical, degrees in (−90, 90].
    angle_from_vertical: f64,
    /// (σ1 − σ3) / (σ1 + σ3) of the contact tensor.
    anisotropy: f64,
    /// The contact (Love–Weber) tensor, Pa: xx, yy, xy.
    contact: [f64; 3],
    hydrate_fraction: f64,
}

struct Path {
    branch: Branch,
    /// Smoothed telemetry path.
    curve: Vec<Point>,
    /// The curve's point at the end of each stage (the settled sample's
    /// own walls for the start): the markers, on the line they mark.
    marks: Vec<Point>,
    stations: Vec<Station>,
    final_scene: Scene,
}

fn grain_area(s: &Scene) -> f64 {
    let p = &s.particles;
    (0..p.len())
        .filter(|&i| s.role_of(i) != Role::Hydrate)
        .map(|i| PI * p.radius[i] * p.radius[i])
        .sum()
}

fn void_ratio(s: &Scene) -> f64 {
    let g = grain_area(s);
    (s.box_area() - g) / g
}

/// Angle of the major principal axis of a compression-positive tensor
/// from vertical, and (σ1 − σ3)/(σ1 + σ3).
pub fn principal(s: nalgebra::Matrix2<f64>) -> (f64, f64) {
    let (xx, yy, xy) = (s[(0, 0)], s[(1, 1)], s[(0, 1)]);
    let mean = 0.5 * (xx + yy);
    let r = (0.25 * (xx - yy).powi(2) + xy * xy).sqrt();
    // Major axis angle from +x: ½ atan2(2 xy, xx − yy).
    let from_x = 0.5 * (2.0 * xy).atan2(xx - yy).to_degrees();
    let mut v = from_x - 90.0;
    if v <= -90.0 {
        v += 180.0;
    }
    (v, if mean > 0.0 { r / mean } else { 0.0 })
}

fn station(label: &str, s: &Scene) -> Station {
    let sum = crate::analysis::Summary::of(s);
    let lw = contact_stress(s);
    let (angle, anisotropy) = principal(lw);
    Station {
        label: label.to_string(),
        walls: Point {
            sv: sum.wall_stress[2],
            sh: sum.wall_stress[0],
            e: void_ratio(s),
        },
        angle_from_vertical: angle,
        anisotropy,
        contact: [lw[(0, 0)], lw[(1, 1)], lw[(0, 1)]],
        // + 0.0: an empty sum is −0.0, which the CSV would print as such.
        hydrate_fraction: crate::stages::grow::hydrate_area(s) / s.box_area() + 0.0,
    }
}

fn read_path(
    ctx: &FigureContext,
    results: &[StageResult],
    spec: &PipelineSpec,
    b: Branch,
) -> Result<Path> {
    let cache = ctx.cache();
    let mut curve = Vec::new();
    let mut marks = Vec::new();
    let mut stations = Vec::new();
    let mut last = None;
    for label in b.labels(spec) {
        let id = FigureContext::stage_id(results, &label)?;
        let s = cache.load(&id)?.scene;
        stations.push(station(&label, &s));
        if label == "settle" {
            // The path starts at the settled sample (its own loading from
            // the loose packing is not part of either history).
            marks.push(stations.last().expect("just pushed").walls);
            last = Some(s);
            continue;
        }
        let grains = grain_area(&s);
        let tel = cache.telemetry(&id)?;
        let scalars = read_scalars(&tel)?;
        // Hydrate area per record: the growth channel during growth, else
        // the (unchanging) amount of the checkpoint.
        let grows = spec
            .stages
            .iter()
            .any(|st| st.label == label && st.params.kind() == "grow");
        let hydrate: Vec<f64> = if grows {
            read_records::<GrowthRecord>(&tel, GROWTH)?
                .iter()
                .map(|r| r.hydrate_area)
                .collect()
        } else {
            vec![crate::stages::grow::hydrate_area(&s); scalars.len()]
        };
        let pts: Vec<Point> = scalars
            .iter()
            .zip(&hydrate)
            .map(|(r, h)| {
                let box_area = (grains + h) / (1.0 - r.porosity);
                Point {
                    sv: 0.5 * (r.stress_top + r.stress_bottom),
                    sh: 0.5 * (r.stress_left + r.stress_right),
                    e: (box_area - grains) / grains,
                }
            })
            .collect();
        let smooth = |f: &dyn Fn(&Point) -> f64| {
            let v: Vec<f64> = pts.iter().map(f).collect();
            moving_average(&v, SMOOTH.min(v.len().max(1)))
        };
        let (sv, sh, e) = (smooth(&|p| p.sv), smooth(&|p| p.sh), smooth(&|p| p.e));
        // At most 300 points a stage in the figure and CSV.
        let every = (sv.len() / 300).max(1);
        for k in (0..sv.len()).step_by(every) {
            curve.push(Point {
                sv: sv[k],
                sh: sh[k],
                e: e[k],
            });
        }
        if let Some(&end) = curve.last() {
            marks.push(end);
        }
        last = Some(s);
    }
    Ok(Path {
        branch: b,
        curve,
        marks,
        stations,
        final_scene: last.context("empty branch")?,
    })
}

fn paths_for(ctx: &FigureContext, sets: &[String]) -> Result<Vec<Path>> {
    let spec = PipelineSpec::load(&ctx.pipelines.join(PIPELINE), ctx.scale, &[])?;
    let results = ctx.pipeline_with(PIPELINE, sets)?;
    Branch::ALL
        .iter()
        .map(|&b| read_path(ctx, &results, &spec, b))
        .collect()
}

fn paths(ctx: &FigureContext) -> Result<Vec<Path>> {
    paths_for(ctx, &[])
}

/// The thesis' claims of one sample, in numbers.
#[derive(Clone, Copy, Debug)]
struct Claims {
    /// Void ratio rise during early growth and during late growth.
    de_early_growth: f64,
    de_late_growth: f64,
    /// Void-ratio change in the first load step (1 → 10 kPa), early
    /// branch and reference (the collapse).
    de_first_load_early: f64,
    de_first_load_reference: f64,
    /// Void-ratio change over the whole loading 1 → 160 kPa.
    de_loading_early: f64,
    de_loading_reference: f64,
    /// Final void ratios.
    e_final_early: f64,
    e_final_late: f64,
    e_final_reference: f64,
    /// σv − σh (walls) at the end of loading: reference, early; late
    /// before and after its growth.
    q_final_reference: f64,
    q_final_early: f64,
    q_late_before_growth: f64,
    q_late_after_growth: f64,
    /// Final major principal stress angle from vertical (Love–Weber).
    angle_final_early: f64,
    angle_final_late: f64,
    angle_final_reference: f64,
}

fn st<'a>(p: &'a Path, label: &str) -> &'a Station {
    p.stations
        .iter()
        .find(|s| s.label == label)
        .expect("station on its branch")
}

fn claims(paths: &[Path]) -> Claims {
    let (e, l, r) = (&paths[0], &paths[1], &paths[2]);
    Claims {
        de_early_growth: st(e, "early_relax").walls.e - st(e, "nucleate").walls.e,
        de_late_growth: st(l, "late_grow_4").walls.e - st(l, "late_load_5").walls.e,
        de_first_load_early: st(e, "early_load_1").walls.e - st(e, "early_relax").walls.e,
        de_first_load_reference: st(r, "reference_load_1").walls.e - st(r, "settle").walls.e,
        de_loading_early: st(e, "early_load_5").walls.e - st(e, "early_relax").walls.e,
        de_loading_reference: st(r, "reference_load_5").walls.e - st(r, "settle").walls.e,
        e_final_early: st(e, "early_load_5").walls.e,
        e_final_late: st(l, "late_grow_4").walls.e,
        e_final_reference: st(r, "reference_load_5").walls.e,
        q_final_reference: st(r, "reference_load_5").walls.q(),
        q_final_early: st(e, "early_load_5").walls.q(),
        q_late_before_growth: st(l, "late_load_5").walls.q(),
        q_late_after_growth: st(l, "late_grow_4").walls.q(),
        angle_final_early: st(e, "early_load_5").angle_from_vertical,
        angle_final_late: st(l, "late_grow_4").angle_from_vertical,
        angle_final_reference: st(r, "reference_load_5").angle_from_vertical,
    }
}

impl Claims {
    /// (claim, quantity, value) rows.
    fn rows(&self) -> Vec<(&'static str, &'static str, f64)> {
        vec![
            (
                "growth raises the void ratio",
                "Δe during early growth (1 kPa)",
                self.de_early_growth,
            ),
            (
                "growth raises the void ratio",
                "Δe during late growth (160 kPa)",
                self.de_late_growth,
            ),
            (
                "early growth: consolidation starts with a collapse",
                "Δe of the first load step 1→10 kPa, early",
                self.de_first_load_early,
            ),
            (
                "early growth: consolidation starts with a collapse",
                "Δe of the first load step 1→10 kPa, reference",
                self.de_first_load_reference,
            ),
            (
                "early growth: consolidation starts with a collapse",
                "Δe of the loading 1→160 kPa, early",
                self.de_loading_early,
            ),
            (
                "early growth: consolidation starts with a collapse",
                "Δe of the loading 1→160 kPa, reference",
                self.de_loading_reference,
            ),
            (
                "both end near the same point",
                "final e, early",
                self.e_final_early,
            ),
            (
                "both end near the same point",
                "final e, late",
                self.e_final_late,
            ),
            (
                "both end near the same point",
                "final e, early − late",
                self.e_final_early - self.e_final_late,
            ),
            (
                "both end near the same point",
                "final e, reference",
                self.e_final_reference,
            ),
            (
                "early hydrate stops deviatoric stress building up",
                "σv − σh at 160 kPa, reference (Pa)",
                self.q_final_reference,
            ),
            (
                "early hydrate stops deviatoric stress building up",
                "σv − σh at 160 kPa, early (Pa)",
                self.q_final_early,
            ),
            (
                "late growth reverses it",
                "σv − σh before late growth (Pa)",
                self.q_late_before_growth,
            ),
            (
                "late growth reverses it",
                "σv − σh after late growth (Pa)",
                self.q_late_after_growth,
            ),
            (
                "final major principal stress direction differs",
                "tilt from vertical, early (°)",
                self.angle_final_early.abs(),
            ),
            (
                "final major principal stress direction differs",
                "tilt from vertical, late (°)",
                self.angle_final_late.abs(),
            ),
            (
                "final major principal stress direction differs",
                "tilt from vertical, reference (°)",
                self.angle_final_reference.abs(),
            ),
        ]
    }
}

fn write_claims(ctx: &FigureContext, id: &str, c: &Claims) -> Result<()> {
    let rows: Vec<Vec<String>> = c
        .rows()
        .into_iter()
        .map(|(claim, q, v)| vec![claim.to_string(), q.to_string(), format!("{v:.6e}")])
        .collect();
    write_table(
        &ctx.out,
        &format!("{id}-claims"),
        &["thesis claim", "measured quantity", "value"],
        &rows,
    )
}

/// p1-f6: the oedometer after late growth — grains grey, hydrate blue,
/// contact forces black (width ∝ force).
pub fn sample(ctx: &FigureContext, id: &str) -> Result<()> {
    let ps = paths(ctx)?;
    let s = &ps[1].final_scene;
    let p = &s.particles;
    let grain = RGBColor(200, 195, 185);
    let disks = disks_of(p, |i| {
        if s.role_of(i) == Role::Hydrate {
            HYDRATE
        } else {
            grain
        }
    });
    // Only the grains' own contacts: the hydrate's many small contacts
    // drew fans that hid it.
    let is_grain = |i: u32| s.role_of(i as usize) != Role::Hydrate;
    let (segments, fmax) = force_segments_where(s, 0.5, |i, j| is_grain(i) && is_grain(j));
    let last = ps[1].stations.last().expect("station");
    let plot = ScenePlot {
        rods: Vec::new(),
        scale_bar: None,
        title: format!(
            "late growth: hydrate (blue) {:.1} % of the cell at σv = {:.0} kPa, e = {:.3}; cell {:.2} mm wide",
            100.0 * last.hydrate_fraction,
            last.walls.sv / 1e3,
            last.walls.e,
            s.walls.width() * 1e3
        ),
        bounds: box_bounds(s),
        disks,
        dashed: vec![],
        segments,
        key: vec![
            (grain, "grain".into()),
            (HYDRATE, "hydrate".into()),
            (
                RGBColor(0, 0, 0),
                format!(
                    "grain–grain contact force: line width ∝ force, widest {:.2} N/m",
                    fmax
                ),
            ),
        ],
    };
    scene_figure(&ctx.out, id, 900, &plot)?;
    write_csv(
        &ctx.out,
        id,
        &[
            "grains",
            "hydrate_disks",
            "hydrate_fraction",
            "sigma_v_Pa",
            "sigma_h_Pa",
            "void_ratio",
        ],
        &[vec![
            s.has_role(Role::Hydrate).iter().filter(|h| !**h).count() as f64,
            s.has_role(Role::Hydrate).iter().filter(|h| **h).count() as f64,
            last.hydrate_fraction,
            last.walls.sv,
            last.walls.sh,
            last.walls.e,
        ]],
    )
}

fn curve_rows(ps: &[Path]) -> Vec<Vec<f64>> {
    let mut rows = Vec::new();
    for (k, p) in ps.iter().enumerate() {
        for c in &p.curve {
            rows.push(vec![k as f64, c.sv, c.sh, c.e, c.q(), c.p()]);
        }
    }
    rows
}

const CURVE_HEADER: [&str; 6] = [
    "branch (0 early; 1 late; 2 reference)",
    "sigma_v_Pa",
    "sigma_h_Pa",
    "void_ratio",
    "q_Pa (sigma_v - sigma_h)",
    "p_Pa ((sigma_v + sigma_h)/2)",
];

/// Each path as a line (its smoothed telemetry) with the end of each
/// stage as a marker on it, in the coordinates `xy` of a state.
fn path_series(ps: &[Path], xy: impl Fn(&Point) -> (f64, f64)) -> Vec<Series> {
    let mut series = Vec::new();
    for p in ps {
        series.push(Series::line(
            p.branch.name(),
            p.curve.iter().map(&xy).collect(),
            p.branch.colour(),
        ));
        series.push(Series::markers(
            "",
            p.marks.iter().map(&xy).collect(),
            p.branch.colour(),
        ));
    }
    series
}

/// p1-f7: void ratio vs vertical stress along both paths and the
/// reference; checkpoints as markers.
pub fn void_ratio_path(ctx: &FigureContext, id: &str) -> Result<()> {
    let ps = paths(ctx)?;
    let c = claims(&ps);
    let series = path_series(&ps, |c| (c.sv / 1e3, c.e));
    let mut panel = Panel {
        title: format!(
            "void ratio of the sediment: Δe growth early {:+.3}, late {:+.3}; final e early − late {:+.3}",
            c.de_early_growth,
            c.de_late_growth,
            c.e_final_early - c.e_final_late
        ),
        x_label: "vertical stress σv (kPa, walls)".into(),
        y_label: "void ratio e = (cell − grains)/grains (–)".into(),
        x_range: (
            0.8 * ps
                .iter()
                .flat_map(|p| p.curve.iter().map(|c| c.sv / 1e3))
                .fold(10.0, f64::min)
                .max(1.0),
            250.0,
        ),
        series,
        log_x: true,
        ..Panel::default()
    };
    panel.fit_y(0.08);
    line_figure(&ctx.out, id, &[panel])?;
    write_csv(&ctx.out, id, &CURVE_HEADER, &curve_rows(&ps))?;
    write_claims(ctx, id, &c)
}

/// p1-f8: deviatoric (σv − σh) vs mean stress along both paths.
pub fn stress_path(ctx: &FigureContext, id: &str) -> Result<()> {
    let ps = paths(ctx)?;
    let c = claims(&ps);
    let series = path_series(&ps, |c| (c.p() / 1e3, c.q() / 1e3));
    let mut panel = Panel {
        title: format!(
            "σv − σh at 160 kPa: reference {:.1}, early {:.1} kPa; late {:.1} → {:.1} kPa by its growth",
            c.q_final_reference / 1e3,
            c.q_final_early / 1e3,
            c.q_late_before_growth / 1e3,
            c.q_late_after_growth / 1e3
        ),
        x_label: "mean stress (σv + σh)/2 (kPa, walls)".into(),
        y_label: "deviatoric stress σv − σh (kPa, walls)".into(),
        x_range: (0.0, 200.0),
        series,
        ..Panel::default()
    };
    panel.fit_y(0.08);
    // Headroom above the paths for the legend (the loaded branches end
    // in the top right corner).
    panel.y_range.1 += 0.3 * (panel.y_range.1 - panel.y_range.0);
    line_figure(&ctx.out, id, &[panel])?;
    write_csv(&ctx.out, id, &CURVE_HEADER, &curve_rows(&ps))?;
    write_claims(ctx, id, &c)
}

/// p1-principal: the major principal stress direction (Love–Weber, from
/// vertical) at every checkpoint of both paths, and the anisotropy.
pub fn principal_direction(ctx: &FigureContext, id: &str) -> Result<()> {
    let ps = paths(ctx)?;
    let c = claims(&ps);
    let mut angle = Vec::new();
    let mut aniso = Vec::new();
    let mut rows = Vec::new();
    for (k, p) in ps.iter().enumerate() {
        // Along the path by vertical stress: a growth at one stress is a
        // vertical run of markers at that stress.
        let at = |f: &dyn Fn(&Station) -> f64| -> Vec<(f64, f64)> {
            p.stations
                .iter()
                .map(|s| (s.walls.sv / 1e3, f(s)))
                .collect()
        };
        let tilt = at(&|s| s.angle_from_vertical.abs());
        angle.push(Series::line(
            p.branch.name(),
            tilt.clone(),
            p.branch.colour(),
        ));
        angle.push(Series::markers("", tilt, p.branch.colour()));
        let an = at(&|s| s.anisotropy);
        aniso.push(Series::line(p.branch.name(), an.clone(), p.branch.colour()));
        aniso.push(Series::markers("", an, p.branch.colour()));
        for (i, s) in p.stations.iter().enumerate() {
            rows.push(vec![
                k as f64,
                i as f64,
                s.walls.sv,
                s.walls.sh,
                s.hydrate_fraction,
                s.angle_from_vertical,
                s.anisotropy,
                s.contact[0],
                s.contact[1],
                s.contact[2],
            ]);
        }
    }
    let sv: Vec<f64> = ps
        .iter()
        .flat_map(|p| p.stations.iter().map(|s| s.walls.sv / 1e3))
        .collect();
    let x_range = (
        0.7 * sv.iter().cloned().fold(f64::INFINITY, f64::min).max(1.0),
        1.4 * sv.iter().cloned().fold(1.0, f64::max),
    );
    let a = Panel {
        title: format!(
            "(a) tilt of the major principal stress from vertical: final early {:.0}°, late {:.0}°, reference {:.0}°",
            c.angle_final_early.abs(),
            c.angle_final_late.abs(),
            c.angle_final_reference.abs()
        ),
        x_label: "vertical stress σv at the checkpoint (kPa, walls; a growth is a run at one stress)".into(),
        y_label: "tilt from vertical (°; 0 vertical, 90 horizontal)".into(),
        x_range,
        // Headroom above 90° for the legend (the tilt reaches 90 at both ends).
        y_range: (0.0, 135.0),
        series: angle,
        log_x: true,
        ..Panel::default()
    };
    let mut b = Panel {
        title: "(b) stress anisotropy of the contact tensor".into(),
        x_label: "vertical stress σv at the checkpoint (kPa, walls)".into(),
        y_label: "(σ1 − σ3)/(σ1 + σ3) (–)".into(),
        x_range,
        series: aniso,
        log_x: true,
        ..Panel::default()
    };
    b.fit_y(0.1);
    // Headroom for the legend above the data.
    b.y_range.1 += 0.5 * (b.y_range.1 - b.y_range.0);
    line_figure(&ctx.out, id, &[a, b])?;
    write_csv(
        &ctx.out,
        id,
        &[
            "branch (0 early; 1 late; 2 reference)",
            "checkpoint",
            "sigma_v_Pa",
            "sigma_h_Pa",
            "hydrate_fraction",
            "major_principal_angle_from_vertical_deg",
            "anisotropy",
            "contact_sxx_Pa",
            "contact_syy_Pa",
            "contact_sxy_Pa",
        ],
        &rows,
    )?;
    write_claims(ctx, id, &c)
}

pub const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

/// The hydrate resolution p1-seeds runs at, d = r_min / r_max: five
/// seeds at the file's d = 15 cost about five hours of this machine's two
/// cores, so the seeds run at a coarser d and p1-resolution shows, for
/// seed 1, how far each claim's number moves from this d to 15.
pub const SEEDS_RESOLUTION: f64 = 5.0;

/// p1-seeds (`make figures-sweep`): every claim over packing and growth
/// seeds 1 … 5 at r_max = r_min / [`SEEDS_RESOLUTION`] — mean, standard
/// deviation, 95 % interval of the mean.
pub fn seeds(ctx: &FigureContext, id: &str) -> Result<()> {
    let path = ctx.pipelines.join(PIPELINE);
    let file_spec = PipelineSpec::load(&path, ctx.scale, &[])?;
    let resolution = match ctx.scale {
        Scale::Full => resolution_sets(&file_spec, SEEDS_RESOLUTION),
        // Smoke disks are already coarse: the smoke run keeps the file's.
        Scale::Smoke => Vec::new(),
    };
    let overrides = resolution
        .iter()
        .map(|s| Override::parse(s))
        .collect::<Result<Vec<_>>>()?;
    let spec = PipelineSpec::load(&path, ctx.scale, &overrides)?;
    let grows: Vec<String> = spec
        .stages
        .iter()
        .filter(|s| s.params.kind() == "grow")
        .map(|s| s.label.clone())
        .collect();
    let members: Vec<Vec<String>> = SEEDS
        .iter()
        .map(|&s| {
            let mut v = resolution.clone();
            v.push(format!("prepare.seed={}", 2006 + s));
            v.extend(grows.iter().map(|g| format!("{g}.seed={s}")));
            v
        })
        .collect();
    ctx.pipelines_with(PIPELINE, &members)?;
    let all: Vec<Claims> = members
        .iter()
        .map(|m| paths_for(ctx, m).map(|p| claims(&p)))
        .collect::<Result<_>>()?;
    let mut rows = Vec::new();
    for (k, (claim, q, _)) in all[0].rows().into_iter().enumerate() {
        let v: Vec<f64> = all.iter().map(|c| c.rows()[k].2).collect();
        let (m, sd) = mean_sample_sd(&v);
        let (_, half) = mean_ci95(&v);
        let mut r = vec![claim.to_string(), q.to_string()];
        r.extend(v.iter().map(|x| format!("{x:.4e}")));
        r.extend([
            format!("{m:.4e}"),
            format!("{sd:.4e}"),
            format!("{:.4e}", m - half),
            format!("{:.4e}", m + half),
        ]);
        rows.push(r);
    }
    let mut header = vec!["thesis claim".to_string(), "measured quantity".to_string()];
    header.extend(SEEDS.iter().map(|s| format!("seed {s}")));
    header.extend(["mean", "sd", "mean_lo95", "mean_hi95"].map(String::from));
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    write_table(&ctx.out, id, &h, &rows)?;
    write_verdicts(ctx, id, &spec, &all)?;
    line_figure(&ctx.out, id, &seed_panels(&all))
}

/// "Nearly the same point" (p1 §2.2.2) read as final void ratios within
/// this of each other.
pub const SAME_POINT: f64 = 0.01;

/// One thesis claim as a test on a per-seed number: the claim holds where
/// the number's 95 % interval lies wholly on the claimed side (above
/// `above`, below `below`, or inside ±`within`), does not hold where it
/// lies wholly on the other, and is not resolved at n otherwise.
struct Verdict {
    claim: &'static str,
    quantity: &'static str,
    value: fn(&Claims) -> f64,
    test: Side,
}

const VERDICTS: [Verdict; 8] = [
    Verdict {
        claim: "\"Growing gas hydrate extends the pore space and lets the void ratio rise\" (p1 §2.2.2)",
        quantity: "Δe during early growth (1 kPa)",
        value: |c| c.de_early_growth,
        test: Side::Above(0.0),
    },
    Verdict {
        claim: "\"Growing gas hydrate extends the pore space and lets the void ratio rise\" (p1 §2.2.2)",
        quantity: "Δe during late growth (160 kPa)",
        value: |c| c.de_late_growth,
        test: Side::Above(0.0),
    },
    Verdict {
        claim: "\"Without much vertical stress the rise of void ratio is much higher\" (p1 §2.2.2)",
        quantity: "paired Δe early growth − Δe late growth",
        value: |c| c.de_early_growth - c.de_late_growth,
        test: Side::Above(0.0),
    },
    Verdict {
        claim: "\"the consolidation starts with a collapse\" (p1 §2.2.2, fig. 7 to point c)",
        quantity: "paired Δe of the first load step 1→10 kPa, early − reference",
        value: |c| c.de_first_load_early - c.de_first_load_reference,
        test: Side::Below(0.0),
    },
    Verdict {
        claim: "\"graphs of the two experiments end nearly at the same point\" (p1 §2.2.2; nearly: within 0.01)",
        quantity: "paired final e, early − late",
        value: |c| c.e_final_early - c.e_final_late,
        test: Side::Within(SAME_POINT),
    },
    Verdict {
        claim: "\"deviatoric stress which is generated by the consolidation ... is reversed by the growth of gas hydrate\" (p1 §2.2.2, fig. 8)",
        quantity: "paired σv − σh after − before late growth (Pa)",
        value: |c| c.q_late_after_growth - c.q_late_before_growth,
        test: Side::Below(0.0),
    },
    Verdict {
        claim: "\"In the case of the early growing gas hydrate deviatoric strain can not build up\" (p1 §2.2.2, fig. 8)",
        quantity: "paired σv − σh at 160 kPa, early − reference (Pa)",
        value: |c| c.q_final_early - c.q_final_reference,
        test: Side::Below(0.0),
    },
    Verdict {
        claim: "\"The main difference between early and late growth lies in the final orientation of the main principal stress direction\" (thesis summary)",
        quantity: "paired |tilt| from vertical, late − early (°)",
        value: |c| c.angle_final_late.abs() - c.angle_final_early.abs(),
        test: Side::Above(0.0),
    },
];

/// The hydrate resolution a study ran at, for its claims table: the
/// first grow stage's maximum radius against the grains' smallest.
fn resolution_text(spec: &PipelineSpec) -> String {
    let r_min = super::prepared_r_min(spec);
    let grow = spec.stages.iter().find_map(|s| match &s.params {
        crate::registry::StageParams::Grow(g) => Some(g),
        _ => None,
    });
    match (
        r_min,
        grow.and_then(|g| g.max_radius.map(|r| (r, g.mass_scale))),
    ) {
        (Some(r_min), Some((r, m))) => format!("r_max = r_min/{:.3}, mass scale {m}", r_min / r),
        _ => "r_max from split_ratio".into(),
    }
}

/// `<id>-claims.csv`: each thesis claim, the paired number testing it per
/// seed, its mean and 95 % interval, the verdict and the resolution.
fn write_verdicts(
    ctx: &FigureContext,
    id: &str,
    spec: &PipelineSpec,
    all: &[Claims],
) -> Result<()> {
    let resolution = resolution_text(spec);
    let rows: Vec<Vec<String>> = VERDICTS
        .iter()
        .map(|v| {
            let x: Vec<f64> = all.iter().map(v.value).collect();
            let (m, half) = mean_ci95(&x);
            let mut r = vec![v.claim.to_string(), v.quantity.to_string(), v.test.text()];
            r.extend(x.iter().map(|y| format!("{y:.4e}")));
            r.extend([
                format!("{m:.4e}"),
                format!("{:.4e}", m - half),
                format!("{:.4e}", m + half),
                v.test.verdict(m - half, m + half, x.len()),
                resolution.clone(),
            ]);
            r
        })
        .collect();
    let mut header = vec![
        "thesis claim".to_string(),
        "tested by".to_string(),
        "claimed".to_string(),
    ];
    header.extend(SEEDS.iter().map(|s| format!("seed {s}")));
    header.extend(["mean", "mean_lo95", "mean_hi95", "verdict", "resolution"].map(String::from));
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    write_table(&ctx.out, &format!("{id}-claims"), &h, &rows)
}

/// p1-resolution's hydrate sizes: r_max = r_min / d of the grains.
/// d = 15 is the study as `make figures` runs it (its overrides are the
/// file's own values, so it shares the cache).
pub const RESOLUTIONS: [f64; 3] = [5.0, 10.0, 15.0];

/// The mass scale at r_max = r_min / d: (d / 7.5)³, at least 1 — the
/// file's 8 at d = 15, where perf-pareto-growth found M = 27 and 8 to
/// differ by +0.0017 ± 0.0010 in the void-ratio rise (README, Growth at
/// resolution), and the hydrate's own density from d = 7.5 down.
fn resolution_mass_scale(d: f64) -> f64 {
    (d / 7.5).powi(3).max(1.0)
}

/// The overrides of one resolution: every grow stage's maximum radius and
/// mass scale.
fn resolution_sets(spec: &PipelineSpec, d: f64) -> Vec<String> {
    let r_min = super::prepared_r_min(spec).expect("the study prepares its sample");
    let mass = resolution_mass_scale(d);
    spec.stages
        .iter()
        .filter(|s| s.params.kind() == "grow")
        .flat_map(|s| {
            [
                format!("{}.max_radius={:e}", s.label, r_min / d),
                format!("{}.mass_scale={mass:e}", s.label),
            ]
        })
        .collect()
}

/// p1-resolution (`make figures-sweep`): every claim of the study (one
/// seed) at hydrate disks of r_min/5, /10 and /15 — does a claim's number
/// settle as the hydrate is resolved? CSV: claim, quantity, value per
/// resolution.
pub fn resolution(ctx: &FigureContext, id: &str) -> Result<()> {
    let spec = PipelineSpec::load(&ctx.pipelines.join(PIPELINE), ctx.scale, &[])?;
    let members: Vec<Vec<String>> = RESOLUTIONS
        .iter()
        .map(|&d| resolution_sets(&spec, d))
        .collect();
    // One at a time: each member already uses every worker thread.
    let all: Vec<Claims> = members
        .iter()
        .map(|m| paths_for(ctx, m).map(|p| claims(&p)))
        .collect::<Result<_>>()?;
    let mut rows = Vec::new();
    for (k, (claim, q, _)) in all[0].rows().into_iter().enumerate() {
        let mut r = vec![claim.to_string(), q.to_string()];
        r.extend(all.iter().map(|c| format!("{:.4e}", c.rows()[k].2)));
        rows.push(r);
    }
    let mut header = vec!["thesis claim".to_string(), "measured quantity".to_string()];
    header.extend(RESOLUTIONS.iter().map(|d| format!("r_max = r_min/{d}")));
    let h: Vec<&str> = header.iter().map(String::as_str).collect();
    write_table(&ctx.out, id, &h, &rows)?;
    line_figure(&ctx.out, id, &resolution_panels(&all))
}

/// p1-resolution drawn against d = r_min / r_max: (a) the void-ratio rise
/// of each growth, (b) the first load step against the reference's (the
/// collapse), (c) σv − σh at 160 kPa.
fn resolution_panels(all: &[Claims]) -> Vec<Panel> {
    let per_d = |f: &dyn Fn(&Claims) -> f64| -> Vec<(f64, f64)> {
        RESOLUTIONS
            .iter()
            .zip(all)
            .map(|(&d, c)| (d, f(c)))
            .collect()
    };
    let both = |name: &str, f: &dyn Fn(&Claims) -> f64, colour: RGBColor| {
        [
            Series::line(name, per_d(f), colour),
            Series::markers("", per_d(f), colour),
        ]
    };
    let x_label = "hydrate resolution d = r_min / r_max (–; mass scale max(1, (d/7.5)³))";
    let x_range = (0.0, 17.0);
    let mut a = Panel {
        title: "(a) void-ratio rise by growth".into(),
        x_label: x_label.into(),
        y_label: "Δe (–)".into(),
        x_range,
        series: [
            both("early, at 1 kPa", &|c| c.de_early_growth, EARLY),
            both("late, at 160 kPa", &|c| c.de_late_growth, LATE),
        ]
        .concat(),
        ..Panel::default()
    };
    let mut b = Panel {
        title: "(b) first load step 1 → 10 kPa (a collapse: early below reference)".into(),
        x_label: x_label.into(),
        y_label: "Δe of the step (–)".into(),
        x_range,
        series: [
            both("early", &|c| c.de_first_load_early, EARLY),
            both(
                "reference (no hydrate)",
                &|c| c.de_first_load_reference,
                REFERENCE,
            ),
        ]
        .concat(),
        ..Panel::default()
    };
    let mut c = Panel {
        title: "(c) deviatoric stress at 160 kPa".into(),
        x_label: x_label.into(),
        y_label: "σv − σh (kPa, walls)".into(),
        x_range,
        series: [
            both("reference", &|c| c.q_final_reference / 1e3, REFERENCE),
            both("early, after loading", &|c| c.q_final_early / 1e3, EARLY),
            both("late, after growth", &|c| c.q_late_after_growth / 1e3, LATE),
        ]
        .concat(),
        ..Panel::default()
    };
    // Headroom above the data for the legend (three points a line leave
    // no empty corner otherwise).
    for p in [&mut a, &mut b, &mut c] {
        p.fit_y(0.15);
        p.y_range.1 += 0.7 * (p.y_range.1 - p.y_range.0);
    }
    vec![a, b, c]
}

/// One claim's number over the seeds as markers on a categorical seed
/// axis (x = seed, nudged by `dx` so series sharing a seed stay apart),
/// and at x = n + 1 its mean with the 95 % Student interval as a bar
/// (unnamed, so the legend holds one entry per quantity).
fn seed_series(name: &str, v: &[f64], colour: RGBColor, dx: f64) -> Vec<Series> {
    let (m, half) = mean_ci95(v);
    let at = (v.len() + 1) as f64 + dx;
    vec![
        Series::markers(
            name,
            v.iter()
                .enumerate()
                .map(|(k, &y)| ((k + 1) as f64 + dx, y))
                .collect(),
            colour,
        ),
        Series::markers("", vec![(at, m)], colour),
        Series::line("", vec![(at, m - half), (at, m + half)], colour),
    ]
}

/// The seed axis: "1" … "n", then "mean ± 95 %".
fn seed_ticks(n: usize) -> Vec<(f64, String)> {
    let mut t: Vec<(f64, String)> = (1..=n).map(|s| (s as f64, s.to_string())).collect();
    t.push(((n + 1) as f64, "mean ± 95 %".into()));
    t
}

/// p1-seeds drawn: per seed and as mean ± 95 %, (a) the void-ratio rise
/// of each growth, (b) the first load step early and reference (the
/// collapse), (c) the final void ratios (the common end point), (d)
/// σv − σh at 160 kPa, (e) the final tilt of the major principal stress.
fn seed_panels(all: &[Claims]) -> Vec<Panel> {
    let of = |f: &dyn Fn(&Claims) -> f64| -> Vec<f64> { all.iter().map(f).collect() };
    let n = all.len();
    let panel = |title: &str, y_label: &str, series: Vec<Vec<Series>>| {
        let mut p = Panel {
            title: title.into(),
            x_label: "seed (packing and growth)".into(),
            y_label: y_label.into(),
            x_range: (0.5, n as f64 + 1.5),
            x_ticks: seed_ticks(n),
            series: series.into_iter().flatten().collect(),
            ..Panel::default()
        };
        // Headroom above the data for the legend.
        p.fit_y(0.1);
        p.y_range.1 += 0.45 * (p.y_range.1 - p.y_range.0);
        p
    };
    let a = panel(
        "(a) void-ratio rise by growth",
        "Δe (–)",
        vec![
            seed_series("early, at 1 kPa", &of(&|c| c.de_early_growth), EARLY, -0.1),
            seed_series("late, at 160 kPa", &of(&|c| c.de_late_growth), LATE, 0.1),
        ],
    );
    let b = panel(
        "(b) first load step 1 → 10 kPa (a collapse: early below reference)",
        "Δe (–)",
        vec![
            seed_series("early", &of(&|c| c.de_first_load_early), EARLY, -0.1),
            seed_series(
                "reference",
                &of(&|c| c.de_first_load_reference),
                REFERENCE,
                0.1,
            ),
        ],
    );
    let c = panel(
        "(c) final void ratio at 160 kPa (the common end point)",
        "e (–)",
        vec![
            seed_series("early", &of(&|c| c.e_final_early), EARLY, -0.15),
            seed_series("late", &of(&|c| c.e_final_late), LATE, 0.0),
            seed_series("reference", &of(&|c| c.e_final_reference), REFERENCE, 0.15),
        ],
    );
    let d = panel(
        "(d) deviatoric stress at 160 kPa",
        "σv − σh (kPa, walls)",
        vec![
            seed_series(
                "reference",
                &of(&|c| c.q_final_reference / 1e3),
                REFERENCE,
                -0.21,
            ),
            seed_series(
                "early, after loading",
                &of(&|c| c.q_final_early / 1e3),
                EARLY,
                -0.07,
            ),
            seed_series(
                "late, before growth",
                &of(&|c| c.q_late_before_growth / 1e3),
                RGBColor(120, 160, 230),
                0.07,
            ),
            seed_series(
                "late, after growth",
                &of(&|c| c.q_late_after_growth / 1e3),
                LATE,
                0.21,
            ),
        ],
    );
    let e = panel(
        "(e) final tilt of the major principal stress (contacts)",
        "tilt from vertical (°)",
        vec![
            seed_series("early", &of(&|c| c.angle_final_early.abs()), EARLY, -0.15),
            seed_series("late", &of(&|c| c.angle_final_late.abs()), LATE, 0.0),
            seed_series(
                "reference",
                &of(&|c| c.angle_final_reference.abs()),
                REFERENCE,
                0.15,
            ),
        ],
    );
    vec![a, b, c, d, e]
}

#[cfg(test)]
mod tests {
    use super::principal;
    use nalgebra::Matrix2;

    #[test]
    fn principal_direction_from_vertical() {
        assert!((principal(Matrix2::new(1.0, 0.0, 0.0, 2.0)).0).abs() < 1e-12);
        assert!((principal(Matrix2::new(2.0, 0.0, 0.0, 1.0)).0 - 90.0).abs() < 1e-12);
        // Major axis at 45° from +x is 45° from vertical (towards +x: −45°).
        let (a, r) = principal(Matrix2::new(1.5, 0.5, 0.5, 1.5));
        assert!((a + 45.0).abs() < 1e-9, "{a}");
        assert!((r - 0.5 / 1.5).abs() < 1e-12);
    }
}
