//! Contact bonds: a single bond pulled apart breaks at its tensile
//! strength, sheared at its shear strength (within 1 %), and becomes an
//! ordinary contact afterwards; bonding a compressed sample keeps its state.

mod common;

use clathrate::engine::{step, Workspace};
use clathrate::model::{
    Bond, BondFailure, Kind, KindId, Material, Particles, Role, Scene, Settings, WallSet,
};
use nalgebra::Vector2;

const R: f64 = 1e-3;
const KN: f64 = 1e6;
const T: f64 = 50.0; // tensile strength, N/m
const S: f64 = 30.0; // shear strength, N/m

/// Disk 0 fixed, disk 1 driven at `v`; bonded at contact.
fn pair(v: Vector2<f64>) -> Scene {
    let mut p = Particles::default();
    p.push(
        0,
        Vector2::new(0.05, 0.05),
        Vector2::zeros(),
        0.0,
        R,
        2650.0,
        KindId(0),
    );
    p.push(
        1,
        Vector2::new(0.05 + 2.0 * R, 0.05),
        v,
        0.0,
        R,
        2650.0,
        KindId(0),
    );
    p.fixed = vec![true, true];
    let mat = Material {
        kn: 2.0 * KN,
        ks: 2.0 * KN,
        friction: 0.5,
        density: 2650.0,
    };
    let mut s = Scene::new(
        p,
        vec![Kind::of_role(Role::Sediment, mat)],
        WallSet::rectangle(0.1, 0.1, KN, 0.0, 0.0),
        Settings::default(),
        1,
    );
    s.bonds.push(Bond {
        i: 0,
        j: 1,
        kn: KN,
        ks: KN,
        tensile_strength: T,
        shear_strength: S,
        fs: 0.0,
        fn_: 0.0,
        rest_length: 2.0 * R,
    });
    s
}

/// Drive until the bond breaks; returns (largest tension, largest |shear|
/// carried, failure mode).
fn pull(v: Vector2<f64>) -> (f64, f64, BondFailure) {
    let mut s = pair(v);
    let mut ws = Workspace::default();
    let (mut tension, mut shear) = (0.0_f64, 0.0_f64);
    for _ in 0..1_000_000 {
        let st = step(&mut s, &mut ws, 1e-3).unwrap();
        if let Some(&(_, _, mode)) = st.bond_breaks.first() {
            assert!(s.bonds.is_empty(), "a broken bond is removed");
            return (tension, shear, mode);
        }
        tension = tension.max(-s.bonds[0].fn_);
        shear = shear.max(s.bonds[0].fs.abs());
    }
    panic!("bond never broke");
}

#[test]
fn bond_breaks_in_tension_at_its_tensile_strength() {
    // The force grows by 1e-3 of the strength per step of 1 ms.
    let v = T * 1e-3 / (KN * 1e-3);
    let (tension, _, mode) = pull(Vector2::new(v, 0.0));
    assert_eq!(mode, BondFailure::Tension);
    assert!(
        ((tension - T) / T).abs() < 0.01,
        "broke at {tension} N/m, strength {T}"
    );
}

#[test]
fn bond_breaks_in_shear_at_its_shear_strength() {
    let v = S * 1e-3 / (KN * 1e-3);
    let (_, shear, mode) = pull(Vector2::new(0.0, v));
    assert_eq!(mode, BondFailure::Shear);
    assert!(
        ((shear - S) / S).abs() < 0.01,
        "broke at {shear} N/m, strength {S}"
    );
}

#[test]
fn bonding_a_compressed_sample_installs_bonds_without_a_jolt() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let pipeline = common::root().join("pipeline/plates.toml");
    let r = common::run(&pipeline, &d.join("cache"), None, &[], None);
    let before = common::load(&d.join("cache"), &r[2].id).scene;
    let after = common::load(&d.join("cache"), &r[3].id).scene;
    assert_eq!(
        after.bonds.len(),
        before.contacts.pairs.len(),
        "one bond per contact"
    );
    assert!(after.bonds.iter().all(|b| {
        let (a, c) = (
            after.particles.clump[b.i as usize],
            after.particles.clump[b.j as usize],
        );
        a != c
    }));
    // A further step of the bonded sample keeps the stress (the bond law
    // continues the contact law).
    let mut s = after.clone();
    let dt = clathrate::engine::time_step(&s).unwrap();
    let st = step(&mut s, &mut Workspace::default(), dt).unwrap();
    let top_before: f64 = before
        .contacts
        .walls
        .iter()
        .filter(|c| c.w == 3)
        .map(|c| c.fn_)
        .sum();
    let top_after = st.wall_force[3];
    assert!(((top_after - top_before) / top_before).abs() < 0.01);
    assert!(st.bond_breaks.is_empty());
}
