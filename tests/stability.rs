//! Numerical stability stress tests (issue: fast and stable).
//!
//! - A time-step sweep up to 10× the critical estimate: a run either stays
//!   physically bounded (kinetic energy never above the elastic energy
//!   stored at the start: the walls do no work, damping only removes
//!   energy) or is refused with an `Instability` naming step and particle;
//!   every run at or below the default safety factor is stable.
//! - An undamped, frictionless elastic packing keeps its total energy
//!   within 0.5 % over 10⁵ steps (central differences are symplectic: the
//!   error oscillates, it does not grow).
//! - Initial overlaps up to 49 % of a radius are pushed apart without
//!   blow-up; beyond the bound (50 %) the step is refused with an error that
//!   names the overlap and the bound.
//! - Extreme size and stiffness ratios (hydrate disks 1/30 of a grain, the
//!   4× Mie overlap spring, a 10⁴× stiffer material) keep the time-step
//!   estimate safe.
//! - Long runs keep particle count, mass and bond count, except for the
//!   bond breaks the step reports.

use clathrate::bench::dense_packing;
use clathrate::engine::contact_linear::LinearContact;
use clathrate::engine::{critical_dt, step, time_step, Workspace};
use clathrate::model::{
    Kind, KindId, Material, PairLaw, Particles, Role, Scene, Settings, SurfaceTension, WallSet,
};
use clathrate::telemetry::TelemetryWriter;
use nalgebra::Vector2;

/// Elastic energy stored in the contact springs of the last step, J/m:
/// ½ fn²/kn + ½ fs²/ks per contact.
fn elastic_energy(s: &Scene) -> f64 {
    let p = &s.particles;
    let stored =
        |law: LinearContact, fn_: f64, fs: f64| 0.5 * fn_ * fn_ / law.kn + 0.5 * fs * fs / law.ks;
    let mat = |i: u32| &s.kind_of(i as usize).material;
    let pairs: f64 = s
        .contacts
        .pairs
        .iter()
        .map(|c| {
            match s
                .interactions
                .law(p.kind[c.i as usize], p.kind[c.j as usize])
            {
                Some(PairLaw::LinearContact(law)) => stored(*law, c.fn_, c.fs),
                other => panic!("a contact of law {other:?}"),
            }
        })
        .sum();
    let walls: f64 = s
        .contacts
        .walls
        .iter()
        .map(|c| {
            let law = LinearContact::with_wall(mat(c.i), &s.walls.walls[c.w as usize]);
            stored(law, c.fn_, c.fs)
        })
        .sum();
    pairs + walls
}

/// Kinetic energy at the full step: the mean of the half-step velocities
/// before and after (central differences store v at half steps).
fn kinetic_mid(p: &Particles, before: &[Vector2<f64>], before_w: &[f64]) -> f64 {
    (0..p.len())
        .map(|i| {
            let v = 0.5 * (before[i] + p.vel[i]);
            let w = 0.5 * (before_w[i] + p.omega[i]);
            0.5 * p.mass(i) * v.norm_squared() + 0.5 * p.inertia(i) * w * w
        })
        .sum()
}

/// Outcome of one run of the sweep.
#[derive(Debug)]
enum Outcome {
    Stable { worst_ke_ratio: f64 },
    Refused { step: u64, message: String },
}

/// `steps` steps of a 400-disk packing (initial overlaps up to 20 % of a
/// radius) at `factor` × the critical time-step estimate.
fn sweep_run(factor: f64, damping: f64, steps: u64) -> Outcome {
    let mut s = dense_packing(400, 11);
    s.settings.damping = damping;
    let dt = factor * critical_dt(&s).expect("free disks");
    let mut ws = Workspace::default();
    // The first step sets the contact forces the stored energy is read from.
    if let Err(e) = step(&mut s, &mut ws, dt) {
        return Outcome::Refused {
            step: e.step,
            message: e.to_string(),
        };
    }
    let budget = elastic_energy(&s) + s.particles.kinetic_energy();
    let mut worst = 0.0_f64;
    for _ in 1..steps {
        match step(&mut s, &mut ws, dt) {
            Ok(st) => worst = worst.max(st.kinetic_energy / budget),
            Err(e) => {
                return Outcome::Refused {
                    step: e.step,
                    message: e.to_string(),
                }
            }
        }
    }
    Outcome::Stable {
        worst_ke_ratio: worst,
    }
}

