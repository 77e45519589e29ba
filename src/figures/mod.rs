//! Figures: one function per figure id, registered in `FIGURES`. Each writes
//! `<out>/<id>.png`, `<id>.svg` and `<id>.csv` (the plotted series). Figures
//! read cached checkpoints and telemetry; a missing input is produced by
//! running its pipeline through the cache (never by simulating here).

mod calculations;
mod calibration;
mod compression;
mod du_nouy;
pub mod hydrate_growth;
mod mie_potential;
mod perf;
mod plates;
pub mod plot;
mod random_ensemble;
pub mod scene_plot;
mod shells;

use crate::pipeline::{run_pipeline, Cache, RunOptions, Scale, StageResult};
use anyhow::{bail, Context, Result};
use std::path::PathBuf;

pub struct FigureContext {
    pub scale: Scale,
    pub out: PathBuf,
    pub cache: PathBuf,
    /// Folder with the pipeline files.
    pub pipelines: PathBuf,
    pub threads: Option<usize>,
    /// Budgets of every pipeline run.
    pub limits: crate::budget::Limits,
}

impl FigureContext {
    /// Run (or reuse from the cache) a pipeline; returns its stage results.
    pub fn pipeline(&self, file: &str) -> Result<Vec<StageResult>> {
        self.pipeline_with(file, &[])
    }

    /// The same with `--set` overrides (a sweep member; shares the cache,
    /// so stages before the first changed one are reused).
    pub fn pipeline_with(&self, file: &str, sets: &[String]) -> Result<Vec<StageResult>> {
        let mut o = RunOptions::new(&self.cache, self.scale);
        o.limits = self.limits;
        o.threads = self.threads;
        o.sets = sets.to_vec();
        run_pipeline(&self.pipelines.join(file), &o, |_| {})
    }

    pub fn cache(&self) -> Cache {
        Cache::new(&self.cache)
    }

    /// Id of a named stage's checkpoint in a pipeline's results.
    pub fn stage_id(results: &[StageResult], label: &str) -> Result<String> {
        results
            .iter()
            .find(|r| r.label == label)
            .map(|r| r.id.clone())
            .with_context(|| format!("pipeline has no stage `{label}`"))
    }
}

pub struct Figure {
    pub id: &'static str,
    pub caption: &'static str,
    pub make: fn(&FigureContext, &str) -> Result<()>,
}

