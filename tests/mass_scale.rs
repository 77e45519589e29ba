//! Density (mass) scaling of the hydrate (`grow.mass_scale`, issue 19).
//!
//! Heavier disks take a √M longer critical time step, and per step they
//! move exactly as before: the agitation sets a kinetic energy (speeds
//! ∝ 1/√M), accelerations are F/(M m), and the time step is √M longer, so
//! v·dt and a·dt² are unchanged; the growth limits Δr_E (an energy) and
//! Δr_t (½ k Δr_E dt²/m) are too. So the hydrate's configurations — and
//! with them γ, the Laplace pressure and the fluid criterion, which are
//! averages over configurations — are those of the unscaled hydrate, step
//! for step, to rounding. What scaling does change is what happens per
//! second: the growth per step (the area rate is per second) and the
//! momentum a disk brings to a grain.

mod common;

use clathrate::bench::mie_liquid;
use clathrate::engine::{step, time_step, Workspace};
use clathrate::model::{KindId, Scene};
use clathrate::registry::StageParams;
use clathrate::stages::grow::empty_box;
use clathrate::telemetry::TelemetryWriter;

/// `scene` with the disks of `kind` (and their material) `m` × heavier.
fn heavier(mut scene: Scene, kind: KindId, m: f64) -> Scene {
    scene.kinds[kind.index()].material.density *= m;
    for i in 0..scene.particles.len() {
        if scene.particles.kind[i] == kind {
            scene.particles.density[i] *= m;
        }
    }
    scene
}

/// Largest distance between the same disk in two scenes, over its radius.
fn largest_shift(a: &Scene, b: &Scene) -> f64 {
    assert_eq!(a.particles.len(), b.particles.len());
    (0..a.particles.len())
        .map(|i| (a.particles.pos[i] - b.particles.pos[i]).norm() / a.particles.radius[i])
        .fold(0.0, f64::max)
}

#[test]
fn an_agitated_mie_liquid_100_times_heavier_moves_the_same_per_step() {
    let light = mie_liquid(600, Some(3.0), 5);
    let heavy = heavier(light.clone(), KindId(0), 100.0);
    let (dt_l, dt_h) = (time_step(&light).unwrap(), time_step(&heavy).unwrap());
    assert!(
        (dt_h / dt_l - 10.0).abs() < 1e-9,
        "time steps {dt_l:e}, {dt_h:e}"
    );
    let (mut a, mut b) = (light, heavy);
    let (mut wa, mut wb) = (Workspace::default(), Workspace::default());
    let mut shifts = Vec::new();
    for k in 1..=400 {
        step(&mut a, &mut wa, dt_l).unwrap();
        step(&mut b, &mut wb, dt_h).unwrap();
        if k % 100 == 0 {
            shifts.push(largest_shift(&a, &b));
        }
    }
    eprintln!("largest shift / r after 100, 200, 300, 400 steps: {shifts:?}");
    // Rounding only (the positions themselves are ~1e4 radii from the
    // origin): the same trajectory, not merely the same statistics.
    assert!(shifts.iter().all(|&s| s < 1e-9), "{shifts:?}");
    // Same kinetic energy (J/m), speeds 10× lower.
    let ke = |s: &Scene| {
        (0..s.particles.len())
            .map(|i| 0.5 * s.particles.mass(i) * s.particles.vel[i].norm_squared())
            .sum::<f64>()
    };
    let (ka, kb) = (ke(&a), ke(&b));
    assert!(
        (ka - kb).abs() < 1e-6 * ka,
        "kinetic energy {ka:e} vs {kb:e}"
    );
}

/// A free cluster grown from one nucleus to R ≈ 6 r_max (r_max = 1 µm)
/// in a 120 µm box with rigid walls, through the stage.
fn free_growth(area_rate: f64, mass_scale: f64) -> Scene {
    let t: toml::Table = toml::from_str(&format!(
        "area_rate = {area_rate:e}\ntarget_area_fraction = 7.4e-3\nmax_radius = 1e-6\n\
         walls = \"rigid\"\nnuclei = 1\nmass_scale = {mass_scale:e}\ntelemetry_every = 1000\n"
    ))
    .unwrap();
    let p = StageParams::parse("grow", t).unwrap();
    p.validate().unwrap();
    let mut tel = TelemetryWriter::new("grow").unwrap();
    p.run(Some(&empty_box(120e-6)), &mut tel).unwrap()
}

