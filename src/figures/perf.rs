//! perf-mie-cutoff: cost against error of the Mie cutoff. The cost axis is
//! deterministic — interaction partners per disk in a close-packed liquid
//! (lattice sites within the cutoff), to which the Mie pass time is
//! proportional (`clathrate bench --errors` prints measured particle-steps/s
//! and ns per pair next to it) — so the figure is byte-reproducible.

use super::plot::{line_figure, write_csv, Panel, Series};
use super::FigureContext;
use crate::analysis::stress::contact_stress;
use crate::bench::cutoff_error;
use crate::experiments::shells::{ShellsResult, TOPIC as SHELLS_TOPIC};
use crate::pipeline::{run_pipeline, RunOptions, Scale};
use crate::telemetry::read_records;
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

/// One run of a sweep: what was varied, the work it took and its errors.
struct SweepPoint {
    /// [dt_safety, mass_scale, cutoff (0 = none), steps].
    params: [f64; 4],
    /// Particle-steps (compress) or probe steps × partners (shells).
    work: f64,
    errors: Vec<f64>,
}

/// The oedometer pipeline at smoke scale with the compress stage rerun at
/// a time-step safety factor and a mass scaling; returns the work
/// (particle-steps of the stage), porosity and contact (Love–Weber) σyy.
fn compress_variant(ctx: &FigureContext, dt: f64, mass: f64) -> Result<(f64, f64, f64)> {
    let mut o = RunOptions::new(&ctx.cache, Scale::Smoke);
    o.threads = ctx.threads;
    o.sets = vec![
        format!("compress.dt_safety={dt}"),
        format!("compress.mass_scale={mass}"),
    ];
    let r = run_pipeline(&ctx.pipelines.join("oedometer.toml"), &o, |_| {})?;
    let cache = ctx.cache();
    let before = cache.load(&FigureContext::stage_id(&r, "prepare")?)?.scene;
    let after = cache.load(&FigureContext::stage_id(&r, "compress")?)?.scene;
    let work = (after.step - before.step) as f64 * after.particles.len() as f64;
    Ok((work, after.porosity(), contact_stress(&after)[(1, 1)]))
}

/// What a shells run gives for its largest shell count.
struct ShellsCurve {
    /// (probe steps, separation energy), by step count.
    energies: Vec<(u64, f64)>,
    analytic: f64,
    /// Ensemble disks.
    disks: u32,
}

/// The shells experiment at a cutoff.
fn shells_variant(ctx: &FigureContext, cutoff: Option<f64>) -> Result<ShellsCurve> {
    let sets: Vec<String> = cutoff
        .map(|c| vec![format!("shells.cutoff={c}")])
        .unwrap_or_default();
    let r = ctx.pipeline_with("shells.toml", &sets)?;
    let id = FigureContext::stage_id(&r, "shells")?;
    let recs: Vec<ShellsResult> = read_records(&ctx.cache().telemetry(&id)?, SHELLS_TOPIC)?;
    let top = recs.iter().map(|r| r.shells).max().unwrap_or(0);
    let mut out: Vec<(u64, f64)> = recs
        .iter()
        .filter(|r| r.shells == top)
        .map(|r| (r.steps, r.energy_dem))
        .collect();
    out.sort_by_key(|p| p.0);
    let (analytic, disks) = recs
        .iter()
        .find(|r| r.shells == top)
        .map_or((f64::NAN, 0), |r| (r.energy_analytic, r.disks));
    Ok(ShellsCurve {
        energies: out,
        analytic,
        disks,
    })
}

/// A relative error in percent, or `None` for an exact zero (the
/// reference run itself, which a log axis cannot show and is not a result).
fn percent(e: f64) -> Option<f64> {
    let v = 100.0 * e.abs();
    (v > 0.0).then_some(v)
}

/// A log axis range out to whole decades around [lo, hi], so decade ticks
/// show even when the data span less than one.
pub(super) fn decades(lo: f64, hi: f64) -> (f64, f64) {
    let l = lo.log10().floor();
    let h = hi.log10().ceil().max(l + 1.0);
    (10f64.powf(l), 10f64.powf(h))
}

/// The points no other point beats in both work and error, by work.
fn pareto_front(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in sorted {
        if front.last().is_none_or(|l| p.1 < l.1) {
            front.push(p);
        }
    }
    front
}