#[test]
fn time_step_sweep_to_ten_times_critical_catches_every_instability() {
    let default_safety = Settings::default().dt_safety;
    for damping in [0.7, 0.0] {
        let mut table = Vec::new();
        for factor in [0.05, 0.1, 0.2, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0] {
            let out = sweep_run(factor, damping, 3000);
            table.push(format!("α={damping} dt={factor}×crit: {out:?}"));
            match &out {
                Outcome::Stable { worst_ke_ratio } => {
                    // Stable means physically bounded: kinetic energy never
                    // exceeds the energy there was to start with (5 % for the
                    // time discretisation of the undamped runs).
                    assert!(
                        *worst_ke_ratio <= 1.05,
                        "uncaught instability: {}",
                        table.join("\n")
                    );
                }
                Outcome::Refused { message, .. } => {
                    assert!(
                        factor > default_safety,
                        "refused at or below the default safety factor:\n{}",
                        table.join("\n")
                    );
                    assert!(
                        message.contains("unstable at step") && message.contains("particle"),
                        "{message}"
                    );
                }
            }
        }
        // Ten times the estimate is far past 2√(m/k): it must be caught,
        // and at once, before the state is garbage.
        assert!(
            matches!(sweep_run(10.0, damping, 3000), Outcome::Refused { step, .. } if step < 10),
            "{}",
            table.join("\n")
        );
        eprintln!("{}", table.join("\n"));
    }
}

#[test]
fn undamped_frictionless_packing_keeps_total_energy_over_1e5_steps() {
    let mut s = dense_packing(150, 5);
    s.settings.damping = 0.0;
    for k in s.kinds.iter_mut() {
        k.material.friction = 0.0;
    }
    // The pair laws hold their own friction: rebuild them from the kinds.
    s.interactions = clathrate::model::InteractionTable::linear_between(&s.kinds);
    for w in s.walls.walls.iter_mut() {
        w.friction = 0.0;
    }
    let dt = time_step(&s).expect("free disks");
    let mut ws = Workspace::default();
    let (mut v0, mut w0) = (s.particles.vel.clone(), s.particles.omega.clone());
    step(&mut s, &mut ws, dt).expect("stable");
    let e0 = kinetic_mid(&s.particles, &v0, &w0) + elastic_energy(&s);
    let mut worst = 0.0_f64;
    let mut peak_ke = 0.0_f64;
    for _ in 0..100_000 {
        v0.clone_from(&s.particles.vel);
        w0.clone_from(&s.particles.omega);
        let st = step(&mut s, &mut ws, dt).expect("stable");
        let ke = kinetic_mid(&s.particles, &v0, &w0);
        peak_ke = peak_ke.max(st.kinetic_energy);
        worst = worst.max((ke + elastic_energy(&s) - e0).abs() / e0);
    }
    // The packing really moves (energy is exchanged between springs and
    // motion), and the sum stays put.
    assert!(peak_ke > 0.1 * e0, "peak KE {peak_ke:e} vs E0 {e0:e}");
    assert!(worst < 5e-3, "energy drift {worst:.2e} of E0");
    eprintln!("undamped packing: worst |E − E0|/E0 = {worst:.2e} over 1e5 steps");
}

fn two_disks(overlap_ratio: f64) -> Scene {
    let r = 1e-3;
    let mut p = Particles::default();
    for (k, x) in [0.05, 0.05 + 2.0 * r - overlap_ratio * r]
        .iter()
        .enumerate()
    {
        p.push(
            k as u32,
            Vector2::new(*x, 0.05),
            Vector2::zeros(),
            0.0,
            r,
            2650.0,
            KindId(0),
        );
    }
    let mat = Material {
        kn: 1e8,
        ks: 5e7,
        friction: 0.3,
        density: 2650.0,
    };
    let settings = Settings {
        damping: 0.0,
        ..Settings::default()
    };
    Scene::new(
        p,
        vec![Kind::of_role(Role::Sediment, mat)],
        WallSet::rectangle(0.1, 0.1, 1e8, 0.0, 0.0),
        settings,
        1,
    )
}

