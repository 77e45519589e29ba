//! p3-f3: host-sediment preparation (pipeline `plates.toml`) — (a) the
//! equilibrated random disks, (b) the disks replaced by rigid three-disk
//! plates within ±30°, (c) the plates after compression. Plates are drawn
//! in one colour each, cycling through browns, yellows and greys.

use super::plot::write_csv;
use super::scene_plot::{body_colour, box_bounds, disks_of, plate_rods, scene_figure, ScenePlot};
use super::FigureContext;
use crate::analysis::Summary;
use crate::model::Scene;
use anyhow::Result;

const PIPELINE: &str = "plates.toml";

fn draw(ctx: &FigureContext, id: &str, title: String, s: &Scene) -> Result<()> {
    let p = &s.particles;
    let disks = disks_of(p, |i| body_colour(p.clump[i], 1.0));
    let plot = ScenePlot {
        rods: plate_rods(s, 1.0),
        scale_bar: None,
        title,
        bounds: box_bounds(s),
        disks,
        dashed: vec![],
        segments: vec![],
        key: Vec::new(),
    };
    scene_figure(&ctx.out, id, 800, &plot)
}

pub fn preparation(ctx: &FigureContext, id: &str) -> Result<()> {
    let results = ctx.pipeline(PIPELINE)?;
    let mut rows = Vec::new();
    for (k, (stage, label)) in [("prepare", "a"), ("plates", "b"), ("compress", "c")]
        .iter()
        .enumerate()
    {
        let c = ctx
            .cache()
            .load(&FigureContext::stage_id(&results, stage)?)?;
        let s = &c.scene;
        let sum = Summary::of(s);
        let title = match *stage {
            "prepare" => format!(
                "(a) {} equilibrated random disks, n = {:.3}",
                sum.particles, sum.porosity
            ),
            "plates" => format!(
                "(b) replaced by {} rigid plates of 3 disks (±30°)",
                s.clumps.len()
            ),
            _ => format!(
                "(c) compressed: σyy = {:.1} kPa, n = {:.3}",
                sum.wall_stress[2] / 1e3,
                sum.porosity
            ),
        };
        draw(ctx, &format!("{id}{label}"), title, s)?;
        rows.push(vec![
            k as f64,
            sum.particles as f64,
            s.clumps.len() as f64,
            sum.porosity,
            sum.wall_stress[0],
            sum.wall_stress[2],
        ]);
    }
    write_csv(
        &ctx.out,
        id,
        &[
            "panel",
            "disks",
            "plates",
            "porosity",
            "wall_sxx_Pa",
            "wall_syy_Pa",
        ],
        &rows,
    )
}