/// Panel (c) of perf-pareto: the close-packed shells' separation-energy
/// error against work, one series per Mie cutoff over the probe step
/// counts; its sweep points are appended to `rows` (for the CSV).
fn shells_panel(ctx: &FigureContext, rows: &mut Vec<SweepPoint>) -> Result<Panel> {
    let c_blue = RGBColor(30, 60, 170);
    let c_red = RGBColor(190, 50, 40);
    let c_green = RGBColor(30, 130, 60);
    let c_front = RGBColor(175, 175, 175);
    let c_orange = RGBColor(210, 120, 20);
    let c_purple = RGBColor(120, 50, 150);
    let c_black = RGBColor(0, 0, 0);
    // (c) shells: one series per cutoff in cutoff order, points over the
    // probe step counts.
    let ShellsCurve {
        energies: exact_pts,
        analytic: exact,
        disks,
    } = shells_variant(ctx, None)?;
    let mut shell_series = Vec::new();
    let mut notes = Vec::new();
    let mut all = Vec::new();
    let mut default = Vec::new();
    let colours = [c_blue, c_green, c_purple, c_red, c_orange];
    for (k, cutoff) in [None, Some(6.0), Some(4.0), Some(3.0), Some(2.5)]
        .into_iter()
        .enumerate()
    {
        let pts = if cutoff.is_none() {
            exact_pts.clone()
        } else {
            shells_variant(ctx, cutoff)?.energies
        };
        // A probe step costs one force per ensemble disk in reach: the
        // half-plane ensemble fills about half the cutoff circle.
        let partners = cutoff.map_or(disks as f64, |c| {
            (0.5 * partners_within(c) as f64).min(disks as f64)
        });
        let mut xy = Vec::new();
        for &(n, e) in &pts {
            let x = n as f64 * partners;
            rows.push(SweepPoint {
                params: [0.0, 1.0, cutoff.unwrap_or(0.0), n as f64],
                work: x,
                errors: vec![(e - exact) / exact],
            });
            let Some(y) = percent((e - exact) / exact) else {
                continue;
            };
            xy.push((x, y));
            if k == 0 {
                notes.push((x * 1.1, y * 1.3, format!("{n} steps")));
            }
        }
        all.extend(xy.iter().copied());
        if cutoff == Some(6.0) {
            // The pipeline's default: 6σ at its largest step count.
            default.extend(xy.last().copied());
        }
        let name = cutoff.map_or("no cutoff".to_string(), |c| format!("cutoff {c}σ"));
        shell_series.push(Series::line(name, xy.clone(), colours[k]));
        shell_series.push(Series::markers("", xy, colours[k]));
    }
    shell_series.insert(0, Series::line("Pareto front", pareto_front(&all), c_front));
    shell_series.push(Series::markers("default: cutoff 6σ", default, c_black));
    let (slo, shi) = rows.iter().fold((f64::MAX, f64::MIN), |(a, b), p| {
        (a.min(p.work), b.max(p.work))
    });
    let mut pc = Panel {
        title: "(c) close-packed shells: separation energy vs analytic (largest shell count)"
            .into(),
        x_label: "work: probe steps × partners in reach (∝ wall time)".into(),
        y_label: "|energy error| (%)".into(),
        x_range: decades(slo, shi),
        series: shell_series,
        notes,
        log_x: true,
        log_y: true,
        ..Default::default()
    };
    pc.fit_y(0.1);
    Ok(pc)
}