#[test]
fn initial_overlaps_up_to_half_a_radius_resolve_beyond_it_are_refused() {
    for ratio in [0.1, 0.3, 0.49] {
        let mut s = two_disks(ratio);
        let dt = time_step(&s).expect("free");
        let mut ws = Workspace::default();
        let k = 0.5e8; // two springs of 1e8 in series
        let stored = 0.5 * k * (ratio * 1e-3_f64).powi(2);
        let mut worst = 0.0_f64;
        for _ in 0..2000 {
            let st = step(&mut s, &mut ws, dt).expect("resolves without error");
            worst = worst.max(st.kinetic_energy);
        }
        let p = &s.particles;
        let gap = (p.pos[1] - p.pos[0]).norm() - 2e-3;
        assert!(gap > 0.0, "ratio {ratio}: still overlapping ({gap:e})");
        // Energy released is what the overlap stored (3 %: the kinetic
        // energy is read from half-step velocities).
        assert!(
            worst <= 1.03 * stored,
            "ratio {ratio}: KE {worst:e} > {stored:e}"
        );
        assert!((p.kinetic_energy() - stored).abs() < 0.02 * stored);
    }
    let mut s = two_disks(0.6);
    let dt = time_step(&s).expect("free");
    let e = step(&mut s, &mut Workspace::default(), dt).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("overlap of 0.600") && msg.contains("max_overlap_ratio"),
        "{msg}"
    );
    assert_eq!((e.step, e.particle, e.other), (0, 0, Some(1)));
    // A disk pushed into a wall names the wall.
    let mut s = two_disks(0.1);
    s.particles.pos[0].y = 0.4e-3;
    let e = step(&mut s, &mut Workspace::default(), dt).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("overlap of 0.600 × radius with wall `bottom`"),
        "{msg}"
    );
    assert_eq!((e.particle, e.other), (0, None));
}

/// Grains of radius R with hydrate disks of R/30 in their pore, all
/// touching; the hydrate disks attract with the Mie law.
fn grains_with_hydrate(stiff_ratio: f64) -> Scene {
    let r = 1e-4;
    let rh = r / 30.0;
    let mut p = Particles::default();
    let grains = [(0.0, 0.0), (2.0 * r, 0.0), (r, 3f64.sqrt() * r)];
    for (k, (x, y)) in grains.iter().enumerate() {
        p.push(
            k as u32,
            Vector2::new(1e-3 + x, 1e-3 + y),
            Vector2::zeros(),
            0.0,
            r,
            2650.0,
            KindId(if k == 0 { 1 } else { 0 }),
        );
    }
    // The pore centre, and a ring of hydrate disks around it, overlapping.
    let c = Vector2::new(1e-3 + r, 1e-3 + r / 3f64.sqrt());
    for k in 0..12 {
        let a = k as f64 * std::f64::consts::TAU / 12.0;
        let id = p.len() as u32;
        p.push(
            id,
            c + 3.0 * rh * Vector2::new(a.cos(), a.sin()),
            Vector2::zeros(),
            0.0,
            rh,
            910.0,
            KindId(2),
        );
    }
    let sand = Material {
        kn: 3.8e10 * 1e-4,
        ks: 3.8e10 * 1e-4,
        friction: 0.3,
        density: 2650.0,
    };
    let stiff = Material {
        kn: sand.kn * stiff_ratio,
        ks: sand.ks * stiff_ratio,
        ..sand
    };
    // Hydrate–grain contacts as stiff as the Mie overlap spring.
    let k_mie = 4.0 * 42.0 * 0.078 * 0.8 / (2.0 * rh);
    let hydrate = Material {
        kn: k_mie,
        ks: k_mie,
        friction: 0.0,
        density: 910.0,
    };
    let mut s = Scene::new(
        p,
        vec![
            Kind::of_role(Role::Sediment, sand),
            Kind {
                name: "stiff sand".into(),
                role: Role::Sediment,
                material: stiff,
            },
            Kind::of_role(Role::Hydrate, hydrate),
        ],
        WallSet::rectangle(3e-3, 3e-3, 1e6, 0.0, 0.0),
        Settings::default(),
        3,
    );
    s.set_surface_tension(SurfaceTension {
        kind: KindId(2),
        gamma: 0.078,
        correction: 0.8,
        cutoff: Some(6.0),
    })
    .unwrap();
    s
}

