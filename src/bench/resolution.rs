//! The resolution benchmark (`clathrate bench --only growth-resolution`):
//! what growing hydrate costs at the disk size the studies need.
//!
//! It runs `pipeline/growth_resolution.toml` — the oedometer study's sand
//! cell (≈ 250 grains at full scale) settled to 10 kPa, hydrate nucleated
//! and grown in the fluid state at 10 kPa — with the hydrate's maximum
//! radius at r_min / d for each divisor d, as a subprocess of each binary
//! given (this one, and optionally a baseline such as the previous
//! release), in interleaved rounds whose binary order alternates. Each
//! timed run starts from a copy of that binary's cache holding the settled
//! cell, so only the grow stage is computed, and the wall time of the whole
//! subprocess counts (loading the settled cell is a few milliseconds).
//!
//! A run to a `target` below the study's 10 % of the grain area is
//! extrapolated to 10 %: at a fixed area rate the hydrate area grows about
//! linearly in steps and the disk count with the area, so the steps scale
//! by 0.10 / target, the disks by the same, the particle-steps of the rest
//! of the growth by those steps times the mean particle count, and the
//! time by the particle-steps at the measured rate. Early growth is cut by
//! the Δr limits (fewer disks, slower per area), so the steps are an
//! overestimate, and the rate falls a little with the disk count (the
//! growth benchmark: 4.4e6 at 10³, 3.7e6 at 10⁵ disks on one core), so
//! the time is an underestimate; both by tens of per cent, not factors.
//! The oedometer study grows to 10 % twice (early and late branch): its
//! predicted time here is those two growths; its relax and load stages
//! (which keep the hydrate agitated) are not included.

use crate::pipeline::Cache;
use crate::stages::grow::{GrowthRecord, TOPIC};
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The area fraction (of the grains) the study grows to.
pub const STUDY_TARGET: f64 = 0.10;

/// Smallest grain radius of the benchmark cell, m (`growth_resolution.toml`).
pub const R_MIN: f64 = 3.5e-5;

/// One resolution: hydrate r_max = R_MIN / divisor, grown to `target`,
/// the hydrate `mass_scale` × heavier (`grow.mass_scale`; a baseline
/// binary runs only the unscaled rows, it may not know the key).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolution {
    pub divisor: f64,
    pub target: f64,
    pub mass_scale: f64,
    /// `grow.area_rate` (None: the pipeline's, 40 per second): mass
    /// scaling lengthens the step, and the Δr limits cap the growth per
    /// step, so a scaled run may need a lower rate.
    pub area_rate: Option<f64>,
}

/// Parse `d[:target[:mass_scale[:area_rate]]]` (e.g. `30:0.0025:216:20`);
/// the target defaults to 10 %, the mass scale to 1, the area rate to the
/// pipeline's.
pub fn parse_resolution(s: &str) -> Result<Resolution> {
    let mut parts = s.split(':');
    let d = parts.next().unwrap_or_default();
    let t = parts.next();
    let m = parts.next();
    let a = parts.next();
    if parts.next().is_some() {
        bail!("--resolutions `{s}`: at most four fields, divisor:target:mass_scale:area_rate");
    }
    let area_rate = match a {
        Some(a) => {
            let v: f64 = a
                .trim()
                .parse()
                .with_context(|| format!("--resolutions `{s}`: `{a}` is not a number"))?;
            if !(v > 0.0 && v.is_finite()) {
                bail!("--resolutions `{s}`: the area rate {v} must be positive");
            }
            Some(v)
        }
        None => None,
    };
    let mass_scale: f64 = match m {
        Some(m) => m
            .trim()
            .parse()
            .with_context(|| format!("--resolutions `{s}`: `{m}` is not a number"))?,
        None => 1.0,
    };
    if !(1.0..=1e6).contains(&mass_scale) {
        bail!("--resolutions `{s}`: the mass scale {mass_scale} must be in [1, 1e6]");
    }
    let divisor: f64 = d
        .trim()
        .parse()
        .with_context(|| format!("--resolutions `{s}`: `{d}` is not a number"))?;
    let target: f64 = match t {
        Some(t) => t
            .trim()
            .parse()
            .with_context(|| format!("--resolutions `{s}`: `{t}` is not a number"))?,
        None => STUDY_TARGET,
    };
    if !(1.0..=200.0).contains(&divisor) {
        bail!("--resolutions `{s}`: the divisor {divisor} must be in [1, 200]");
    }
    if !(target > 0.0 && target <= STUDY_TARGET) {
        bail!("--resolutions `{s}`: the target {target} must be in (0, {STUDY_TARGET}]");
    }
    Ok(Resolution {
        divisor,
        target,
        mass_scale,
        area_rate,
    })
}

