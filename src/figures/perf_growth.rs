//! perf-pareto-growth: runtime against error of the growth levers (issue
//! 19) in the resolution benchmark's cell (`growth_resolution.toml`: the
//! oedometer study's sand settled to 10 kPa, hydrate grown from eight
//! nuclei), so a user can pick a hydrate resolution and mass scale from
//! the figure.
//!
//! Two families, each member grown with seeds 1–5 (one at smoke scale) at
//! area rate 20 per second to 2.5 % of the grain area (the smoke cell's own
//! 1 %):
//! - **mass scale** M = 1, 2, 4, 8 at r_max = r_min/10; the error is the
//!   paired difference from M = 1 (same seed);
//! - **resolution** r_max = r_min/5, /10, /15 at M = (d/5)³ (the
//!   hydrate's time step that of /5); the error is the paired difference
//!   from /15, the finest;
//! - **mass scale at the finest**: M = 27 against M = 8 at /15, which
//!   tells a resolution effect in the second family from a mass one.
//!
//! The observables are what growth does to the sample: the grains' void
//! ratio rise Δe and their RMS displacement (in smallest radii). The
//! errors are means of |paired difference| over the seeds, drawn with the
//! seed scatter of the reference (the sd of its values over the seeds), so
//! an error below that line is not resolved by five seeds. Work is counted
//! (particle-steps of the grow stage, from its telemetry), not timed, so
//! the figure is byte-reproducible. Neighbour-list skins are not drawn:
//! they change speed only, never a bit of the state (`tests/mie_skin_list.rs`).

use super::plot::{line_figure, write_csv, Panel, Series};
use super::FigureContext;
use crate::analysis::statistics::mean_sample_sd;
use crate::bench::resolution::grain_change;
use crate::pipeline::{PipelineSpec, Scale};
use crate::stages::grow::{GrowthRecord, TOPIC as GROWTH_TOPIC};
use crate::telemetry::read_records;
use anyhow::{Context, Result};
use plotters::style::RGBColor;

const PIPELINE: &str = "growth_resolution.toml";

/// One grown sample.
#[derive(Clone, Copy, Debug)]
struct Grown {
    divisor: f64,
    mass: f64,
    seed: u64,
    /// Particle-steps of the grow stage.
    work: f64,
    /// Grains' void-ratio rise.
    rise: f64,
    /// Grains' RMS displacement, smallest radii.
    shift: f64,
}

/// (divisor, mass scale) of every member: the mass family at /10, then
/// the resolution family at M = (d/5)³ (its /10 member is the mass
/// family's M = 8, run once).
fn settings(scale: Scale) -> Vec<(f64, f64)> {
    let masses: &[f64] = match scale {
        Scale::Smoke => &[1.0, 8.0],
        Scale::Full => &[1.0, 2.0, 4.0, 8.0],
    };
    let divisors: &[f64] = match scale {
        Scale::Smoke => &[5.0, 10.0],
        Scale::Full => &[5.0, 10.0, 15.0],
    };
    let mut out: Vec<(f64, f64)> = masses.iter().map(|&m| (10.0, m)).collect();
    for &d in divisors {
        let m = (d / 5.0_f64).powi(3);
        if !out.contains(&(d, m)) {
            out.push((d, m));
        }
    }
    if scale == Scale::Full {
        out.push((15.0, 8.0));
    }
    out
}

fn seeds(scale: Scale) -> Vec<u64> {
    match scale {
        Scale::Smoke => vec![1],
        Scale::Full => (1..=5).collect(),
    }
}

/// The `--set` overrides of one member.
fn member_sets(r_min: f64, divisor: f64, mass: f64, seed: u64, scale: Scale) -> Vec<String> {
    let mut sets = vec![
        format!("grow.max_radius={:e}", r_min / divisor),
        format!("grow.mass_scale={mass}"),
        format!("grow.seed={seed}"),
        "grow.area_rate=20".to_string(),
    ];
    if scale == Scale::Full {
        sets.push("grow.target_area_fraction=0.025".to_string());
    }
    sets
}

/// Particle-steps from (step, particles) samples: the trapezoid rule.
fn particle_steps(samples: &[(u64, f64)]) -> f64 {
    samples
        .windows(2)
        .map(|w| (w[1].0 - w[0].0) as f64 * 0.5 * (w[0].1 + w[1].1))
        .sum()
}

