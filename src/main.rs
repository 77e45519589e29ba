//! Command-line interface: parse, call the library, print.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use clathrate::analysis::Summary;
use clathrate::pipeline::{diff::diff, run_pipeline, Cache, Checkpoint, RunOptions, Scale};
use std::path::PathBuf;

/// Counts heap use for the benchmark's bytes-per-particle column.
#[global_allocator]
static ALLOC: clathrate::bench::memory::PeakAlloc = clathrate::bench::memory::PeakAlloc;
use std::process::ExitCode;

use clathrate::error::bad_input;

const EXIT_CODES: &str = "Exit codes:
  0  success
  1  `diff`: the checkpoints differ; `status`: not every stage is cached
  2  bad input: a pipeline file, a parameter, --set, --until, --threads, an argument
  3  over budget: a stage would exceed --max-particles, --max-memory or --max-steps
  4  cache trouble: a corrupt, misnamed or foreign checkpoint or telemetry file
  5  unstable simulation: NaN, runaway motion or overlap beyond the bound
  6  any other failure (I/O, a figure that could not be drawn)
  7  paused: --stop-after was reached; a stage saved an in-stage snapshot,
     and the same command continues from it";

#[derive(Parser)]
#[command(
    name = "clathrate",
    version,
    about = "Deterministic DEM of gas hydrate in marine sediment",
    after_help = EXIT_CODES
)]
struct Cli {
    /// No progress display (it is shown only when stdout and stderr are
    /// terminals, on stderr).
    #[arg(long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

/// Budgets checked before anything steps (defaults: 10⁷ particles, three
/// quarters of the machine's memory, 10⁹ steps per stage).
#[derive(clap::Args, Clone, Debug)]
struct LimitArgs {
    /// Most particles a stage may hold.
    #[arg(long, value_name = "N")]
    max_particles: Option<f64>,
    /// Most memory a stage may need (e.g. 8G, 512M).
    #[arg(long, value_name = "SIZE")]
    max_memory: Option<String>,
    /// Most steps a stage may take.
    #[arg(long, value_name = "N")]
    max_steps: Option<f64>,
}

impl LimitArgs {
    fn limits(&self) -> Result<clathrate::budget::Limits> {
        let mut l = clathrate::budget::Limits::default();
        if let Some(n) = self.max_particles {
            if n.is_nan() || n <= 0.0 {
                return Err(bad_input(format!("--max-particles {n} must be > 0")));
            }
            l.max_particles = n;
        }
        if let Some(m) = &self.max_memory {
            l.max_memory = clathrate::budget::parse_bytes(m)
                .map_err(|e| bad_input(format!("--max-memory {m}: {e:#}")))?;
        }
        if let Some(n) = self.max_steps {
            if n.is_nan() || n <= 0.0 {
                return Err(bad_input(format!("--max-steps {n} must be > 0")));
            }
            l.max_steps = n;
        }
        Ok(l)
    }
}

/// In-stage snapshots of long stages (`grow`): saved every so often so a
/// killed run loses little, and a wall-time limit after which the stage
/// stops at a safe point with a snapshot (exit 7); the same command then
/// continues it. Neither changes any result.
#[derive(clap::Args, Clone, Debug)]
struct SnapshotArgs {
    /// Wall seconds between in-stage snapshots (0: at every safe point).
    #[arg(long, value_name = "SECS", default_value_t = 300.0)]
    snapshot_every: f64,
    /// Save no in-stage snapshots.
    #[arg(long, conflicts_with = "stop_after")]
    no_snapshots: bool,
    /// Stop at the first safe point of a long stage after this many wall
    /// seconds of the command, with a snapshot (exit 7); rerun the command
    /// to continue.
    #[arg(long, value_name = "SECS")]
    stop_after: Option<f64>,
}

impl SnapshotArgs {
    fn policy(&self) -> Result<clathrate::stages::resume::SnapshotPolicy> {
        let secs = |flag: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(std::time::Duration::from_secs_f64(v))
            } else {
                Err(bad_input(format!(
                    "{flag} {v}: must be a number of seconds ≥ 0"
                )))
            }
        };
        Ok(clathrate::stages::resume::SnapshotPolicy {
            every: if self.no_snapshots {
                None
            } else {
                Some(secs("--snapshot-every", self.snapshot_every)?)
            },
            // From now: the command's start, not each stage's.
            stop_at: self
                .stop_after
                .map(|v| secs("--stop-after", v).map(|d| std::time::Instant::now() + d))
                .transpose()?,
        })
    }
}

