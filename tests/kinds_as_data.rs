//! Kinds are data and every law carries its parameters (issue 17, item 1):
//! a scene of five kinds steps with the law the table gives each pair —
//! the contact force is the pair entry's spring, not a material's — the
//! time step is the laws' own answer, and a pair without a law, or a law
//! that cannot act between its kinds, is refused when the table is edited,
//! when a particle of the kind is inserted and before a stage, naming both
//! kinds.

mod common;

use clathrate::engine::contact_linear::LinearContact;
use clathrate::engine::laws::{Law, Pass, PassThrough, Reach};
use clathrate::engine::mie_7_6::{MieLaw, OVERLAP_STIFFNESS_FACTOR};
use clathrate::engine::{critical_dt, step, Workspace};
use clathrate::model::topology::NewParticle;
use clathrate::model::{
    Kind, KindId, Material, PairLaw, Particles, Role, Scene, Settings, SurfaceTension, WallSet,
};
use nalgebra::Vector2;

fn springs(kn: f64, friction: f64, density: f64) -> Material {
    Material {
        kn,
        ks: 0.5 * kn,
        friction,
        density,
    }
}

const SAND: KindId = KindId(0);
const SILT: KindId = KindId(1);
const CLAY: KindId = KindId(2);
const HYDRATE: KindId = KindId(3);
const METHANE: KindId = KindId(4);

/// Five kinds, one pair of touching disks of each of sand–silt, clay,
/// hydrate, methane, apart from each other; every pair of kinds linear but
/// the hydrate's own (Mie 7-6) and methane–clay (none).
fn five_kinds() -> Scene {
    let kinds = vec![
        Kind {
            name: "sand".into(),
            role: Role::Sediment,
            material: springs(1e7, 0.5, 2650.0),
        },
        Kind {
            name: "silt".into(),
            role: Role::Sediment,
            material: springs(4e6, 0.4, 2650.0),
        },
        Kind {
            name: "clay".into(),
            role: Role::Sediment,
            material: springs(2e6, 0.2, 2600.0),
        },
        Kind::of_role(Role::Hydrate, springs(3e5, 0.0, 920.0)),
        Kind::of_role(Role::Methane, springs(1e4, 0.0, 100.0)),
    ];
    let r = 1e-4;
    let mut p = Particles::default();
    let at = [
        (1e-3, 1e-3, SAND),
        (1e-3 + 1.99 * r, 1e-3, SILT),
        (3e-3, 1e-3, CLAY),
        (3e-3 + 1.99 * r, 1e-3, CLAY),
        (1e-3, 3e-3, HYDRATE),
        (1e-3 + 2.1 * r, 3e-3, HYDRATE),
        (3e-3, 3e-3, METHANE),
    ];
    for (k, &(x, y, kind)) in at.iter().enumerate() {
        let rho = kinds[kind.index()].material.density;
        p.push(
            k as u32,
            Vector2::new(x, y),
            Vector2::zeros(),
            0.0,
            r,
            rho,
            kind,
        );
    }
    let mut s = Scene::new(
        p,
        kinds,
        WallSet::rectangle(5e-3, 5e-3, 1e7, 0.0, 0.0),
        Settings::default(),
        1,
    );
    s.set_surface_tension(SurfaceTension {
        kind: HYDRATE,
        gamma: 0.078,
        correction: 0.63,
        cutoff: Some(3.0),
    })
    .unwrap();
    s.set_law(METHANE, CLAY, PairLaw::None(PassThrough))
        .unwrap();
    s
}

#[test]
fn five_kinds_step_with_the_laws_of_their_pairs() {
    let mut s = five_kinds();
    assert_eq!(s.kinds.len(), 5);
    assert_eq!(s.interactions.entries.len(), 15, "one entry per pair");
    s.check_interactions().unwrap();
    // The pair's springs are a parameter of its entry: give sand–silt
    // a normal spring of its own, and the contact force is that spring.
    let kn = 1.234e6;
    let own = LinearContact {
        kn,
        ks: 0.5 * kn,
        friction: 0.3,
    };
    s.set_law(SAND, SILT, PairLaw::LinearContact(own)).unwrap();
    let overlap = 0.01e-4;
    let mut ws = Workspace::default();
    let dt = critical_dt(&s).unwrap() * s.settings.dt_safety;
    step(&mut s, &mut ws, dt).unwrap();
    let c = s
        .contacts
        .pairs
        .iter()
        .find(|c| (c.i, c.j) == (0, 1))
        .expect("the sand–silt contact");
    assert!(
        ((c.fn_ - kn * overlap) / (kn * overlap)).abs() < 1e-6,
        "{c:?}"
    );
    // Clay–clay meets by the default: the two kinds' springs in series.
    let c = s
        .contacts
        .pairs
        .iter()
        .find(|c| (c.i, c.j) == (2, 3))
        .expect("the clay–clay contact");
    let series = 2e6 * 2e6 / (2e6 + 2e6);
    assert!(((c.fn_ - series * overlap) / (series * overlap)).abs() < 1e-6);
    // The hydrate pair, apart, attracts by Mie 7-6: no contact, a force.
    assert!(!s.contacts.pairs.iter().any(|c| c.i == 4));
    assert!(ws.force(4).x > 0.0 && ws.force(5).x < 0.0);
}