fn grow_all(ctx: &FigureContext) -> Result<Vec<Grown>> {
    let spec = PipelineSpec::load(&ctx.pipelines.join(PIPELINE), ctx.scale, &[])?;
    let r_min = super::prepared_r_min(&spec).context("the cell prepares no sample")?;
    let mut keys = Vec::new();
    let mut members = Vec::new();
    for (d, m) in settings(ctx.scale) {
        for s in seeds(ctx.scale) {
            keys.push((d, m, s));
            members.push(member_sets(r_min, d, m, s, ctx.scale));
        }
    }
    let results = ctx.pipelines_with(PIPELINE, &members)?;
    let cache = ctx.cache();
    keys.iter()
        .zip(&results)
        .map(|(&(divisor, mass, seed), r)| {
            let before = cache.load(&FigureContext::stage_id(r, "settle")?)?.scene;
            let grow_id = FigureContext::stage_id(r, "grow")?;
            let after = cache.load(&grow_id)?.scene;
            let grains = before.particles.len() as f64;
            let records: Vec<GrowthRecord> =
                read_records(&cache.telemetry(&grow_id)?, GROWTH_TOPIC)?;
            let mut samples = vec![(before.step, grains)];
            samples.extend(
                records
                    .iter()
                    .map(|g| (g.step, grains + g.hydrate_disks as f64)),
            );
            samples.push((after.step, after.particles.len() as f64));
            samples.sort_by_key(|p| p.0);
            let (rise, shift) = grain_change(&before, &after);
            Ok(Grown {
                divisor,
                mass,
                seed,
                work: particle_steps(&samples),
                rise,
                shift,
            })
        })
        .collect()
}

/// A family member against its reference: mean work, and the mean over
/// seeds of |Δ rise| and of |Δ shift| / reference shift.
#[derive(Clone, Copy, Debug)]
struct Versus {
    divisor: f64,
    mass: f64,
    work: f64,
    rise_error: f64,
    shift_error: f64,
}

fn of(all: &[Grown], d: f64, m: f64) -> Vec<Grown> {
    all.iter()
        .filter(|g| g.divisor == d && g.mass == m)
        .copied()
        .collect()
}

fn versus(all: &[Grown], d: f64, m: f64, reference: &[Grown]) -> Versus {
    let mine = of(all, d, m);
    let n = mine.len() as f64;
    let (mut rise, mut shift, mut work) = (0.0, 0.0, 0.0);
    for (a, r) in mine.iter().zip(reference) {
        rise += (a.rise - r.rise).abs() / n;
        shift += (a.shift / r.shift - 1.0).abs() / n;
        work += a.work / n;
    }
    Versus {
        divisor: d,
        mass: m,
        work,
        rise_error: rise,
        shift_error: shift,
    }
}