/// The `figures` arguments.
#[derive(clap::Args)]
struct FiguresArgs {
    #[arg(long = "only", value_name = "ID")]
    only: Vec<String>,
    #[arg(long, value_enum, default_value = "smoke")]
    scale: Scale,
    /// Output folder (default `figures` at full scale, `figures/smoke`
    /// at smoke scale, so a smoke run never overwrites the committed
    /// full-scale figures).
    #[arg(long)]
    out: Option<PathBuf>,
    #[arg(long, default_value = "data/cache")]
    cache: PathBuf,
    /// Folder holding the pipeline files.
    #[arg(long, default_value = "pipeline")]
    pipelines: PathBuf,
    #[arg(long)]
    threads: Option<usize>,
    /// Independent figures and sweep members run this many at a time,
    /// sharing the cache (bytes identical to --jobs 1); each run gets
    /// `threads / jobs` worker threads unless --threads says otherwise.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    #[command(flatten)]
    limits: LimitArgs,
    #[command(flatten)]
    snapshots: SnapshotArgs,
}

#[derive(Subcommand)]
enum Command {
    /// Run a pipeline; prints `<stage> <hit|miss> <checkpoint-id>` per stage.
    Run {
        pipeline: PathBuf,
        #[arg(long, value_enum, default_value = "smoke")]
        scale: Scale,
        /// Override a parameter: STAGE.KEY=VALUE (re-runs that stage and later ones).
        #[arg(long = "set", value_name = "STAGE.KEY=VALUE")]
        sets: Vec<String>,
        /// Stop after this stage.
        #[arg(long)]
        until: Option<String>,
        #[arg(long, default_value = "data/cache")]
        cache: PathBuf,
        /// Worker threads (results are identical for any count).
        #[arg(long)]
        threads: Option<usize>,
        #[command(flatten)]
        limits: LimitArgs,
        #[command(flatten)]
        snapshots: SnapshotArgs,
    },
    /// For each stage: hit, or miss and why (which params, parent or code
    /// fingerprint differ from the nearest cached run). Runs nothing.
    Status {
        pipeline: PathBuf,
        #[arg(long, value_enum, default_value = "smoke")]
        scale: Scale,
        #[arg(long = "set", value_name = "STAGE.KEY=VALUE")]
        sets: Vec<String>,
        #[arg(long, default_value = "data/cache")]
        cache: PathBuf,
    },
    /// Write the stage runs of a pipeline (and of a sweep) as a Snakefile:
    /// one job per stage run, named by its chain key, sharing the cache.
    Plan {
        pipeline: PathBuf,
        #[arg(long, value_enum, default_value = "smoke")]
        scale: Scale,
        #[arg(long = "set", value_name = "STAGE.KEY=VALUE")]
        sets: Vec<String>,
        /// A swept param: every combination of the sweeps is a member.
        #[arg(long = "sweep", value_name = "STAGE.KEY=V1,V2,...")]
        sweeps: Vec<String>,
        /// Where to write the Snakefile (`-`: standard output; a symbolic link
        /// is written through, to its target).
        #[arg(long, value_name = "FILE")]
        snakemake: PathBuf,
        /// The cache every job shares (as the jobs will see the path).
        #[arg(long, default_value = "data/cache")]
        cache: String,
    },
    /// Show a checkpoint (path or id prefix in the cache).
    Inspect {
        checkpoint: String,
        /// Print provenance, summary and the particle table as JSON.
        #[arg(long)]
        json: bool,
        #[arg(long, default_value = "data/cache")]
        cache: PathBuf,
    },
    /// Write a checkpoint for ParaView: particles and contacts as VTK
    /// PolyData (.vtp), its telemetry as CSV.
    Export {
        checkpoint: String,
        /// Folder for `<id>-particles.vtp`, `<id>-contacts.vtp`, `<id>-telemetry.csv`.
        #[arg(long, value_name = "DIR")]
        vtk: PathBuf,
        #[arg(long, default_value = "data/cache")]
        cache: PathBuf,
    },
    /// Compare two checkpoints; exit 0 identical, 1 different, ≥ 2 error.
    Diff {
        a: String,
        b: String,
        #[arg(long, default_value = "data/cache")]
        cache: PathBuf,
    },
    /// Regenerate figures (PNG + SVG + CSV), running pipelines as needed.
    Figures(FiguresArgs),
    /// Benchmark the kernels: particle-steps/s, ns per interaction, memory, ratios
    Bench {
        /// Particle counts of the granular cases.
        #[arg(long, value_delimiter = ',', default_value = "10000,40000")]
        sizes: Vec<usize>,
        #[arg(long, value_delimiter = ',', default_value = "1,2")]
        threads: Vec<usize>,
        /// Steps per timed block (the best block counts).
        #[arg(long, default_value_t = 200)]
        steps: u64,
        /// Which groups: granular, features, skin, mie, growth (default all),
        /// growth-resolution (not in the default: it grows hydrate in the
        /// oedometer cell at several disk sizes, tens of minutes) and skins
        /// (not in the default: a cached scene, `--checkpoint`, stepped at
        /// each of `--skins` for `--steps` steps, interleaved `--rounds`).
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "granular,features,skin,mie,growth"
        )]
        only: Vec<String>,
        /// growth-resolution: a second binary (e.g. the previous release's)
        /// timed on the same runs in interleaved rounds.
        #[arg(long)]
        baseline: Option<PathBuf>,
        /// growth-resolution: interleaved rounds per resolution (best counts).
        #[arg(long, default_value_t = 2)]
        rounds: usize,
        /// growth-resolution: `divisor[:target[:mass_scale[:area_rate]]]` —
        /// hydrate r_max = r_min / divisor, grown to `target` of the grain
        /// area (below 0.1: extrapolated to 0.1), `grow.mass_scale`
        /// (default 1), `grow.area_rate` (default the pipeline's 40/s).
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "5:0.1,10:0.025,15:0.01,30:0.0025"
        )]
        resolutions: Vec<String>,
        /// growth-resolution: the pipeline's scale (smoke for a quick look).
        #[arg(long, value_enum, default_value = "full")]
        resolution_scale: Scale,
        /// skins: the cached scene to step (path or id prefix in `--cache`).
        #[arg(long, value_name = "ID")]
        checkpoint: Option<String>,
        /// skins: `mie:contact` Verlet skins in smallest radii, e.g. `2:2`.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "2:2,1:2,0.5:2,0.25:2,1:1,0.5:0.5"
        )]
        skins: Vec<String>,
        /// skins: the cache holding `--checkpoint`.
        #[arg(long, default_value = "data/cache")]
        cache: PathBuf,
        /// Also print the Mie cutoff and time-step error tables.
        #[arg(long)]
        errors: bool,
        /// Tab-separated rows (for scripts) instead of the table.
        #[arg(long)]
        tsv: bool,
    },
}