/// A binary to time, under a label for the table.
#[derive(Clone, Debug)]
pub struct Binary {
    pub label: String,
    pub path: PathBuf,
}

/// What one binary measured at one resolution (best round).
#[derive(Clone, Debug)]
pub struct ResolutionRow {
    pub binary: String,
    pub divisor: f64,
    pub target: f64,
    pub mass_scale: f64,
    pub area_rate: Option<f64>,
    pub grains: usize,
    pub disks: usize,
    pub steps: u64,
    pub particle_steps: f64,
    /// Best wall time over the rounds, s.
    pub wall_s: f64,
    /// Wall times of every round, s.
    pub rounds_s: Vec<f64>,
    /// Predicted growth to 10 %: steps, disks, wall time (s).
    pub full_steps: f64,
    pub full_disks: f64,
    pub full_s: f64,
    /// The grains' void ratio after growth minus before (a study
    /// observable: how far the hydrate pushed the grains apart).
    pub void_ratio_rise: f64,
    /// RMS displacement of the grains during growth, in smallest grain
    /// radii (agitation noise plus the push).
    pub grain_rms_shift: f64,
}

impl ResolutionRow {
    pub fn particle_steps_per_s(&self) -> f64 {
        self.particle_steps / self.wall_s
    }

    /// The oedometer study's two growths to 10 %, s.
    pub fn study_growth_s(&self) -> f64 {
        2.0 * self.full_s
    }
}

/// The label of this binary in the table.
pub const THIS: &str = "this";

/// The grains' void ratio rise and RMS displacement (in smallest radii)
/// from `before` to `after` (the grains are the first particles of both:
/// hydrate is appended).
pub(crate) fn grain_change(
    before: &crate::model::Scene,
    after: &crate::model::Scene,
) -> (f64, f64) {
    let n = before.particles.len();
    let p = &before.particles;
    let grain_area: f64 = (0..n)
        .map(|i| std::f64::consts::PI * p.radius[i] * p.radius[i])
        .sum();
    let e = |s: &crate::model::Scene| s.box_area() / grain_area - 1.0;
    let r_min = p.radius.iter().cloned().fold(f64::INFINITY, f64::min);
    let ms: f64 = (0..n)
        .map(|i| (after.particles.pos[i] - p.pos[i]).norm_squared())
        .sum::<f64>()
        / n as f64;
    (e(after) - e(before), ms.sqrt() / r_min)
}

fn copy_dir(from: &Path, to: &Path) -> Result<()> {
    std::fs::create_dir_all(to).with_context(|| format!("creating {}", to.display()))?;
    for e in std::fs::read_dir(from).with_context(|| format!("reading {}", from.display()))? {
        let e = e?;
        let target = to.join(e.file_name());
        if e.file_type()?.is_dir() {
            copy_dir(&e.path(), &target)?;
        } else {
            std::fs::copy(e.path(), &target)
                .with_context(|| format!("copying {}", e.path().display()))?;
        }
    }
    Ok(())
}

/// Run `bin run pipeline …` and return the checkpoint id of `stage`.
fn run_stage(
    bin: &Path,
    pipeline: &Path,
    cache: &Path,
    scale: &str,
    threads: usize,
    sets: &[String],
    stage: &str,
) -> Result<String> {
    let mut c = Command::new(bin);
    c.arg("run")
        .arg(pipeline)
        .args(["--scale", scale, "--quiet", "--until", stage])
        .arg("--cache")
        .arg(cache)
        .args(["--threads", &threads.to_string()]);
    for s in sets {
        c.args(["--set", s]);
    }
    let out = c
        .output()
        .with_context(|| format!("starting {}", bin.display()))?;
    if !out.status.success() {
        bail!(
            "{} run {} failed: {}",
            bin.display(),
            pipeline.display(),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    stdout
        .lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            (w.next() == Some(stage)).then(|| w.nth(1).map(str::to_string))?
        })
        .next()
        .with_context(|| format!("no line for stage `{stage}` in the output: {stdout}"))
}