#[test]
fn the_time_step_is_the_laws_answer() {
    let s = five_kinds();
    // Independently: each disk's stiffest spring is its kind's own, or for
    // a hydrate disk the Mie overlap spring at σ = 2 r if stiffer.
    let p = &s.particles;
    let expect = (0..p.len())
        .map(|i| {
            let m = &s.kind_of(i).material;
            let mut k = m.kn.max(m.ks);
            if p.kind[i] == HYDRATE {
                k = k.max(OVERLAP_STIFFNESS_FACTOR * 42.0 * 0.078 * 0.63 / (2.0 * p.radius[i]));
            }
            (p.mass(i) / k).sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    assert_eq!(critical_dt(&s).unwrap(), expect);
    // A pair given springs stiffer than either kind's bounds the step.
    let mut stiff = s.clone();
    let law = PairLaw::LinearContact(LinearContact {
        kn: 1e9,
        ks: 1e9,
        friction: 0.5,
    });
    stiff.set_law(METHANE, METHANE, law).unwrap();
    let m = p.mass(6);
    assert_eq!(critical_dt(&stiff).unwrap(), expect.min((m / 1e9).sqrt()));
}

#[test]
fn each_law_answers_the_same_questions() {
    let sand = Kind::of_role(Role::Sediment, springs(1e7, 0.5, 2650.0));
    let own = &sand.material;
    let linear = LinearContact::between(own, own);
    let mie = MieLaw {
        gamma: 0.078,
        correction: 0.5,
        cutoff: None,
    };
    let laws: [&dyn Law; 3] = [&linear, &mie, &PassThrough];
    let passes: Vec<Pass> = laws.iter().map(|l| l.pass()).collect();
    assert_eq!(passes, [Pass::Contact, Pass::SurfaceTension, Pass::Nothing]);
    assert_eq!(linear.reach(), Reach::Sigma(1.0));
    assert_eq!(mie.reach(), Reach::Unbounded);
    assert_eq!(PassThrough.reach(), Reach::Sigma(0.0));
    assert_eq!(linear.timestep_stiffness(own, 1.0, 1.0), 1e7);
    assert_eq!(
        mie.timestep_stiffness(own, 1e-6, 1e-6),
        OVERLAP_STIFFNESS_FACTOR * 42.0 * 0.039 / 2e-6
    );
    assert_eq!(PassThrough.timestep_stiffness(own, 1.0, 1.0), 0.0);
    for l in laws {
        assert!(l.validate(&sand, &sand, true).is_ok(), "{}", l.name());
        assert!(!l.describe().is_empty());
    }
    let e = mie.validate(&sand, &sand, false).unwrap_err().to_string();
    assert!(e.contains("different kinds (sediment, sediment)"), "{e}");
    let bad = MieLaw {
        cutoff: Some(0.5),
        ..mie
    };
    assert!(bad.validate(&sand, &sand, true).is_err());
}

#[test]
fn a_pair_without_a_law_is_refused_naming_both_kinds() {
    let mut s = five_kinds();
    // Editing the table: Mie between two kinds, a kind the scene lacks.
    let mie = s.interactions.law(HYDRATE, HYDRATE).unwrap().clone();
    let e = s.set_law(HYDRATE, METHANE, mie).unwrap_err().to_string();
    assert!(e.contains("(hydrate, methane)"), "{e}");
    let e = s
        .set_law(SAND, KindId(9), PairLaw::None(PassThrough))
        .unwrap_err()
        .to_string();
    assert!(e.contains("kind 9"), "{e}");
    // Inserting a disk of a sixth kind that has no law with silt.
    let grit = s
        .add_kind(Kind {
            name: "grit".into(),
            role: Role::Sediment,
            material: springs(5e7, 0.6, 2700.0),
        })
        .unwrap();
    for other in [SAND, CLAY, HYDRATE, METHANE, grit] {
        let law = PairLaw::linear_between(&s.kinds[other.index()], &s.kinds[grit.index()]);
        s.set_law(other, grit, law).unwrap();
    }
    let n = s.particles.len();
    let disk = NewParticle {
        pos: Vector2::new(4e-3, 4e-3),
        vel: Vector2::zeros(),
        omega: 0.0,
        radius: 1e-4,
        density: 2700.0,
        kind: grit,
    };
    let e = s.insert_particle(disk.clone()).unwrap_err().to_string();
    assert!(
        e.contains("grit disk has no interaction law with silt"),
        "{e}"
    );
    assert!(e.contains("(silt, grit)"), "{e}");
    assert_eq!(s.particles.len(), n, "nothing inserted");
    let law = PairLaw::linear_between(&s.kinds[SILT.index()], &s.kinds[grit.index()]);
    s.set_law(SILT, grit, law).unwrap();
    s.insert_particle(disk).unwrap();
    s.check_interactions().unwrap();
    // An entry taken out of the table: the check before a stage names it.
    s.interactions
        .entries
        .retain(|e| (e.a, e.b) != (CLAY, HYDRATE));
    let e = s.check_interactions().unwrap_err().to_string();
    assert!(e.contains("(clay, hydrate)"), "{e}");
    // A particle naming a kind the scene lacks.
    let mut t = five_kinds();
    t.particles.kind[0] = KindId(5);
    let e = t.check_interactions().unwrap_err().to_string();
    assert!(e.contains("names kind 5"), "{e}");
}

#[test]
fn inspect_shows_the_kinds_and_the_laws_with_their_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let path = common::root().join("pipeline/pore_growth.toml");
    let r = common::run(&path, dir.path(), None, &[], None);
    let grown = dir
        .path()
        .join(format!("checkpoints/{}.ckpt", r.last().unwrap().id));
    let o = common::cli(&["inspect", grown.to_str().unwrap()]);
    let out = common::stdout(&o);
    assert!(o.status.success(), "{}", common::stderr(&o));
    assert!(
        out.contains("kinds        sediment (sediment; kn ")
            && out.contains("; hydrate (hydrate; kn "),
        "{out}"
    );
    assert!(
        out.contains("sediment–sediment linear contact (kn ")
            && out.contains("sediment–hydrate linear contact (kn ")
            && out.contains("hydrate–hydrate Mie 7-6 (γ "),
        "{out}"
    );
}