fn inspect(what: &str, json: bool, cache: &Cache) -> Result<()> {
    let (bytes, id) = cache.resolve(what)?;
    let c = Checkpoint::decode(&bytes).with_context(|| format!("checkpoint {id}"))?;
    let summary = Summary::of(&c.scene);
    if json {
        let p = &c.scene.particles;
        let table: Vec<serde_json::Value> = (0..p.len())
            .map(|i| {
                serde_json::json!({
                    "id": p.id[i], "kind": c.scene.kind_name(p.kind[i]), "x": p.pos[i].x, "y": p.pos[i].y,
                    "r": p.radius[i], "vx": p.vel[i].x, "vy": p.vel[i].y, "omega": p.omega[i],
                    "fixed": p.fixed[i],
                })
            })
            .collect();
        let params: serde_json::Value = serde_json::from_str(&c.provenance.params_json)?;
        let out = serde_json::json!({
            "id": id,
            "format_version": c.format_version,
            "encoding": c.encoding,
            "provenance": {
                "stage": c.provenance.stage, "params": params, "parent": c.provenance.parent,
                "code_fingerprint": c.provenance.code_fingerprint, "code_version": c.provenance.code_version,
            },
            "summary": summary,
            "kinds": c.scene.describe_kinds(),
            "laws": c.scene.describe_laws(),
            "fixes": c.scene.fixes.iter()
                .map(|f| serde_json::json!({"tag": f.tag(), "what": f.describe(&c.scene)}))
                .collect::<Vec<_>>(),
            "particles": table,
        });
        clathrate::say!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        let s = &summary;
        clathrate::say!("checkpoint   {id}");
        clathrate::say!(
            "stage        {} (parent {})",
            c.provenance.stage,
            c.provenance.parent.as_deref().unwrap_or("none")
        );
        clathrate::say!(
            "code         {} v{}",
            c.provenance.code_fingerprint,
            c.provenance.code_version
        );
        match c.derived_fields() {
            [] => clathrate::say!("format       {}", c.format_version),
            f => clathrate::say!(
                "format       {} (read by the legacy reader; {} derived)",
                c.format_version,
                f.join(", ")
            ),
        }
        clathrate::say!("kinds        {}", c.scene.describe_kinds().join("; "));
        clathrate::say!("laws         {}", c.scene.describe_laws().join("; "));
        let fixes: Vec<String> = c.scene.fixes.iter().map(|f| f.describe(&c.scene)).collect();
        clathrate::say!(
            "fixes        {}",
            if fixes.is_empty() {
                "none".to_string()
            } else {
                fixes.join("; ")
            }
        );
        clathrate::say!("step/time    {} / {:.6e} s", s.step, s.time);
        clathrate::say!("particles    {} {:?}", s.particles, s.per_kind);
        clathrate::say!("box          {:.6e} × {:.6e} m", s.box_width, s.box_height);
        clathrate::say!(
            "porosity     {:.6}  (void ratio {:.6})",
            s.porosity,
            s.void_ratio
        );
        clathrate::say!(
            "wall σ       xx {:.6e}  xy {:.6e}  yy {:.6e} Pa",
            s.wall_stress[0],
            s.wall_stress[1],
            s.wall_stress[2]
        );
        clathrate::say!(
            "contact σ    xx {:.6e}  xy {:.6e}  yy {:.6e} Pa",
            s.contact_stress[0],
            s.contact_stress[1],
            s.contact_stress[2]
        );
        clathrate::say!(
            "contacts     {} pair, {} wall; coordination {:.3}",
            s.pair_contacts,
            s.wall_contacts,
            s.coordination
        );
        clathrate::say!("kinetic E    {:.6e} J/m", s.kinetic_energy);
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    clathrate::progress::enable(!cli.quiet && clathrate::progress::terminal());
    let result: Result<ExitCode> = (|| match cli.command {
        Command::Run {
            pipeline,
            scale,
            sets,
            until,
            cache,
            threads,
            limits,
            snapshots,
        } => {
            let opts = RunOptions {
                scale,
                sets,
                until,
                cache,
                threads,
                limits: limits.limits()?,
                snapshots: snapshots.policy()?,
            };
            run_pipeline(&pipeline, &opts, |r| clathrate::say!("{r}"))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Inspect {
            checkpoint,
            json,
            cache,
        } => {
            inspect(&checkpoint, json, &Cache::new(cache))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Diff { a, b, cache } => diff_cmd(a, b, cache),
        Command::Status {
            pipeline,
            scale,
            sets,
            cache,
        } => {
            let mut opts = RunOptions::new(cache, scale);
            opts.sets = sets;
            let lines = clathrate::pipeline::status::status(&pipeline, &opts)?;
            for l in &lines {
                clathrate::say!("{l}");
            }
            // Like `diff`: 0 when everything is cached, 1 when a stage would run.
            Ok(if lines.iter().all(|l| l.hit.is_some()) {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            })
        }
        Command::Plan {
            pipeline,
            scale,
            sets,
            sweeps,
            snakemake,
            cache,
        } => plan_cmd(pipeline, scale, sets, sweeps, snakemake, cache),
        Command::Export {
            checkpoint,
            vtk,
            cache,
        } => export_cmd(checkpoint, vtk, cache),
        Command::Figures(args) => figures(args),
        Command::Bench {
            sizes,
            threads,
            steps,
            only,
            errors,
            tsv,
            baseline,
            rounds,
            resolutions,
            resolution_scale,
            checkpoint,
            skins,
            cache,
        } => bench(
            sizes,
            threads,
            steps,
            only,
            errors,
            tsv,
            (
                ResolutionArgs {
                    baseline,
                    rounds,
                    resolutions,
                    scale: resolution_scale,
                },
                SkinArgs {
                    checkpoint,
                    skins,
                    cache,
                },
            ),
        ),
    })();
    match result {
        Ok(code) => code,
        Err(e) => {
            clathrate::warn!("error: {e:#}");
            ExitCode::from(clathrate::error::exit_code(&e))
        }
    }
}

/// The growth-resolution group's options.
struct ResolutionArgs {
    baseline: Option<PathBuf>,
    rounds: usize,
    resolutions: Vec<String>,
    scale: Scale,
}

/// The options of `bench --only skins`.
struct SkinArgs {
    checkpoint: Option<String>,
    skins: Vec<String>,
    cache: PathBuf,
}

/// `bench --only skins`: a cached scene stepped at each skin setting.
fn bench_skins(threads: &[usize], steps: u64, rounds: usize, a: SkinArgs) -> Result<()> {
    use clathrate::bench::scene_skins;
    let id = a.checkpoint.ok_or_else(|| {
        bad_input("bench --only skins needs --checkpoint ID (a cached scene to step)")
    })?;
    if rounds == 0 {
        return Err(bad_input("--rounds 0: at least one round"));
    }
    let settings = a
        .skins
        .iter()
        .map(|s| scene_skins::parse_skins(s))
        .collect::<Result<Vec<_>>>()
        .map_err(|e| bad_input(format!("--skins: {e:#}")))?;
    let cache = Cache::new(a.cache);
    let (bytes, id) = cache.resolve(&id)?;
    let c = Checkpoint::decode(&bytes).with_context(|| format!("checkpoint {id}"))?;
    clathrate::say!(
        "skins (checkpoint {}, stage {}: {steps} steps per block, best of {rounds} interleaved rounds)",
        &id[..12.min(id.len())],
        c.provenance.stage
    );
    clathrate::say!(
        "{:>6} {:>8} {:>9} {:>4} {:>12} {:>11} {:>11} {:>12} {:>18}",
        "Mie",
        "contact",
        "particles",
        "thr",
        "p-s/s",
        "Mie bld/st",
        "cont bld/st",
        "Mie pairs/d",
        "state"
    );
    for &t in threads {
        for r in scene_skins::measure(&c.scene, &settings, steps, rounds, t)? {
            clathrate::say!(
                "{:>6} {:>8} {:>9} {:>4} {:>12.3e} {:>11.3} {:>11.3} {:>12.1} {:>18}",
                r.skins.mie,
                r.skins.contact,
                r.particles,
                r.threads,
                r.particle_steps_per_s,
                r.mie_builds_per_step,
                r.contact_builds_per_step,
                r.mie_pairs_per_disk,
                &r.state_digest[..16]
            );
        }
    }
    Ok(())
}

/// `bench --only growth-resolution`: the oedometer cell grown at each
/// resolution by this binary (and the baseline), interleaved.
fn bench_resolution(threads: &[usize], a: ResolutionArgs) -> Result<()> {
    use clathrate::bench::resolution::{self, Binary};
    if a.rounds == 0 {
        return Err(bad_input("--rounds 0: at least one round"));
    }
    let res = a
        .resolutions
        .iter()
        .map(|s| resolution::parse_resolution(s))
        .collect::<Result<Vec<_>>>()
        .map_err(|e| bad_input(format!("{e:#}")))?;
    let pipeline = PathBuf::from("pipeline/growth_resolution.toml");
    if !pipeline.is_file() {
        return Err(bad_input(format!(
            "growth-resolution needs {} (run it from the repository's top directory)",
            pipeline.display()
        )));
    }
    let mut binaries = vec![Binary {
        label: resolution::THIS.into(),
        path: std::env::current_exe().context("locating this binary")?,
    }];
    if let Some(b) = a.baseline {
        if !b.is_file() {
            return Err(bad_input(format!(
                "--baseline {}: no such file",
                b.display()
            )));
        }
        binaries.insert(
            0,
            Binary {
                label: "baseline".into(),
                path: b,
            },
        );
    }
    let scale = match a.scale {
        Scale::Smoke => "smoke",
        Scale::Full => "full",
    };
    for &t in threads {
        clathrate::say!(
            "growth-resolution ({scale} cell, {t} thread(s), best of {} interleaved rounds; r_max = r_min / divisor; below a 10 % target, extrapolated to 10 %)",
            a.rounds
        );
        // Rows are printed as each resolution completes.
        resolution::measure(&resolution::Plan {
            binaries: &binaries,
            resolutions: &res,
            rounds: a.rounds,
            scale,
            threads: t,
            pipeline: &pipeline,
        })?;
        clathrate::say!();
    }
    Ok(())
}

/// `bench`: the kernel groups asked for, then the error tables.
fn bench(
    sizes: Vec<usize>,
    threads: Vec<usize>,
    steps: u64,
    only: Vec<String>,
    errors: bool,
    tsv: bool,
    (resolution_args, skin_args): (ResolutionArgs, SkinArgs),
) -> Result<ExitCode> {
    use clathrate::bench::harness;
    if steps == 0 {
        return Err(bad_input(
            "--steps 0: a timed block needs at least one step",
        ));
    }
    // A benchmark is bounded like a stage: steps, particles and memory.
    const MAX_BENCH_STEPS: u64 = 10_000_000;
    if steps > MAX_BENCH_STEPS {
        return Err(bad_input(format!(
            "--steps {steps}: at most {MAX_BENCH_STEPS} per timed block"
        )));
    }
    let memory = clathrate::budget::physical_memory();
    let most = (0.5 * memory / clathrate::budget::BYTES_PER_PARTICLE) as usize;
    if let Some(n) = sizes.iter().find(|&&n| n < 100 || n > most) {
        return Err(bad_input(format!(
            "--sizes {n}: each granular size must be between 100 and {most} particles \
             (half of this machine's {} at {} bytes a particle)",
            clathrate::budget::human_bytes(memory),
            clathrate::budget::BYTES_PER_PARTICLE
        )));
    }
    if let Some(t) = threads
        .iter()
        .find(|&&t| t == 0 || t > clathrate::budget::max_threads())
    {
        return Err(bad_input(format!(
            "--threads {t}: each count must be between 1 and {} (four per core)",
            clathrate::budget::max_threads()
        )));
    }
    let mut cases = Vec::new();
    let mut growth = false;
    let mut resolution = false;
    let mut scene = false;
    for group in &only {
        match group.as_str() {
            "growth" => growth = true,
            "growth-resolution" => resolution = true,
            "skins" => scene = true,
            "granular" => cases.extend(harness::granular_cases(&sizes, &threads)),
            "features" => cases.extend(harness::feature_cases()),
            "mie" => cases.extend(harness::mie_cases(&threads)),
            "skin" => cases.extend(harness::skin_cases()),
            other => {
                return Err(bad_input(format!(
                    "unknown benchmark group `{other}` (granular, features, skin, mie, growth, growth-resolution, skins)"
                )))
            }
        }
    }
    if tsv {
        for r in harness::measure_all(&cases, steps) {
            clathrate::say!(
                "{}\t{}\t{}\t{}\t{:.4e}",
                r.group,
                r.label,
                r.particles,
                r.threads,
                r.particle_steps_per_s
            );
        }
        return Ok(ExitCode::SUCCESS);
    }
    clathrate::say!(
        "{} cores available; best of {} blocks of {steps} steps per case",
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        harness::BLOCKS
    );
    if !cases.is_empty() {
        let rows = harness::measure_all(&cases, steps);
        harness::print_table(&rows);
    }
    if growth {
        clathrate::say!();
        clathrate::say!("growth (grow stage step: expansion + engine step + splits; cluster in a ring of grains; best of 3 interleaved rounds of 20 steps)");
        clathrate::say!(
            "{:>8} {:>7} {:>4} {:>12} {:>16} {:>16} {:>12} {:>12} {:>11} {:>11}",
            "hydrate",
            "grains",
            "thr",
            "Mie pairs/d",
            "p-s/s split",
            "p-s/s no split",
            "splits/step",
            "µs/split",
            "Mie bld/st",
            "cont bld/st"
        );
        for &n in &[1_000usize, 10_000, 100_000] {
            for &t in &threads {
                let r = clathrate::bench::growth::measure(n, t, 20, 3);
                clathrate::say!(
                    "{:>8} {:>7} {:>4} {:>12.1} {:>16.3e} {:>16.3e} {:>12.2} {:>12.1} {:>11.2} {:>11.2}",
                    r.hydrate,
                    r.grains,
                    r.threads,
                    r.mie_pairs_per_disk,
                    r.particle_steps_per_s,
                    r.particle_steps_per_s_no_split,
                    r.splits_per_step,
                    r.us_per_split,
                    r.mie_builds_per_step,
                    r.contact_builds_per_step
                );
            }
        }
    }
    let rounds = resolution_args.rounds;
    if resolution {
        clathrate::say!();
        bench_resolution(&threads, resolution_args)?;
    }
    if scene {
        clathrate::say!();
        bench_skins(&threads, steps, rounds, skin_args)?;
    }
    if errors {
        clathrate::say!();
        clathrate::say!("{:<10} {:>26}", "Mie cutoff", "separation-energy error");
        for c in [2.5, 3.0, 4.0, 6.0] {
            clathrate::say!(
                "{:<10} {:>+26.3e}",
                format!("{c}σ"),
                clathrate::bench::cutoff_error(c)
            );
        }
        clathrate::say!();
        clathrate::say!("{:<12} {:>24}", "dt_safety", "max |ΔE| / well depth");
        for f in [0.05, 0.1, 0.2, 0.4, 0.8, 1.6] {
            clathrate::say!("{f:<12} {:>24.3e}", clathrate::bench::dt_error(f));
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `figures`: the figures asked for, `jobs` pipeline runs at a time.
fn figures(a: FiguresArgs) -> Result<ExitCode> {
    let FiguresArgs {
        only,
        scale,
        out,
        cache,
        pipelines,
        threads,
        jobs,
        limits,
        snapshots,
    } = a;
    if !(1..=clathrate::budget::max_threads()).contains(&jobs) {
        return Err(bad_input(format!(
            "--jobs {jobs} must be between 1 and {} (four per core)",
            clathrate::budget::max_threads()
        )));
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = match (threads, jobs) {
        (None, j) if j > 1 => Some((cores / j).max(1)),
        (t, _) => t,
    };
    let out = out.unwrap_or_else(|| match scale {
        Scale::Full => PathBuf::from("figures"),
        Scale::Smoke => PathBuf::from("figures/smoke"),
    });
    let ctx = clathrate::figures::FigureContext {
        scale,
        out,
        cache,
        pipelines,
        threads,
        limits: limits.limits()?,
        snapshots: snapshots.policy()?,
        jobs,
        slots: clathrate::figures::JobSlots::new(jobs),
    };
    clathrate::figures::generate(&ctx, &only, |id| clathrate::say!("figure {id}"))?;
    Ok(ExitCode::SUCCESS)
}

/// `diff`: exit 0 identical, 1 different.
fn diff_cmd(a: String, b: String, cache: PathBuf) -> Result<ExitCode> {
    let cache = Cache::new(cache);
    let (ba, ia) = cache.resolve(&a)?;
    let (bb, ib) = cache.resolve(&b)?;
    if ia == ib {
        clathrate::say!("identical: {ia}");
        return Ok(ExitCode::SUCCESS);
    }
    let ca = Checkpoint::decode(&ba).with_context(|| format!("checkpoint {ia}"))?;
    let cb = Checkpoint::decode(&bb).with_context(|| format!("checkpoint {ib}"))?;
    clathrate::say!("a: {ia}\nb: {ib}");
    for line in diff(&ca, &cb) {
        clathrate::say!("{line}");
    }
    Ok(ExitCode::from(1))
}

/// Where `plan --snakemake PATH` writes: through a symbolic link to its
/// target (the link kept), and only to a regular file or a new one — a
/// device, a directory or a FIFO is refused (`-` is standard output).
fn snakefile_target(path: &std::path::Path) -> Result<PathBuf> {
    let mut target = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&target) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&target)
                    .with_context(|| format!("reading the link {}", target.display()))?;
                target = match target.parent() {
                    Some(dir) if link.is_relative() => dir.join(link),
                    _ => link,
                };
            }
            Ok(m) if m.is_file() => return Ok(target),
            Ok(_) => {
                return Err(bad_input(format!(
                    "--snakemake {}: {} is not a regular file (use `-` for standard output)",
                    path.display(),
                    target.display()
                )))
            }
            Err(_) => return Ok(target),
        }
    }
    Err(bad_input(format!(
        "--snakemake {}: too many levels of symbolic links",
        path.display()
    )))
}

/// `plan --snakemake`: the stage runs of the members as a Snakefile.
fn plan_cmd(
    pipeline: PathBuf,
    scale: Scale,
    sets: Vec<String>,
    sweeps: Vec<String>,
    snakemake: PathBuf,
    cache: String,
) -> Result<ExitCode> {
    use clathrate::pipeline::plan;
    let members = plan::members(&sets, &sweeps)?;
    let jobs = plan::jobs(&pipeline, scale, &members)?;
    let exe = std::env::current_exe().context("locating the clathrate binary")?;
    let text = plan::snakefile(&jobs, &exe.to_string_lossy(), &pipeline, scale, &cache);
    if snakemake.as_os_str() == "-" {
        use std::io::Write as _;
        std::io::stdout()
            .write_all(text.as_bytes())
            .context("writing the Snakefile to standard output")?;
        return Ok(ExitCode::SUCCESS);
    }
    let target = snakefile_target(&snakemake)?;
    clathrate::pipeline::cache::atomic_write(&target, text.as_bytes())?;
    clathrate::say!(
        "{}: {} jobs for {} members",
        snakemake.display(),
        jobs.len(),
        members.len()
    );
    Ok(ExitCode::SUCCESS)
}

/// `export --vtk`: particles, contacts and telemetry for ParaView.
fn export_cmd(checkpoint: String, vtk: PathBuf, cache: PathBuf) -> Result<ExitCode> {
    let cache = Cache::new(cache);
    let (bytes, id) = cache.resolve(&checkpoint)?;
    let c = Checkpoint::decode(&bytes).with_context(|| format!("checkpoint {id}"))?;
    // A checkpoint given as a file outside the cache has no telemetry (said,
    // and no empty CSV written); a cached one whose telemetry is gone is an
    // error, not a header-only CSV.
    let cached = cache.checkpoint_path(&id).is_file();
    let records = match cache.telemetry(&id) {
        Ok(t) => Some(clathrate::telemetry::read_scalars(&t)?),
        Err(_) if !cache.telemetry_path(&id).exists() && !cached => {
            clathrate::warn!(
                "warning: checkpoint {} is not in the cache {}: no telemetry to export, particles and contacts only",
                &id[..12.min(id.len())],
                cache.root.display()
            );
            None
        }
        Err(_) if !cache.telemetry_path(&id).exists() => {
            return Err(clathrate::error::Error::Cache(format!(
                "checkpoint {id} is cached but its telemetry {} is missing; rerun the \
                 stage that made it (its run record then recomputes the entry)",
                cache.telemetry_path(&id).display()
            ))
            .into())
        }
        Err(e) => return Err(e),
    };
    for path in clathrate::export::export(&c.scene, records.as_deref(), &id, &vtk)? {
        clathrate::say!("{}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