#[test]
fn extreme_size_and_stiffness_ratios_keep_the_time_step_safe() {
    for ratio in [1.0, 1e4] {
        let mut s = grains_with_hydrate(ratio);
        let dt = time_step(&s).expect("free");
        // The estimate is governed by the lightest disk on the stiffest
        // spring it can meet: a hydrate disk on the 4× Mie overlap spring
        // (a hydrate–grain contact is that spring in series with the
        // grain's, so softer), or a grain on the stiff material.
        let p = &s.particles;
        let rh = p.radius[3];
        let k_mie = 4.0 * 42.0 * 0.078 * 0.8 / (2.0 * rh);
        let hydrate = (p.mass(3) / k_mie).sqrt();
        let grain = (p.mass(1) / s.kinds[1].material.kn).sqrt();
        let safety = Settings::default().dt_safety;
        assert!(
            dt <= safety * hydrate.min(grain) * (1.0 + 1e-12),
            "dt {dt:e} above safety × √(m/k): hydrate {hydrate:e}, grain {grain:e}"
        );
        // The packed hydrate ring springs apart and is pulled back by the
        // Mie attraction: a violent start that must stay bounded.
        let mut ws = Workspace::default();
        ws.mie.record = true;
        step(&mut s, &mut ws, dt).expect("first step");
        let budget = ws.mie.potential_energy.abs() + elastic_energy(&s);
        for _ in 0..20_000 {
            let st = step(&mut s, &mut ws, dt).unwrap_or_else(|e| panic!("ratio {ratio}: {e}"));
            assert!(
                st.kinetic_energy <= 2.0 * budget,
                "ratio {ratio}: KE {:e} vs energy available {budget:e}",
                st.kinetic_energy
            );
        }
    }
}

#[test]
fn long_runs_keep_particle_count_mass_and_bonds_except_reported_breaks() {
    let mut s = dense_packing(300, 9);
    let mut ws = Workspace::default();
    let dt = time_step(&s).expect("free");
    for _ in 0..200 {
        step(&mut s, &mut ws, dt).expect("settles");
    }
    let params: clathrate::stages::bond::BondParams =
        toml::from_str("tensile_strength = 2.0\nshear_strength = 2.0").unwrap();
    let mut tel = TelemetryWriter::new("bond").unwrap();
    s = clathrate::stages::bond::run(&s, &params, &mut tel).unwrap();
    let bonds0 = s.bonds.len();
    assert!(bonds0 > 300, "bonds installed: {bonds0}");
    // Squeeze: the top wall moves down, so some bonds must fail.
    s.walls.walls[3].velocity = -0.05;
    let mass = |s: &Scene| {
        (0..s.particles.len())
            .map(|i| s.particles.mass(i))
            .sum::<f64>()
    };
    let (n0, m0) = (s.particles.len(), mass(&s));
    let mut broken = 0;
    for _ in 0..20_000 {
        let st = step(&mut s, &mut ws, dt).expect("stable");
        broken += st.bond_breaks.len();
        assert_eq!(st.bonds as usize, bonds0 - broken);
    }
    assert!(broken > 0, "the squeeze broke nothing");
    assert_eq!(s.particles.len(), n0);
    assert_eq!(mass(&s), m0);
    assert_eq!(s.bonds.len(), bonds0 - broken);
}
