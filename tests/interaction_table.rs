//! The interaction table: two surface-tensed kinds, each with its own γ,
//! attract only their own kind (one Mie pass each); between them acts the
//! linear contact, which at a gap exerts nothing.

use clathrate::engine::mie_7_6::pair_force;
use clathrate::engine::{step, time_step, Workspace};
use clathrate::model::{
    Kind, KindId, Material, PairLaw, Particles, Role, Scene, Settings, SurfaceTension, WallSet,
};
use nalgebra::Vector2;

#[test]
fn two_surface_tensed_kinds_each_attract_their_own_kind_only() {
    let r = 0.5;
    let mut p = Particles::default();
    let at = [
        (10.0, 10.0, KindId(0)),
        (10.0 + 1.2, 10.0, KindId(0)),
        (30.0, 10.0, KindId(1)),
        (30.0 + 1.2, 10.0, KindId(1)),
        (10.6, 11.2, KindId(1)),
    ];
    for (k, &(x, y, kind)) in at.iter().enumerate() {
        p.push(
            k as u32,
            Vector2::new(x, y),
            Vector2::zeros(),
            0.0,
            r,
            900.0,
            kind,
        );
    }
    let m = Material {
        kn: 1e3,
        ks: 1e3,
        friction: 0.0,
        density: 900.0,
    };
    let mut s = Scene::new(
        p,
        vec![
            Kind::of_role(Role::Hydrate, m.clone()),
            Kind::of_role(Role::Methane, m),
        ],
        WallSet::rectangle(50.0, 50.0, 1e3, 0.0, 0.0),
        Settings::default(),
        1,
    );
    let (gh, gm) = (0.078, 0.02);
    for (kind, gamma) in [(KindId(0), gh), (KindId(1), gm)] {
        s.set_surface_tension(SurfaceTension {
            kind,
            gamma,
            correction: 1.0,
            cutoff: Some(3.0),
        })
        .unwrap();
    }
    assert!(s.check_interactions().is_ok());
    assert_eq!(
        s.interactions.law(KindId(0), KindId(1)),
        Some(&PairLaw::linear_between(&s.kinds[0], &s.kinds[1]))
    );
    let dt = time_step(&s).unwrap();
    let mut ws = Workspace::default();
    step(&mut s, &mut ws, dt).unwrap();
    // Attraction (positive pair_force repels, so attraction is −F) along x.
    let f = |g: f64| -pair_force(g, 2.0 * r, 1.2).0;
    assert!((ws.force(0).x - f(gh)).abs() < 1e-12 * f(gh).abs());
    assert!((ws.force(2).x - f(gm)).abs() < 1e-12 * f(gm).abs());
    // The methane disk beside the hydrate pair (within their Mie reach,
    // not touching) feels nothing, and exerts nothing on them; its own
    // kind is beyond the cutoff.
    assert_eq!(ws.force(4), Vector2::zeros());
    assert_eq!(ws.force(0).y, 0.0);
    assert_eq!(ws.force(1).y, 0.0);
}
