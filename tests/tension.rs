//! Stage `tension` (issue 18, item 4): the Kirkwood–Buff slab and the
//! Laplace drops of the hydrate fluid.
//!
//! Smoke scale (seconds): the measures are finite, a drop stays one round
//! body, the flat slab is in mechanical balance (P_N in the interface
//! zones equals the bulk's within three standard errors), and a rerun and
//! a two-thread run give the same records bit for bit.
//!
//! Full scale (`cargo test --release --test tension -- --ignored`, about
//! 30 minutes on one core): the growth state and seeds of
//! `pipeline/tension_growth_state.toml` (the flow-keeping thermostat at
//! 0.3 well depths and the correction calibrated there on other seeds;
//! under the thesis' kicks the drops keep the pressure they were cut
//! with, README), the Kirkwood–Buff γ within 10 % of the input γ after
//! calibration, and the Laplace slope within 10 % of the Kirkwood–Buff γ.

use clathrate::analysis::statistics::line_fit;
use clathrate::experiments::tension::{measure_drop, measure_slab, TensionParams};
use clathrate::pipeline::{PipelineSpec, Scale};
use clathrate::registry::StageParams;

mod common;

fn smoke() -> TensionParams {
    common::smoke_tension()
}

fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn the_smoke_slab_is_balanced_and_reruns_bit_for_bit() {
    let p = smoke();
    let (slab, _) = measure_slab(&p, 1).unwrap();
    assert!(
        slab.gamma_kb.is_finite() && slab.gamma_kb_se > 0.0,
        "{slab:?}"
    );
    assert!(
        slab.p_normal_interface_minus_bulk.abs() < 3.0 * slab.p_normal_interface_minus_bulk_se,
        "P_N not flat: {} ± {} Pa",
        slab.p_normal_interface_minus_bulk,
        slab.p_normal_interface_minus_bulk_se
    );
    assert!(slab.rho_liquid > 10.0 * slab.rho_vapour, "{slab:?}");
    let again = with_threads(2, || measure_slab(&p, 1).unwrap().0);
    assert!(again == slab, "rerun on two threads differs");
}

#[test]
fn a_smoke_drop_stays_one_round_body() {
    let p = smoke();
    let (d, _) = measure_drop(&p, 8.0, 1).unwrap();
    assert!(d.body > 0.95 * d.disks as f64, "{d:?}");
    // An 87-disk drop's shape fluctuates: the end-of-hold aspect ratio
    // reads 1.41 here, 1.16–1.57 for the full-scale 10 r_max drops.
    assert!(d.aspect_ratio < 1.6, "{d:?}");
    assert!(d.dp.is_finite() && d.dp_se > 0.0, "{d:?}");
    // The equimolar radius is near the radius asked for (the lattice's
    // spacing is close to the liquid's).
    let r_set = 8.0 * p.r_max;
    assert!((d.radius / r_set - 1.0).abs() < 0.15, "{d:?}");
}

#[test]
fn the_smoke_slab_under_rescaling_is_balanced_at_the_target_temperature() {
    let mut p = smoke();
    p.thermostat = clathrate::model::Thermostat::Rescale;
    let (slab, _) = measure_slab(&p, 1).unwrap();
    assert!(
        slab.p_normal_interface_minus_bulk.abs() < 3.0 * slab.p_normal_interface_minus_bulk_se,
        "P_N not flat: {} ± {} Pa",
        slab.p_normal_interface_minus_bulk,
        slab.p_normal_interface_minus_bulk_se
    );
    // k_B T per disk of the band at the target (0.4 well depths) within
    // 5 %; the kicks' band reads ≈ 0.90 of it.
    let target = p.agitation * p.law().well_depth();
    let t = slab.kinetic_temperature / target;
    assert!((t - 1.0).abs() < 0.05, "band temperature {t} of the target");
    // The capillary-wave tension is finite and positive, its modes fall
    // with q (⟨|h_k|²⟩ ∝ 1/k² for a free interface).
    assert!(slab.gamma_capillary > 0.0 && slab.gamma_capillary.is_finite());
    let h = &slab.capillary_spectrum;
    assert!(h[0] > h[1] && h[1] > h[2], "spectrum {h:?}");
}

#[test]
#[ignore = "full scale, about 30 minutes on one core: the growth state's pipeline (README, Hydrate surface tension)"]
fn mechanical_tensions_agree_with_each_other_and_the_input_after_calibration() {
    let spec = PipelineSpec::load(
        std::path::Path::new("pipeline/tension_growth_state.toml"),
        Scale::Full,
        &[],
    )
    .unwrap();
    let StageParams::Tension(p) = &spec.stages[0].params else {
        panic!("tension_growth_state.toml's first stage is not a tension stage");
    };
    let mut kb = Vec::new();
    let mut pts = Vec::new();
    for &seed in &p.seeds {
        kb.push(measure_slab(p, seed).unwrap().0.gamma_kb);
        for &r in &p.radii {
            let d = measure_drop(p, r, seed).unwrap().0;
            pts.push((1.0 / d.radius, d.dp));
        }
    }
    let n = kb.len() as f64;
    let kb_mean = kb.iter().sum::<f64>() / n;
    let fit = line_fit(&pts).unwrap();
    eprintln!(
        "Kirkwood–Buff {kb_mean:.5}, Laplace slope {:.5} ± {:.5}, input {}",
        fit.slope, fit.slope_ci95, p.gamma
    );
    assert!(
        (kb_mean / p.gamma - 1.0).abs() < 0.10,
        "KB {kb_mean} vs input {}",
        p.gamma
    );
    assert!(
        (fit.slope / kb_mean - 1.0).abs() < 0.10,
        "Laplace {} vs KB {kb_mean}",
        fit.slope
    );
}