/// Every figure this build can make, in catalogue order.
pub const FIGURES: &[Figure] = &[
    Figure {
        id: "t-f2",
        caption: "Methane hydrate phase boundary (seawater) with temperature profiles; stability-zone thickness vs water depth",
        make: calculations::stability_zone,
    },
    Figure {
        id: "p1-f3",
        caption: "The 2004 potential (n = 3, m = 6) with the spring force, 10 % overlap to 2 sigma",
        make: calculations::potential_2004,
    },
    Figure {
        id: "p2-f1",
        caption: "Effective range r_1/2 vs stiffness at contact for Mie exponent pairs 3..12",
        make: calculations::exponent_survey,
    },
    Figure {
        id: "p2-f2",
        caption: "Separating a close-packed array: each disk loses two of six neighbours",
        make: calculations::close_packed_separation,
    },
    Figure {
        id: "p2-f3",
        caption: "Mie 7-6 potential and force with the 4x overlap spring; two disks of 1 m diameter, gamma = 0.039 J/m2",
        make: mie_potential::potential_and_force,
    },
    Figure {
        id: "p2-f4",
        caption: "Stiffness vs distance of the chosen law and of the pure Mie 7-6 potential",
        make: mie_potential::stiffness,
    },
    Figure {
        id: "p2-f5",
        caption: "Splitting geometry (a) and area-fill / radius ratio vs number of children (b)",
        make: calculations::splitting,
    },
    Figure {
        id: "p2-f6",
        caption: "Probe disk pulled from a plane close-packed surface; shells shaded, force directions",
        make: shells::geometry,
    },
    Figure {
        id: "p2-f7",
        caption: "Separation energy vs number of shells: analytic points, DEM lines for several step counts",
        make: shells::energy_vs_shells,
    },
    Figure {
        id: "p2-f8",
        caption: "110 randomly assembled disks (size ratio 1.3), probe moved out, force directions",
        make: random_ensemble::snapshot,
    },
    Figure {
        id: "p2-f9",
        caption: "Energy to move the probe vs probe position",
        make: random_ensemble::energy_vs_position,
    },
    Figure {
        id: "p2-f10",
        caption: "Normalised extraction energy vs ensemble size (cutoff study) and vs probe size",
        make: random_ensemble::normalized_vs_size,
    },
    Figure {
        id: "p2-f11",
        caption: "du Nouy ring set-up: free agitated disks, rigid close-packed probe, meniscus",
        make: du_nouy::setup,
    },
    Figure {
        id: "p2-f12",
        caption: "Grey-shade plot of the attractive force per probe layer over time",
        make: du_nouy::layer_shades,
    },
    Figure {
        id: "p2-f13",
        caption: "Surface energy from the attractive and from the total force vs time",
        make: du_nouy::surface_energy,
    },
    Figure {
        id: "p2-f14",
        caption: "Moving average (500 values) of the surface energy",
        make: du_nouy::moving_averages,
    },
    Figure {
        id: "p2-f15",
        caption: "(a) histogram with normal fit, mean and sd; (b) autocorrelation with exponential fit and half-life",
        make: du_nouy::statistics,
    },
    Figure {
        id: "p1-f4",
        caption: "Hydrate grown in coarse sediment: force directions in the hydrate disks (pipeline pore_growth)",
        make: hydrate_growth::coarse,
    },
    Figure {
        id: "p1-f5",
        caption: "Hydrate grown in 5x finer sediment, same relative geometry and hydrate area",
        make: hydrate_growth::fine,
    },
    Figure {
        id: "p2-f16",
        caption: "Sand and silt after hydrate growth at one scale bar (a, b) and pore details (c, d), with roundness and grain-displacement measures",
        make: hydrate_growth::sand_and_silt,
    },
    Figure {
        id: "perf-mie-cutoff",
        caption: "Mie cutoff: interaction partners per disk (cost) vs separation-energy error",
        make: perf::cutoff_tradeoff,
    },
    Figure {
        id: "perf-pareto",
        caption: "Runtime against error: compressed packing (time-step safety, mass scaling) and close-packed shells (cutoff, step count)",
        make: perf::pareto,
    },
    Figure {
        id: "p3-f3",
        caption: "Host sediment preparation: (a) random disks, (b) three-disk plates within +-30 deg, (c) compressed",
        make: plates::preparation,
    },
    Figure {
        id: "p3-f4",
        caption: "Shear box calibration: (a) sample with contact forces, (b) shear stress vs displacement, (c) Mohr-Coulomb envelopes, (d) micro to macro",
        make: calibration::shear_calibration,
    },
    Figure {
        id: "c-compress",
        caption: "Void ratio vs vertical stress during oedometric servo compression (pipeline oedometer)",
        make: compression::void_ratio_vs_stress,
    },
    Figure {
        id: "c-sample",
        caption: "Compressed sample with contact force chains (line width ~ normal force)",
        make: compression::sample,
    },
];

/// Make the figures named in `only` (all when empty).
pub fn generate(ctx: &FigureContext, only: &[String], mut report: impl FnMut(&str)) -> Result<()> {
    for id in only {
        if !FIGURES.iter().any(|f| f.id == id) {
            let known: Vec<&str> = FIGURES.iter().map(|f| f.id).collect();
            bail!("unknown figure id `{id}` (known: {})", known.join(", "));
        }
    }
    std::fs::create_dir_all(&ctx.out).with_context(|| format!("creating {}", ctx.out.display()))?;
    for f in FIGURES {
        if only.is_empty() || only.iter().any(|o| o == f.id) {
            (f.make)(ctx, f.id).with_context(|| format!("figure {}", f.id))?;
            report(f.id);
        }
    }
    Ok(())
}