/// What to measure: every resolution with every binary, `rounds`
/// interleaved rounds, the pipeline at `scale` on `threads` threads.
pub struct Plan<'a> {
    pub binaries: &'a [Binary],
    pub resolutions: &'a [Resolution],
    pub rounds: usize,
    pub scale: &'a str,
    pub threads: usize,
    pub pipeline: &'a Path,
}

/// Run the plan in a scratch directory (removed afterwards).
pub fn measure(plan: &Plan) -> Result<Vec<ResolutionRow>> {
    let work = std::env::temp_dir().join(format!("clathrate-resolution-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    let result = measure_in(&work, plan);
    let _ = std::fs::remove_dir_all(&work);
    result
}

fn measure_in(work: &Path, plan: &Plan) -> Result<Vec<ResolutionRow>> {
    let &Plan {
        binaries,
        resolutions,
        scale,
        threads,
        pipeline,
        ..
    } = plan;
    // Each binary's settled cell, computed once (cache keys differ between
    // builds, so each has its own).
    let mut bases = Vec::new();
    for (b, bin) in binaries.iter().enumerate() {
        let base = work.join(format!("base-{b}"));
        let id = run_stage(&bin.path, pipeline, &base, scale, threads, &[], "settle")?;
        let settled = Cache::new(&base).load(&id)?.scene;
        bases.push((base, settled));
    }
    let mut rows = Vec::new();
    print_header();
    for res in resolutions {
        // A failed resolution (a rate the Δr limits refuse, say) is
        // reported and the others still run.
        match measure_one(work, plan, &bases, res) {
            Ok(done) => {
                for r in &done {
                    print_row(r);
                }
                rows.extend(done);
            }
            Err(e) => crate::say!(
                "r_max 1/{} target {} mass {}: failed: {e:#}",
                res.divisor,
                res.target,
                res.mass_scale
            ),
        }
    }
    Ok(rows)
}

/// One resolution with every binary that can run it.
fn measure_one(
    work: &Path,
    plan: &Plan,
    bases: &[(PathBuf, crate::model::Scene)],
    res: &Resolution,
) -> Result<Vec<ResolutionRow>> {
    let &Plan {
        binaries,
        rounds,
        scale,
        threads,
        pipeline,
        ..
    } = plan;
    let mut rows = Vec::new();
    let mut sets = vec![
        format!("grow.max_radius={:e}", R_MIN / res.divisor),
        format!("grow.target_area_fraction={}", res.target),
    ];
    if res.mass_scale != 1.0 {
        sets.push(format!("grow.mass_scale={:e}", res.mass_scale));
    }
    if let Some(a) = res.area_rate {
        sets.push(format!("grow.area_rate={a:e}"));
    }
    // A binary of another release may not know `mass_scale`.
    let runs: Vec<usize> = (0..binaries.len())
        .filter(|&b| res.mass_scale == 1.0 || binaries[b].label == THIS)
        .collect();
    let mut times = vec![Vec::new(); binaries.len()];
    let mut last: Vec<Option<(String, PathBuf)>> = vec![None; binaries.len()];
    for round in 0..rounds {
        // Alternate which binary goes first.
        let order: Vec<usize> = if round % 2 == 0 {
            runs.clone()
        } else {
            runs.iter().rev().cloned().collect()
        };
        for b in order {
            let dir = work.join(format!("run-{b}-{round}-{}", res.divisor));
            copy_dir(&bases[b].0, &dir)?;
            let t0 = Instant::now();
            let id = run_stage(
                &binaries[b].path,
                pipeline,
                &dir,
                scale,
                threads,
                &sets,
                "grow",
            )?;
            times[b].push(t0.elapsed().as_secs_f64());
            if let Some((_, old)) = last[b].replace((id, dir)) {
                let _ = std::fs::remove_dir_all(old);
            }
        }
    }
    for &b in &runs {
        let bin = &binaries[b];
        let (id, dir) = last[b].clone().expect("at least one round");
        let cache = Cache::new(&dir);
        let grown = cache.load(&id)?.scene;
        let settled = &bases[b].1;
        let (settle_step, grains) = (settled.step, settled.particles.len());
        let recs: Vec<GrowthRecord> =
            crate::telemetry::read_records(&cache.telemetry(&id)?, TOPIC)?;
        let disks = grown.particles.len() - grains;
        let steps = grown.step - settle_step;
        // Particle-steps: the disk count between records, trapezoid.
        let mut particle_steps = 0.0;
        let (mut at, mut n_at) = (settle_step, 0.0);
        for r in &recs {
            let n = r.hydrate_disks as f64;
            particle_steps += (r.step - at) as f64 * (grains as f64 + 0.5 * (n + n_at));
            at = r.step;
            n_at = n;
        }
        particle_steps += (grown.step - at) as f64 * (grains as f64 + 0.5 * (disks as f64 + n_at));
        let wall_s = times[b].iter().cloned().fold(f64::INFINITY, f64::min);
        let k = STUDY_TARGET / res.target;
        let (full_steps, full_disks) = (steps as f64 * k, disks as f64 * k);
        let rest =
            (full_steps - steps as f64) * (grains as f64 + 0.5 * (disks as f64 + full_disks));
        let full_s = wall_s * (particle_steps + rest) / particle_steps;
        let (rise, shift) = grain_change(settled, &grown);
        rows.push(ResolutionRow {
            binary: bin.label.clone(),
            divisor: res.divisor,
            target: res.target,
            mass_scale: res.mass_scale,
            area_rate: res.area_rate,
            grains,
            disks,
            steps,
            particle_steps,
            wall_s,
            rounds_s: times[b].clone(),
            full_steps,
            full_disks,
            full_s,
            void_ratio_rise: rise,
            grain_rms_shift: shift,
        });
        let _ = std::fs::remove_dir_all(dir);
    }

    Ok(rows)
}

/// The table's header.
fn print_header() {
    crate::say!(
        "{:<10} {:>6} {:>7} {:>6} {:>5} {:>7} {:>7} {:>9} {:>10} {:>9} {:>11} {:>9} {:>11} {:>11} {:>9} {:>9}",
        "binary",
        "r_max",
        "target",
        "mass",
        "rate",
        "grains",
        "disks",
        "steps",
        "p-s/s",
        "wall s",
        "10% steps",
        "10% disks",
        "10% growth",
        "study grow",
        "Δe",
        "rms/r_min"
    );
}

/// One row of the table.
fn print_row(r: &ResolutionRow) {
    crate::say!(
        "{:<10} {:>6} {:>7} {:>6} {:>5} {:>7} {:>7} {:>9} {:>10.3e} {:>9.1} {:>11.3e} {:>9.0} {:>11} {:>11} {:>9.4} {:>9.4}",
        r.binary,
        format!("1/{}", r.divisor),
        r.target,
        r.mass_scale,
        r.area_rate.map_or("40".to_string(), |a| format!("{a}")),
        r.grains,
        r.disks,
        r.steps,
        r.particle_steps_per_s(),
        r.wall_s,
        r.full_steps,
        r.full_disks,
        hms(r.full_s),
        hms(r.study_growth_s()),
        r.void_ratio_rise,
        r.grain_rms_shift
    );
}

/// Seconds as h:mm:ss.
pub fn hms(s: f64) -> String {
    let s = s.round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolutions_parse_and_bad_ones_are_named() {
        assert_eq!(
            parse_resolution("30:0.0025").unwrap(),
            Resolution {
                divisor: 30.0,
                target: 0.0025,
                mass_scale: 1.0,
                area_rate: None
            }
        );
        assert_eq!(parse_resolution("5").unwrap().target, STUDY_TARGET);
        assert_eq!(parse_resolution("15:0.01:27").unwrap().mass_scale, 27.0);
        assert_eq!(
            parse_resolution("15:0.01:27:20").unwrap().area_rate,
            Some(20.0)
        );
        for (bad, says) in [
            ("x:0.1", "`x` is not a number"),
            ("5:y", "`y` is not a number"),
            ("0.5", "the divisor 0.5 must be in [1, 200]"),
            ("5:0.2", "the target 0.2 must be in (0, 0.1]"),
            ("5:0.1:0.5", "the mass scale 0.5 must be in [1, 1e6]"),
            ("5:0.1:2:3:4", "at most four fields"),
            ("5:0.1:2:-3", "the area rate -3 must be positive"),
        ] {
            let e = format!("{:#}", parse_resolution(bad).unwrap_err());
            assert!(e.contains(says), "{bad}: {e}");
        }
    }

    #[test]
    fn hms_formats_hours_minutes_seconds() {
        assert_eq!(hms(3725.4), "1:02:05");
        assert_eq!(hms(59.6), "0:01:00");
    }
}
