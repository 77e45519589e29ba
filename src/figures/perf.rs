//! perf-mie-cutoff: cost against error of the Mie cutoff. The cost axis is
//! deterministic — interaction partners per disk in a close-packed liquid
//! (lattice sites within the cutoff), to which the Mie pass time is
//! proportional (`clathrate bench --errors` prints measured particle-steps/s
//! and ns per pair next to it) — so the figure is byte-reproducible.

use super::plot::{line_figure, write_csv, Panel, Series};
use super::FigureContext;
use crate::analysis::stress::contact_stress;
use crate::bench::cutoff_error;
use crate::experiments::du_nouy::{ProbeLayers, TOPIC as DU_NOUY_TOPIC};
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

/// Seeds per du Noüy point of perf-pareto (a single run scatters by
/// several per cent, so each point is a small ensemble). The smoke-scale
/// figure, which the tests regenerate, takes one seed.
fn du_nouy_seeds(ctx: &FigureContext) -> &'static [u64] {
    match ctx.scale {
        Scale::Full => &[1, 2, 3],
        Scale::Smoke => &[1],
    }
}

/// The du Noüy experiment at smoke scale (always: the numerical
/// parameters, not the sample size, are studied) with extra settings, over
/// [`du_nouy_seeds`]: (work, mean γ of the hold phase per seed, input γ).
/// Work counts Mie pair evaluations: particle-steps × partners in reach.
fn du_nouy_variant(ctx: &FigureContext, sets: &[String]) -> Result<(f64, Vec<f64>, f64)> {
    let mut gammas = Vec::new();
    let (mut work, mut input) = (0.0, f64::NAN);
    let seeds = du_nouy_seeds(ctx);
    for &seed in seeds {
        let mut o = RunOptions::new(&ctx.cache, Scale::Smoke);
        o.limits = ctx.limits;
        o.threads = ctx.threads;
        o.sets = sets.to_vec();
        o.sets.push(format!("du_nouy.seed={seed}"));
        let r = run_pipeline(&ctx.pipelines.join("du_nouy.toml"), &o, |_| {})?;
        let id = FigureContext::stage_id(&r, "du_nouy")?;
        let c = ctx.cache().load(&id)?;
        let params: serde_json::Value = serde_json::from_str(&c.provenance.params_json)?;
        let q = &params["DuNouy"];
        let bottom = q["bottom_layers"].as_u64().unwrap_or(0) as usize;
        input = q["gamma"].as_f64().unwrap_or(f64::NAN);
        let partners = q["cutoff"]
            .as_f64()
            .map_or(c.scene.particles.len() as f64, |k| {
                partners_within(k) as f64
            });
        let recs: Vec<ProbeLayers> = read_records(&ctx.cache().telemetry(&id)?, DU_NOUY_TOPIC)?;
        let hold: Vec<f64> = recs
            .iter()
            .filter(|r| r.phase == "hold")
            .map(|r| r.surface_energy(bottom).0)
            .collect();
        gammas.push(hold.iter().sum::<f64>() / hold.len().max(1) as f64);
        work += c.scene.step as f64 * c.scene.particles.len() as f64 * partners;
    }
    Ok((work / seeds.len() as f64, gammas, input))
}

/// log₁₀ of a relative error in percent (floored at 10⁻⁶ %).
fn log_percent(e: f64) -> f64 {
    (100.0 * e.abs()).max(1e-6).log10()
}