/// perf-pareto: error against work for the compressed packing (time-step
/// safety factor, mass scaling) and the close-packed shells (Mie cutoff,
/// probe step count), on log–log axes with the Pareto front and the
/// defaults marked. Work is counted, not timed, so the figure is
/// byte-reproducible; wall time = work / the particle-steps per second that
/// `make bench` measures. The compress sweep always runs the smoke-size
/// oedometer sample (the parameters, not the sample size, are studied).
/// The du Noüy sweep of earlier versions is gone: the seed-to-seed scatter
/// of γ (standard error 2 % over 32 full-scale seeds, ±70 % per smoke seed)
/// is larger than anything a cutoff or time step changes, so a panel of it
/// plotted noise (README, Runtime against error).
pub fn pareto(ctx: &FigureContext, id: &str) -> Result<()> {
    let target = 1.0e5; // the oedometer's final vertical stress, Pa
    let dts = [0.05, 0.1, 0.2, 0.4, 0.8];
    let masses = [1.0, 10.0, 100.0, 1000.0];
    let (default_dt, default_mass) = (0.2, 1.0);
    let mut rows: Vec<SweepPoint> = Vec::new();
    let (_, n_ref, _) = compress_variant(ctx, 0.05, 1.0)?;
    let compress = |dt: f64, mass: f64| -> Result<SweepPoint> {
        let (work, n, syy) = compress_variant(ctx, dt, mass)?;
        Ok(SweepPoint {
            params: [dt, mass, 0.0, 0.0],
            work,
            errors: vec![(n - n_ref) / n_ref, (syy - target) / target],
        })
    };
    let by_dt: Vec<SweepPoint> = dts
        .iter()
        .map(|&dt| compress(dt, 1.0))
        .collect::<Result<_>>()?;
    let by_mass: Vec<SweepPoint> = masses
        .iter()
        .map(|&m| compress(default_dt, m))
        .collect::<Result<_>>()?;
    let c_blue = RGBColor(30, 60, 170);
    let c_red = RGBColor(190, 50, 40);
    let c_front = RGBColor(175, 175, 175);
    let c_black = RGBColor(0, 0, 0);
    // (work, error %) of the points with a nonzero error, in knob order.
    let series = |pts: &[SweepPoint], k: usize| -> Vec<(f64, f64)> {
        pts.iter()
            .filter_map(|p| percent(p.errors[k]).map(|e| (p.work, e)))
            .collect()
    };
    let labels = |pts: &[SweepPoint], k: usize, label: &dyn Fn(&SweepPoint) -> String, up: bool| {
        pts.iter()
            .filter_map(|p| {
                percent(p.errors[k])
                    .map(|e| (p.work * 1.08, if up { e * 1.35 } else { e / 1.5 }, label(p)))
            })
            .collect::<Vec<_>>()
    };
    let works: Vec<f64> = by_dt.iter().chain(&by_mass).map(|p| p.work).collect();
    let (wlo, whi) = works
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &w| (a.min(w), b.max(w)));
    let compress_panel = |k: usize, title: &str, y: &str| {
        let mut notes = labels(&by_dt, k, &|p| format!("dt {}", p.params[0]), true);
        notes.extend(labels(&by_mass, k, &|p| format!("×{}", p.params[1]), false));
        let all: Vec<(f64, f64)> = series(&by_dt, k)
            .into_iter()
            .chain(series(&by_mass, k))
            .collect();
        let default: Vec<(f64, f64)> = by_dt
            .iter()
            .filter(|p| p.params[0] == default_dt && p.params[1] == default_mass)
            .filter_map(|p| percent(p.errors[k]).map(|e| (p.work, e)))
            .collect();
        let mut p = Panel {
            title: title.into(),
            x_label: "work: particle-steps of the compress stage (∝ wall time)".into(),
            y_label: y.into(),
            x_range: decades(wlo, whi),
            series: vec![
                Series::line("Pareto front", pareto_front(&all), c_front),
                Series::line(
                    "time-step safety factor dt (no mass scaling)",
                    series(&by_dt, k),
                    c_blue,
                ),
                Series::markers("", series(&by_dt, k), c_blue),
                Series::line("mass scaling ×m at dt 0.2", series(&by_mass, k), c_red),
                Series::markers("", series(&by_mass, k), c_red),
                Series::markers("default: dt 0.2, no mass scaling", default, c_black),
            ],
            notes,
            log_x: true,
            log_y: true,
            ..Default::default()
        };
        p.fit_y(0.1);
        p
    };
    let pa = compress_panel(
        0,
        "(a) compressed packing: porosity vs the dt 0.05 run (the reference, not drawn)",
        "|porosity error| (%)",
    );
    let pb = compress_panel(
        1,
        "(b) compressed packing: contact stress σyy vs the 100 kPa target",
        "|σyy error| (%)",
    );
    let pc = shells_panel(ctx, &mut rows)?;
    line_figure(&ctx.out, id, &[pa, pb, pc])?;
    // CSV: family 0 = compress (errors: porosity, σyy), 1 = shells (energy).
    let mut csv: Vec<Vec<f64>> = Vec::new();
    for p in by_dt.iter().chain(&by_mass) {
        let mut r = vec![0.0];
        r.extend(p.params);
        r.push(p.work);
        r.extend(&p.errors);
        csv.push(r);
    }
    for p in &rows {
        let mut r = vec![1.0];
        r.extend(p.params);
        r.push(p.work);
        r.push(p.errors[0]);
        r.push(f64::NAN);
        csv.push(r);
    }
    write_csv(
        &ctx.out,
        id,
        &[
            "family",
            "dt_safety",
            "mass_scale",
            "cutoff_sigma",
            "probe_steps",
            "work",
            "relative_error",
            "relative_error_2",
        ],
        &csv,
    )
}

#[cfg(test)]
mod tests {
    use super::pareto_front;

    #[test]
    fn pareto_front_keeps_the_unbeaten_points() {
        let f = pareto_front(&[(1.0, 5.0), (2.0, 6.0), (3.0, 2.0), (4.0, 3.0), (5.0, 1.0)]);
        assert_eq!(f, vec![(1.0, 5.0), (3.0, 2.0), (5.0, 1.0)]);
    }
}