pub fn growth_levers(ctx: &FigureContext, id: &str) -> Result<()> {
    let all = grow_all(ctx)?;
    let settings = settings(ctx.scale);
    let finest = settings.iter().map(|s| s.0).fold(f64::MIN, f64::max);
    let mass_ref = of(&all, 10.0, 1.0);
    let res_ref = of(&all, finest, (finest / 5.0_f64).powi(3));
    let by_mass: Vec<Versus> = settings
        .iter()
        .filter(|s| s.0 == 10.0 && s.1 != 1.0)
        .map(|s| versus(&all, s.0, s.1, &mass_ref))
        .collect();
    // At the finest resolution: the full scaling against a lighter one.
    let fine_mass: Vec<Versus> = if settings.contains(&(finest, 8.0)) && finest != 10.0 {
        vec![versus(
            &all,
            finest,
            (finest / 5.0_f64).powi(3),
            &of(&all, finest, 8.0),
        )]
    } else {
        Vec::new()
    };
    let by_res: Vec<Versus> = settings
        .iter()
        .filter(|s| s.1 == (s.0 / 5.0).powi(3) && s.0 != finest)
        .map(|s| versus(&all, s.0, s.1, &res_ref))
        .collect();
    // The reference's seed scatter (sample sd): what the seeds cannot
    // resolve; none with one seed.
    let scatter = |f: &dyn Fn(&Grown) -> f64| {
        let v: Vec<f64> = mass_ref.iter().map(f).collect();
        mean_sample_sd(&v)
    };
    let rise_noise = scatter(&|g| g.rise).1;
    let (shift_mean, shift_sd) = scatter(&|g| g.shift);
    let shift_noise = shift_sd / shift_mean;
    let works: Vec<f64> = all.iter().map(|g| g.work).collect();
    let (wlo, whi) = works
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &w| (a.min(w), b.max(w)));
    let (c_mass, c_res, c_noise, c_fine) = (
        RGBColor(190, 50, 40),
        RGBColor(30, 60, 170),
        RGBColor(150, 150, 150),
        RGBColor(230, 140, 20),
    );
    let panel = |title: &str, y: &str, err: &dyn Fn(&Versus) -> f64, noise: f64| {
        let pts = |v: &[Versus]| -> Vec<(f64, f64)> {
            v.iter()
                .filter(|p| err(p) > 0.0)
                .map(|p| (p.work, err(p)))
                .collect()
        };
        let mut notes: Vec<(f64, f64, String)> = by_mass
            .iter()
            .filter(|p| err(p) > 0.0)
            .map(|p| (p.work * 1.08, err(p) * 1.3, format!("M {}", p.mass)))
            .collect();
        notes.extend(fine_mass.iter().filter(|p| err(p) > 0.0).map(|p| {
            (
                p.work * 1.08,
                err(p) * 1.3,
                format!("M {} at r_min/{}", p.mass, p.divisor),
            )
        }));
        notes.extend(
            by_res
                .iter()
                .filter(|p| err(p) > 0.0)
                .map(|p| (p.work * 1.08, err(p) / 1.5, format!("r_min/{}", p.divisor))),
        );
        let x_range = super::perf::decades(wlo, whi);
        // The references (error 0 by definition, off a log axis) as marks.
        let mean_work = |r: &[Grown]| r.iter().map(|g| g.work).sum::<f64>() / r.len() as f64;
        let marks = vec![
            (mean_work(&mass_ref), "M = 1 reference".to_string()),
            (mean_work(&res_ref), format!("r_min/{finest} reference")),
        ];
        let mut p = Panel {
            title: title.into(),
            x_label: "work: particle-steps of the grow stage (∝ wall time), log".into(),
            y_label: y.into(),
            x_range,
            series: vec![
                Series::line("mass scale M at r_min/10, vs M = 1", pts(&by_mass), c_mass),
                Series::markers("", pts(&by_mass), c_mass),
                Series::line(
                    format!("r_min/d at M = (d/5)³, vs r_min/{finest}"),
                    pts(&by_res),
                    c_res,
                ),
                Series::markers("", pts(&by_res), c_res),
            ],
            notes,
            marks,
            log_x: true,
            log_y: true,
            ..Default::default()
        };
        if !fine_mass.is_empty() {
            p.series.push(Series::markers(
                format!(
                    "mass scale M = {} at r_min/{finest}, vs M = 8",
                    (finest / 5.0_f64).powi(3)
                ),
                pts(&fine_mass),
                c_fine,
            ));
        }
        // One seed has no scatter to draw.
        if noise.is_finite() && noise > 0.0 {
            p.series.push(Series::line(
                "seed scatter of the M = 1 reference (sample sd over seeds)",
                vec![(x_range.0, noise), (x_range.1, noise)],
                c_noise,
            ));
        }
        p.fit_y(0.1);
        p
    };
    let pa = panel(
        "(a) grains' void-ratio rise Δe of the growth: |paired difference|, mean over seeds",
        "|Δe error| (void ratio)",
        &|p| p.rise_error,
        rise_noise,
    );
    let pb = panel(
        "(b) grains' RMS displacement: |paired difference| / reference, mean over seeds",
        "|grain shift error| (fraction)",
        &|p| p.shift_error,
        shift_noise,
    );
    line_figure(&ctx.out, id, &[pa, pb])?;
    let rows: Vec<Vec<f64>> = all
        .iter()
        .map(|g| vec![g.divisor, g.mass, g.seed as f64, g.work, g.rise, g.shift])
        .collect();
    write_csv(
        &ctx.out,
        id,
        &[
            "r_min_over_r_max",
            "mass_scale",
            "seed",
            "work_particle_steps",
            "void_ratio_rise",
            "grain_rms_shift_r_min",
        ],
        &rows,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_work_counts_particle_steps() {
        // 10 steps at 4 particles, then 10 steps growing from 4 to 8.
        assert_eq!(particle_steps(&[(0, 4.0), (10, 4.0), (20, 8.0)]), 100.0);
        assert_eq!(particle_steps(&[(5, 3.0)]), 0.0);
    }

    #[test]
    fn the_resolution_family_shares_the_mass_familys_member() {
        let s = settings(Scale::Full);
        assert_eq!(s.iter().filter(|x| **x == (10.0, 8.0)).count(), 1);
        assert!(s.contains(&(15.0, 27.0)) && s.contains(&(5.0, 1.0)));
    }
}