#[test]
fn growth_at_100_times_the_mass_and_a_tenth_of_the_rate_per_second_has_the_same_schedule() {
    let light = free_growth(200.0, 1.0);
    let heavy = free_growth(20.0, 100.0);
    let hydrate = |s: &Scene| s.particles.len();
    eprintln!(
        "{} / {} disks after {} / {} steps",
        hydrate(&light),
        hydrate(&heavy),
        light.step,
        heavy.step
    );
    assert_eq!(light.step, heavy.step);
    assert!(hydrate(&light) > 30, "{} disks", hydrate(&light));
    // The growth schedule is the same to rounding: every radius, hence
    // every split at the same step. Positions track each other to
    // rounding for hundreds of steps (the test above) and then part as
    // any two trajectories of a chaotic fluid do (here by ~10² radii over
    // 47 584 steps) — the same statistics, not the same path.
    let radius = (0..light.particles.len())
        .map(|i| (light.particles.radius[i] / heavy.particles.radius[i] - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(radius < 1e-12, "radius {radius:e}");
    // The time: √100 = 10 × longer.
    assert!((heavy.time / light.time - 10.0).abs() < 1e-6);
}

#[test]
fn a_mass_scale_out_of_range_is_refused_by_name() {
    for bad in ["0.5", "2e6"] {
        let t: toml::Table = toml::from_str(&format!(
            "area_rate = 1.0\ntarget_area_fraction = 0.1\nmass_scale = {bad}\n"
        ))
        .unwrap();
        let p = StageParams::parse("grow", t).unwrap();
        let e = format!("{:#}", p.validate().unwrap_err());
        assert!(e.contains("`mass_scale`") && e.contains("[1, 1e6]"), "{e}");
    }
}

/// The smoke tension state (`common::smoke_tension`) held five times as
/// long, with the hydrate `m` × heavier.
fn tension_params(m: f64) -> clathrate::experiments::tension::TensionParams {
    let mut p = common::smoke_tension();
    p.hold = 20000;
    p.blocks = 5;
    p.density *= m;
    p
}

/// The measures themselves, 100× heavier, within three combined standard
/// errors (measured: γ_KB 0.0773 ± 0.011 against 0.0955 ± 0.015 N/m; the
/// drop's ΔP 1.45e4 ± 0.57e4 against 1.91e4 ± 0.47e4 Pa at R = 8 r_max). At smoke size
/// the errors are 15–40 % of the values, so this rules out only a gross
/// dependence on mass; the per-step test above is the exact statement.
#[test]
fn kirkwood_buff_gamma_laplace_pressure_and_the_fluid_bulk_are_unchanged_by_mass_scaling() {
    use clathrate::experiments::tension::{measure_drop, measure_slab};
    let within =
        |a: f64, sa: f64, b: f64, sb: f64| (a - b).abs() <= 3.0 * (sa * sa + sb * sb).sqrt();
    let (light, _) = measure_slab(&tension_params(1.0), 1).unwrap();
    let (heavy, _) = measure_slab(&tension_params(100.0), 1).unwrap();
    eprintln!(
        "γ_KB {:.4e} ± {:.1e} vs {:.4e} ± {:.1e}; bulk P_N − P_T {:.2e} ± {:.1e} vs {:.2e} ± {:.1e}",
        light.gamma_kb,
        light.gamma_kb_se,
        heavy.gamma_kb,
        heavy.gamma_kb_se,
        light.bulk_anisotropy,
        light.bulk_anisotropy_se,
        heavy.bulk_anisotropy,
        heavy.bulk_anisotropy_se
    );
    assert!(within(
        light.gamma_kb,
        light.gamma_kb_se,
        heavy.gamma_kb,
        heavy.gamma_kb_se
    ));
    // The fluid criterion of the slab: its bulk's P_N − P_T (zero in a
    // liquid) is the same scaled or not. (At this smoke size it reads
    // 2.5 standard errors above zero unscaled: the 12-radius band is thin.)
    assert!(within(
        light.bulk_anisotropy,
        light.bulk_anisotropy_se,
        heavy.bulk_anisotropy,
        heavy.bulk_anisotropy_se
    ));
    let (dl, _) = measure_drop(&tension_params(1.0), 8.0, 1).unwrap();
    let (dh, _) = measure_drop(&tension_params(100.0), 8.0, 1).unwrap();
    eprintln!(
        "Laplace ΔP {:.4e} ± {:.1e} vs {:.4e} ± {:.1e}",
        dl.dp, dl.dp_se, dh.dp, dh.dp_se
    );
    assert!(within(dl.dp, dl.dp_se, dh.dp, dh.dp_se));
}
