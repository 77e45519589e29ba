//! The stochastic velocity rescaling thermostat (`model::StochasticRescale`,
//! issue 18): it keeps momentum, holds the canonical kinetic energy, gives
//! the same bits on one and two threads, and — what it is for — lets a
//! surface-tensed drop flow round, where the thesis' agitation (lab-frame
//! kicks and local damping) freezes its shape.

use clathrate::engine::stochastic_rescale::rescaled_energy;
use clathrate::engine::{step, time_step, Workspace};
use clathrate::experiments::hydrate_box::Thermostat;
use clathrate::experiments::phase::sample;
use clathrate::experiments::tension::{drop, shape_mode2, TensionParams};
use clathrate::model::{Fix, KindId, Scene};
use nalgebra::Vector2;
use rand::SeedableRng;

fn params(thermostat: Thermostat) -> TensionParams {
    TensionParams {
        thermostat,
        ..serde_json::from_str("{}").unwrap()
    }
}

fn momentum(s: &Scene) -> Vector2<f64> {
    (0..s.particles.len())
        .map(|i| s.particles.vel[i] * s.particles.mass(i))
        .sum()
}

/// Kinetic energy per disk about the mean velocity.
fn temperature(s: &Scene) -> f64 {
    let p = &s.particles;
    let m: f64 = (0..p.len()).map(|i| p.mass(i)).sum();
    let u = momentum(s) / m;
    (0..p.len())
        .map(|i| 0.5 * p.mass(i) * (p.vel[i] - u).norm_squared())
        .sum::<f64>()
        / p.len() as f64
}

fn rescale_of(s: &Scene) -> clathrate::model::StochasticRescale {
    s.fixes
        .iter()
        .find_map(|f| match f {
            Fix::Rescale(r) => Some(r.clone()),
            _ => None,
        })
        .expect("the drop has the rescaling fix")
}

#[test]
fn the_rescaling_keeps_momentum_and_scales_about_the_mean() {
    let mut s = drop(&params(Thermostat::Rescale), 6.0, 1).unwrap();
    let f = rescale_of(&s);
    // A drift plus varied velocities, at about the target energy (not cold).
    let speed = (2.0 * f.target_energy / s.particles.mass(0)).sqrt();
    for (k, v) in s.particles.vel.iter_mut().enumerate() {
        let a = k as f64 * 0.7;
        *v = Vector2::new(0.3 + a.sin(), -0.1 + a.cos()) * speed;
    }
    let before = s.particles.vel.clone();
    let p0 = momentum(&s);
    f.apply(&mut s);
    let p1 = momentum(&s);
    assert!((p1 - p0).norm() < 1e-12 * p0.norm(), "{p0} → {p1}");
    // One factor for every disk's velocity about the mean.
    let m: f64 = (0..s.particles.len()).map(|i| s.particles.mass(i)).sum();
    let u = p0 / m;
    let a = (s.particles.vel[0] - u).norm() / (before[0] - u).norm();
    for (i, b) in before.iter().enumerate() {
        let want = u + (b - u) * a;
        assert!((s.particles.vel[i] - want).norm() < 1e-12, "disk {i}");
    }
    assert!(a > 0.0 && a != 1.0);
}

#[test]
fn the_rescaled_energy_has_the_canonical_mean_and_spread() {
    // Iterating eq. A7 alone samples the canonical distribution of the
    // kinetic energy: mean K̄, variance 2 K̄² / N_f.
    let (k_bar, nf, tau) = (1.0, 200.0, 20.0);
    let mut g = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut k = 0.3;
    let (mut sum, mut sum2, mut n) = (0.0, 0.0, 0.0);
    for t in 0..400_000 {
        k = rescaled_energy(k, k_bar, nf, tau, &mut g);
        if t >= 1000 {
            sum += k;
            sum2 += k * k;
            n += 1.0;
        }
    }
    let mean = sum / n;
    let var = sum2 / n - mean * mean;
    // Tolerances: a few standard errors (≈ 400 000 / 2τ independent samples).
    assert!((mean - k_bar).abs() < 0.003, "mean {mean}");
    let want = 2.0 * k_bar * k_bar / nf;
    assert!(
        (var / want - 1.0).abs() < 0.05,
        "variance {var} against {want}"
    );
}

