//! The `scale` stage: one packing at another size. A compressed sample
//! scaled by f is the same equilibrium (2D linear contacts per unit depth:
//! overlaps keep their ratio to the radii at a fixed stress) and moves,
//! step for step, as the unscaled one does, in lengths × f and time × f.

mod common;

use clathrate::analysis::state_digest::state_digest;
use clathrate::engine::{step, time_step, Workspace};
use clathrate::model::Scene;
use clathrate::stages::scale::scaled;

/// The compressed sand sample of the smoke `pore_growth` pipeline, and a
/// grown one (hydrate present).
fn compressed_and_grown() -> (Scene, Scene) {
    let dir = tempfile::tempdir().unwrap();
    let path = common::root().join("pipeline/pore_growth.toml");
    let r = common::run(&path, dir.path(), None, &[], None);
    let id = |label: &str| &r.iter().find(|s| s.label == label).unwrap().id;
    (
        common::load(dir.path(), id("compress")).scene,
        common::load(dir.path(), id("grow")).scene,
    )
}

#[test]
fn a_scaled_sample_is_the_same_equilibrium_and_moves_alike() {
    let (sand, grown) = compressed_and_grown();
    let f = 0.2;
    let mut small = scaled(&sand, f).unwrap();
    let mut big = sand.clone();
    let (dt_big, dt_small) = (time_step(&big).unwrap(), time_step(&small).unwrap());
    // The critical step goes with the length (m ∝ L², k per depth fixed).
    assert!(
        (dt_small / (f * dt_big) - 1.0).abs() < 1e-12,
        "dt {dt_small} vs {f} × {dt_big}"
    );
    let (mut wb, mut ws) = (Workspace::default(), Workspace::default());
    let r_min = sand
        .particles
        .radius
        .iter()
        .cloned()
        .fold(f64::MAX, f64::min);
    for k in 0..2000 {
        let sb = step(&mut big, &mut wb, dt_big).unwrap();
        let ss = step(&mut small, &mut ws, dt_small).unwrap();
        if k == 0 {
            // Same wall stresses: the scaled state is the same equilibrium.
            for w in 0..4 {
                let (a, b) = (sb.wall_stress[w], ss.wall_stress[w]);
                assert!(
                    (a - b).abs() <= 1e-9 * a.abs().max(1.0),
                    "wall {w}: {a} Pa vs {b} Pa"
                );
            }
        }
    }
    // 2000 steps later the two still coincide, to rounding: positions in
    // units of the smallest radius, walls, stresses.
    let p = (&big.particles, &small.particles);
    let worst = (0..p.0.len())
        .map(|i| (p.0.pos[i] * f - p.1.pos[i]).norm() / (f * r_min))
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "largest position difference {worst} r_min");
    for (a, b) in big.walls.walls.iter().zip(&small.walls.walls) {
        assert!(
            (a.position * f - b.position).abs() < 1e-6 * f * r_min,
            "wall {}: {} vs {}",
            a.name,
            a.position * f,
            b.position
        );
    }
    assert!((small.box_area() / (f * f * big.box_area()) - 1.0).abs() < 1e-9);

    // The stage refuses what does not scale, by name: hydrate and its laws.
    let e = scaled(&grown, f).unwrap_err().to_string();
    assert!(e.contains("is hydrate"), "{e}");
}

#[test]
fn factor_one_is_the_identity_and_f_then_one_over_f_returns() {
    let (sand, _) = compressed_and_grown();
    assert_eq!(
        state_digest(&scaled(&sand, 1.0).unwrap()),
        state_digest(&sand)
    );
    let back = scaled(&scaled(&sand, 0.25).unwrap(), 4.0).unwrap();
    assert_eq!(
        state_digest(&back),
        state_digest(&sand),
        "0.25 and 4 are exact in binary"
    );
    let round = scaled(&scaled(&sand, 0.1).unwrap(), 10.0).unwrap();
    for (a, b) in sand.particles.pos.iter().zip(&round.particles.pos) {
        assert!((a - b).norm() <= 4.0 * f64::EPSILON * a.norm());
    }
}

#[test]
fn the_scale_stage_rejects_a_factor_out_of_range_by_name() {
    let dir = tempfile::tempdir().unwrap();
    for bad in ["0", "-1", "1e4", "nan"] {
        let set = format!("scale.factor={bad}");
        let o = common::cli(&[
            "run",
            "pipeline/pore_growth.toml",
            "--cache",
            dir.path().to_str().unwrap(),
            "--set",
            &set,
        ]);
        let e = common::stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{bad}: {e}");
        assert!(e.contains("factor"), "{bad}: {e}");
    }
    // Nothing was computed or cached.
    assert!(
        !dir.path().join("checkpoints").exists()
            || common::names(&dir.path().join("checkpoints")).is_empty()
    );
}
