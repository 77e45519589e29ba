//! Rigid clumps (clay plates): rigid in free flight with momentum
//! conserved, contact-free inside, and the analytic static reaction when
//! resting on a wall under gravity.

use clathrate::engine::{step, time_step, Workspace};
use clathrate::model::{Kind, KindId, Material, Particles, Role, Scene, Settings, WallSet};
use nalgebra::Vector2;

const R: f64 = 1e-3;

/// Plates of `k` touching disks along `dir`, centred at `centres`.
fn plates(centres: &[(f64, f64, f64)], k: usize, damping: f64, gravity: f64, side: f64) -> Scene {
    let mut p = Particles::default();
    let mut groups = Vec::new();
    for &(x, y, angle) in centres {
        let dir = Vector2::new(angle.cos(), angle.sin());
        let mut g = Vec::new();
        for m in 0..k {
            let off = (m as f64 - (k as f64 - 1.0) / 2.0) * 2.0 * R;
            let id = p.len() as u32;
            g.push(id);
            p.push(
                id,
                Vector2::new(x, y) + off * dir,
                Vector2::zeros(),
                0.0,
                R,
                2650.0,
                KindId(0),
            );
        }
        groups.push(g);
    }
    let mat = Material {
        kn: 1e6,
        ks: 5e5,
        friction: 0.5,
        density: 2650.0,
    };
    let settings = Settings {
        damping,
        gravity: Vector2::new(0.0, -gravity),
        dt_safety: 0.1,
        ..Settings::default()
    };
    let mut s = Scene::new(
        p,
        vec![Kind::of_role(Role::Sediment, mat)],
        WallSet::rectangle(side, side, 1e6, 5e5, 0.5),
        settings,
        1,
    );
    s.add_clumps(groups);
    s
}

fn momenta(s: &Scene) -> (Vector2<f64>, f64) {
    // Linear momentum and angular momentum about the origin.
    let mut lin = Vector2::zeros();
    let mut ang = 0.0;
    for c in &s.clumps {
        lin += c.mass * c.vel;
        ang += c.inertia * c.omega + c.mass * (c.com.x * c.vel.y - c.com.y * c.vel.x);
    }
    (lin, ang)
}

#[test]
fn free_clump_is_rigid_and_conserves_momentum() {
    let mut s = plates(&[(0.05, 0.05, 0.3)], 3, 0.0, 0.0, 0.1);
    s.clumps[0].vel = Vector2::new(0.02, -0.01);
    s.clumps[0].omega = 3.0;
    let dist = |s: &Scene| (s.particles.pos[2] - s.particles.pos[0]).norm();
    let d0 = dist(&s);
    let (l0, a0) = momenta(&s);
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    for _ in 0..2000 {
        step(&mut s, &mut ws, dt).unwrap();
        assert_eq!(ws_contacts(&s), 0, "members of one clump must not touch");
    }
    assert!(
        (dist(&s) - d0).abs() < 1e-12 * d0,
        "member distance changed"
    );
    let (l1, a1) = momenta(&s);
    assert!((l1 - l0).norm() < 1e-12 * l0.norm());
    assert!((a1 - a0).abs() < 1e-9 * a0.abs());
    // Members move with the body: rotation advanced by ω t.
    let t = 2000.0 * dt;
    assert!((s.clumps[0].angle - 3.0 * t).abs() < 1e-9);
}

fn ws_contacts(s: &Scene) -> usize {
    s.contacts.pairs.len()
}

#[test]
fn two_clumps_collide_and_conserve_momentum() {
    let mut s = plates(&[(0.03, 0.05, 0.0), (0.042, 0.0505, 1.2)], 3, 0.0, 0.0, 0.1);
    s.clumps[0].vel = Vector2::new(0.05, 0.0);
    let (l0, a0) = momenta(&s);
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    let mut touched = false;
    for _ in 0..40_000 {
        let st = step(&mut s, &mut ws, dt).unwrap();
        touched |= st.pair_contacts > 0;
    }
    assert!(touched, "the plates met");
    let (l1, a1) = momenta(&s);
    assert!(
        (l1 - l0).norm() < 1e-9 * l0.norm(),
        "linear momentum {l0} -> {l1}"
    );
    assert!(
        (a1 - a0).abs() < 1e-9 * a0.abs().max(1e-12),
        "angular momentum {a0} -> {a1}"
    );
    assert!(
        s.clumps[1].omega != 0.0,
        "the off-centre hit spun the second plate"
    );
}

#[test]
fn clump_resting_on_a_wall_carries_its_weight() {
    let g = 9.81;
    // A level plate just above the bottom wall, damped to rest.
    let mut s = plates(&[(0.05, R * 0.999, 0.0)], 3, 0.7, g, 0.1);
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    let mut last = None;
    for _ in 0..40_000 {
        last = Some(step(&mut s, &mut ws, dt).unwrap());
    }
    let st = last.unwrap();
    let weight = s.clumps[0].mass * g;
    let reaction = st.wall_force[2];
    assert!(
        ((reaction - weight) / weight).abs() < 1e-3,
        "reaction {reaction} vs weight {weight}"
    );
    // Level plate on three members: each carries a third.
    let per: Vec<f64> = s.contacts.walls.iter().map(|c| c.fn_).collect();
    assert_eq!(per.len(), 3);
    for f in per {
        assert!(
            (f - weight / 3.0).abs() < 0.01 * weight,
            "member reaction {f}"
        );
    }
}