/// A drop of `r` r_max stretched by 1.3 along x, stepped `steps` steps:
/// its n = 2 shape amplitude at the start and at the end, and the kinetic
/// energy per disk over the last half in units of the target.
fn stretched(thermostat: Thermostat, r: f64, steps: usize) -> (f64, f64, f64, Vec<u8>) {
    let p = params(thermostat);
    let mut s = drop(&p, r, 11).unwrap();
    let c = s.particles.pos.iter().sum::<Vector2<f64>>() / s.particles.len() as f64;
    for q in s.particles.pos.iter_mut() {
        let e = *q - c;
        *q = c + Vector2::new(e.x * 1.3, e.y / 1.3);
    }
    let mode = |s: &Scene| {
        let ph = sample(&s.particles, KindId(0));
        shape_mode2(&ph.moments(&s.particles).1).norm()
    };
    let c0 = mode(&s);
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    let (mut t, mut n) = (0.0, 0.0);
    // Mean over the last quarter: the drop oscillates about round.
    let mut c_end = 0.0;
    for k in 0..steps {
        step(&mut s, &mut ws, dt).unwrap();
        if k >= steps / 2 {
            t += temperature(&s);
            n += 1.0;
        }
        if k >= 3 * steps / 4 && k % 100 == 0 {
            c_end += mode(&s) / (steps / 400) as f64;
        }
    }
    let target = p.agitation * p.law().well_depth();
    let bytes = bincode::serde::encode_to_vec(&s, bincode::config::standard()).unwrap();
    (c0, c_end, t / n / target, bytes)
}

#[test]
fn a_stretched_drop_flows_round_under_rescaling_and_stays_stretched_under_kicks() {
    // R = 20 r_max (571 disks), stretched to c = 0.24 (aspect ≈ 1.6); the
    // equipartition amplitude at this state is √⟨c²⟩ ≈ 0.10, so a drop
    // that has flowed round still reads ≈ 0.4 c0 on average and a late
    // mean of 0.13 (0.55 c0, measured with the rigid-walled box; 0.02–0.1
    // before) is round plus thermal noise. The bound 0.7 c0 separates that
    // from the kicks' 0.246 (1.02 c0; for 60 000 steps the shape does not
    // relax at all, `examples/drop_relaxation`).
    let (c0, rescaled, t_rescaled, _) = stretched(Thermostat::Rescale, 20.0, 40_000);
    let (_, kicked, t_kicked, _) = stretched(Thermostat::Kicks, 20.0, 40_000);
    eprintln!(
        "c at the start {c0:.3}; late mean: rescale {rescaled:.3} (T/T_target {t_rescaled:.3}), kicks {kicked:.3} (T/T_target {t_kicked:.3})"
    );
    assert!(c0 > 0.2, "stretched: {c0}");
    assert!(rescaled < 0.7 * c0, "rescaled drop: {rescaled} from {c0}");
    assert!(kicked > 0.9 * c0, "kicked drop: {kicked} from {c0}");
    // The rescaling holds the target; the kicks fall short of it (local
    // damping between kicks).
    assert!((t_rescaled - 1.0).abs() < 0.05, "rescaled T {t_rescaled}");
    assert!(t_kicked < 0.95, "kicked T {t_kicked}");
}

#[test]
fn the_rescaled_drop_is_the_same_on_one_and_two_threads() {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| stretched(Thermostat::Rescale, 8.0, 2000).3)
    };
    assert!(run(1) == run(2), "state differs between 1 and 2 threads");
}

#[test]
fn a_kind_has_one_thermostat_and_each_replaces_the_other_in_place() {
    let mut s = drop(&params(Thermostat::Kicks), 6.0, 1).unwrap();
    let ag = s.agitation_of(KindId(0)).unwrap().clone();
    let r = clathrate::model::StochasticRescale {
        kind: KindId(0),
        target_energy: ag.target_energy,
        relaxation_steps: 100.0,
        seed: 1,
    };
    s.set_rescale(r.clone());
    s.set_rescale(r.clone());
    assert!(s.agitation_of(KindId(0)).is_none());
    assert_eq!(rescale_of(&s), r);
    assert_eq!(s.fixes.len(), 1);
    s.set_agitation(ag.clone());
    assert!(!s.fixes.iter().any(|f| matches!(f, Fix::Rescale(_))));
    assert_eq!(s.agitation_of(KindId(0)), Some(&ag));
}
