//! The Mie pass and agitation inside the engine: energy conservation of an
//! undamped attracting pair, cutoff behaviour, the target kinetic energy of
//! an agitated ensemble, and thread-count independence of the draws.

use clathrate::engine::agitation::mean_energy;
use clathrate::engine::{step, time_step, Workspace};
use clathrate::model::{Agitation, KindId, Scene};
use nalgebra::Vector2;

const R: f64 = 0.5e-6;
/// The γ of `clathrate::bench::hydrate_disks`.
const GAMMA: f64 = 0.039;

fn hydrate_scene(points: &[(f64, f64)], box_side: f64, damping: f64) -> Scene {
    clathrate::bench::hydrate_disks(points, R, box_side, damping, 0.05)
}

#[test]
fn undamped_pair_conserves_energy_and_oscillates() {
    let c = 50.0 * R;
    let mut s = hydrate_scene(&[(c, c), (c + 3.0 * R, c)], 100.0 * R, 0.0);
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    ws.mie.record = true;
    let m = s.particles.mass(0);
    // After a step the Workspace holds the potential at x_n and the scene
    // the velocity v_(n+1/2); the velocity at x_n is the mean of the two
    // half steps around it (second-order accurate, like the scheme).
    let energy = |s: &Scene, prev: &[Vector2<f64>], pe: f64| {
        let ke: f64 = (0..2)
            .map(|i| 0.5 * m * ((prev[i] + s.particles.vel[i]) * 0.5).norm_squared())
            .sum();
        ke + pe
    };
    let mut prev = s.particles.vel.clone();
    step(&mut s, &mut ws, dt).unwrap();
    let e0 = energy(&s, &prev, ws.mie.potential_energy);
    let (mut min_d, mut max_dev) = (f64::MAX, 0.0_f64);
    for _ in 0..20_000 {
        prev.clone_from(&s.particles.vel);
        step(&mut s, &mut ws, dt).unwrap();
        min_d = min_d.min((s.particles.pos[1] - s.particles.pos[0]).norm());
        max_dev = max_dev.max((energy(&s, &prev, ws.mie.potential_energy) - e0).abs());
    }
    // The pair falls together into the overlap spring and bounces back.
    assert!(min_d < 2.0 * R, "disks never met: closest {min_d}");
    // Energy scale: the well depth γσ.
    let well = GAMMA * 2.0 * R;
    assert!(
        max_dev < 0.005 * well,
        "energy deviation {max_dev} vs well depth {well}"
    );
}

#[test]
fn no_force_beyond_the_cutoff() {
    let c = 50.0 * R;
    let mut s = hydrate_scene(&[(c, c), (c + 6.2 * 2.0 * R, c)], 100.0 * R, 0.0);
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    step(&mut s, &mut ws, dt).unwrap();
    assert_eq!(ws.force(0), Vector2::zeros());
    let mut st = s.surface_tensions()[0].clone();
    st.cutoff = None;
    s.set_surface_tension(st).unwrap();
    let mut ws = Workspace::default();
    step(&mut s, &mut ws, dt).unwrap();
    assert!(
        ws.force(0).x > 0.0,
        "attraction towards the partner without cutoff"
    );
}

/// A close-packed block (touching neighbours: near the energy minimum, so
/// little potential energy is released as heat when it starts moving).
fn agitated_box(n_side: usize) -> Scene {
    let mut pts = Vec::new();
    let dy = 3f64.sqrt() * R;
    for a in 0..n_side {
        for b in 0..n_side {
            let x = (4.0 + 2.0 * b as f64 + (a % 2) as f64) * R;
            pts.push((x, 4.0 * R + dy * a as f64));
        }
    }
    let side = (8.0 + 2.0 * n_side as f64) * R;
    let mut s = hydrate_scene(&pts, side, 0.0);
    s.set_agitation(Agitation {
        kind: KindId(0),
        target_energy: 0.05 * GAMMA * 2.0 * R,
        kick_probability: 0.05,
        damping: 0.02,
        seed: 11,
    });
    s
}

#[test]
fn agitation_holds_the_target_kinetic_energy() {
    let mut s = agitated_box(12);
    let ag = s.agitations().next().unwrap().clone();
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    let mut sum = 0.0;
    let mut count = 0.0;
    for k in 0..8000 {
        step(&mut s, &mut ws, dt).unwrap();
        if k >= 2000 {
            sum += mean_energy(&s, &ag).0;
            count += 1.0;
        }
    }
    let mean = sum / count;
    let rel = (mean - ag.target_energy) / ag.target_energy;
    // Kicks only act below the target, damping removes energy between them:
    // the time average sits within 10 % of the target.
    assert!(
        rel.abs() < 0.10,
        "mean kinetic energy {mean} vs target {} ({rel:+.3})",
        ag.target_energy
    );
}

#[test]
fn agitated_runs_are_identical_across_thread_counts() {
    let run = |t: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .unwrap()
            .install(|| {
                let mut s = agitated_box(70);
                let dt = time_step(&s).unwrap();
                let mut ws = Workspace::default();
                for _ in 0..300 {
                    step(&mut s, &mut ws, dt).unwrap();
                }
                s
            })
    };
    let a = run(1);
    assert!(a.particles.len() > 4096, "spans several chunks");
    assert!(
        a == run(2),
        "agitated state differs between 1 and 2 threads"
    );
    assert!(a == run(1), "agitated state differs on rerun");
}