/// perf-pareto: error against work for the compressed packing (time-step
/// safety factor, mass scaling), the close-packed shells (Mie cutoff,
/// probe step count) and the du Noüy experiment (cutoff, time step). Work is counted, not timed, so the figure is
/// byte-reproducible; wall time = work / the particle-steps per second that
/// `make bench` measures. The compress sweep always runs the smoke-size
/// oedometer sample (the parameters, not the sample size, are studied).
pub fn pareto(ctx: &FigureContext, id: &str) -> Result<()> {
    let target = 1.0e5; // the oedometer's final vertical stress, Pa
    let dts = [0.05, 0.1, 0.2, 0.4, 0.8];
    let masses = [1.0, 10.0, 100.0, 1000.0];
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
        .map(|&m| compress(0.2, m))
        .collect::<Result<_>>()?;
    let c_blue = RGBColor(30, 60, 170);
    let c_red = RGBColor(190, 50, 40);
    let c_green = RGBColor(30, 130, 60);
    let c_grey = RGBColor(110, 110, 110);
    let c_purple = RGBColor(120, 50, 150);
    let series = |pts: &[SweepPoint], k: usize| -> Vec<(f64, f64)> {
        pts.iter()
            .map(|p| (p.work, log_percent(p.errors[k])))
            .collect()
    };
    let label_dt = |pts: &[SweepPoint], k: usize| -> Vec<(f64, f64, String)> {
        pts.iter()
            .map(|p| {
                (
                    p.work * 1.08,
                    log_percent(p.errors[k]) + 0.08,
                    format!("{}", p.params[0]),
                )
            })
            .collect()
    };
    let label_mass = |pts: &[SweepPoint], k: usize| -> Vec<(f64, f64, String)> {
        pts.iter()
            .map(|p| {
                (
                    p.work * 1.08,
                    log_percent(p.errors[k]) - 0.18,
                    format!("×{}", p.params[1]),
                )
            })
            .collect()
    };
    let works: Vec<f64> = by_dt.iter().chain(&by_mass).map(|p| p.work).collect();
    let (wlo, whi) = works
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &w| (a.min(w), b.max(w)));
    let compress_panel = |k: usize, title: &str, y: &str| {
        let mut notes = label_dt(&by_dt, k);
        notes.extend(label_mass(&by_mass, k));
        let mut p = Panel {
            title: title.into(),
            x_label: "work: particle-steps of the compress stage (∝ wall time), log".into(),
            y_label: y.into(),
            x_range: (wlo / 2.0, whi * 2.0),
            series: vec![
                Series::markers(
                    "time-step safety factor (labels)",
                    series(&by_dt, k),
                    c_blue,
                ),
                Series::markers(
                    "mass scaling at dt 0.2 (×labels)",
                    series(&by_mass, k),
                    c_red,
                ),
            ],
            notes,
            log_x: true,
            ..Default::default()
        };
        p.fit_y(0.15);
        p
    };
    let pa = compress_panel(
        0,
        "(a) compressed packing: porosity vs the dt 0.05 run",
        "log₁₀ |porosity error| (%)",
    );
    let pb = compress_panel(
        1,
        "(b) compressed packing: contact stress σyy vs the 100 kPa target",
        "log₁₀ |σyy error| (%)",
    );
    // (c) shells: one series per cutoff, points over the probe step counts.
    let ShellsCurve {
        energies: exact_pts,
        analytic: exact,
        disks,
    } = shells_variant(ctx, None)?;
    let mut shell_series = Vec::new();
    let mut notes = Vec::new();
    let colours = [c_blue, c_green, c_purple, c_red, c_grey];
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
        let xy: Vec<(f64, f64)> = pts
            .iter()
            .map(|&(n, e)| (n as f64 * partners, log_percent((e - exact) / exact)))
            .collect();
        for (&(n, e), &(x, y)) in pts.iter().zip(&xy) {
            rows.push(SweepPoint {
                params: [0.0, 1.0, cutoff.unwrap_or(0.0), n as f64],
                work: x,
                errors: vec![(e - exact) / exact],
            });
            if k == 0 {
                notes.push((x * 1.1, y + 0.1, format!("{n} steps")));
            }
        }
        let name = cutoff.map_or("no cutoff".to_string(), |c| format!("cutoff {c}σ"));
        shell_series.push(Series::line("", xy.clone(), c_grey));
        shell_series.push(Series::markers(name, xy, colours[k]));
    }
    let (slo, shi) = rows.iter().fold((f64::MAX, f64::MIN), |(a, b), p| {
        (a.min(p.work), b.max(p.work))
    });
    let mut pc = Panel {
        title: "(c) close-packed shells: separation energy vs analytic (largest shell count)"
            .into(),
        x_label: "work: probe steps × partners in reach (∝ wall time), log".into(),
        y_label: "log₁₀ |energy error| (%)".into(),
        x_range: (slo / 2.0, shi * 3.0),
        series: shell_series,
        notes,
        log_x: true,
        ..Default::default()
    };
    pc.fit_y(0.15);
    // (d) du Noüy: seed-mean γ against the input, over cutoff and dt.
    let mut dn_rows: Vec<SweepPoint> = Vec::new();
    let mut dn_series = Vec::new();
    let mut dn_seeds = Vec::new();
    let mut dn_unstable: Vec<String> = Vec::new();
    let mut dn_notes = Vec::new();
    // The smoke figure (regenerated by the tests) keeps the ends of each sweep.
    let (cutoffs, dts): (&[f64], &[f64]) = match ctx.scale {
        Scale::Full => (&[2.5, 3.0, 4.0, 6.0], &[0.1, 0.3, 0.4]),
        Scale::Smoke => (&[2.5, 6.0], &[0.1, 0.4]),
    };
    // (series name, (cutoff σ, dt_safety) per point, colour)
    let variants = [
        (
            "cutoff (labels, σ) at dt 0.2",
            cutoffs.iter().map(|&c| (c, 0.2)).collect::<Vec<_>>(),
            c_blue,
        ),
        (
            "time-step safety factor (labels) at 6σ",
            dts.iter().map(|&d| (6.0, d)).collect(),
            c_red,
        ),
    ];
    for (k, (name, pts, colour)) in variants.into_iter().enumerate() {
        let mut xy = Vec::new();
        for (cutoff, dt) in pts {
            let sets = vec![
                format!("du_nouy.cutoff={cutoff}"),
                format!("du_nouy.dt_safety={dt}"),
            ];
            let (work, gammas, input) = match du_nouy_variant(ctx, &sets) {
                Ok(v) => v,
                // A run the engine refuses as unstable is a result here:
                // it is listed in the title, not plotted.
                Err(e) if format!("{e:#}").contains("unstable") => {
                    dn_unstable.push(format!("dt {dt} at {cutoff}σ"));
                    continue;
                }
                Err(e) => return Err(e),
            };
            let mean = gammas.iter().sum::<f64>() / gammas.len() as f64;
            let err = (mean - input) / input;
            xy.push((work, log_percent(err)));
            dn_notes.push((
                work * 1.08,
                log_percent(err) + if k == 0 { 0.08 } else { -0.18 },
                if k == 0 {
                    format!("{cutoff}")
                } else {
                    format!("{dt}")
                },
            ));
            // Each seed's own error, so the scatter shows next to the mean.
            dn_seeds.extend(
                gammas
                    .iter()
                    .map(|g| (work, log_percent((g - input) / input))),
            );
            let mut errors = vec![err];
            errors.extend(gammas.iter().map(|g| (g - input) / input));
            dn_rows.push(SweepPoint {
                params: [dt, 1.0, cutoff, 0.0],
                work,
                errors,
            });
        }
        dn_series.push(Series::markers(name, xy, colour));
    }
    dn_series.insert(0, Series::markers("each seed", dn_seeds, c_grey));
    let (dlo, dhi) = dn_rows.iter().fold((f64::MAX, f64::MIN), |(a, b), p| {
        (a.min(p.work), b.max(p.work))
    });
    let mut pd = Panel {
        title: format!(
            "(d) du Noüy (smoke): γ of {} seeds (grey; blue/red: mean) vs input{}",
            du_nouy_seeds(ctx).len(),
            if dn_unstable.is_empty() {
                String::new()
            } else {
                format!("; refused unstable: {}", dn_unstable.join(", "))
            }
        ),
        x_label: "work: particle-steps × Mie partners in reach (∝ wall time), log".into(),
        y_label: "log₁₀ |γ error| (%)".into(),
        x_range: (dlo / 2.0, dhi * 3.0),
        series: dn_series,
        notes: dn_notes,
        log_x: true,
        ..Default::default()
    };
    pd.fit_y(0.15);
    line_figure(&ctx.out, id, &[pa, pb, pc, pd])?;
    // CSV: family 0 = compress (errors: porosity, σyy), 1 = shells (energy),
    // 2 = du Noüy (below).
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
    // Family 2 = du Noüy: the seed mean's error, then each seed's.
    for p in &dn_rows {
        for e in &p.errors {
            let mut r = vec![2.0];
            r.extend(p.params);
            r.push(p.work);
            r.push(*e);
            r.push(f64::NAN);
            csv.push(r);
        }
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
