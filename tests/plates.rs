//! The `plates` stage (thesis p3 §4.1): disks replaced by rigid plates of
//! aligned disks within ±30°, then compressed, bonded and sheared;
//! byte-identical across thread counts and on restart from the bond stage.

mod common;

use clathrate::analysis::{contact_stress, wall_stress};

fn plates_pipeline() -> std::path::PathBuf {
    common::root().join("pipeline/plates.toml")
}

#[test]
fn plates_replace_disks_inside_their_outline() {
    let dir = tempfile::tempdir().unwrap();
    let r = common::run(&plates_pipeline(), dir.path(), None, &[], Some("plates"));
    let disks = common::load(dir.path(), &r[0].id).scene;
    let plates = common::load(dir.path(), &r[1].id).scene;
    assert_eq!(plates.clumps.len(), disks.particles.len());
    assert_eq!(plates.particles.len(), 3 * disks.particles.len());
    for (k, c) in plates.clumps.iter().enumerate() {
        let (centre, big) = (disks.particles.pos[k], disks.particles.radius[k]);
        assert!(
            (c.com - centre).norm() < 1e-12 * big.max(1.0),
            "plate {k} not centred"
        );
        for &m in &c.members {
            let m = m as usize;
            let p = &plates.particles;
            // Inside the replaced disk, radius R/3, aligned within ±30°.
            assert!((p.pos[m] - centre).norm() + p.radius[m] <= big * (1.0 + 1e-12));
            assert!((p.radius[m] - big / 3.0).abs() < 1e-15);
            let d = p.pos[c.members[2] as usize] - p.pos[c.members[0] as usize];
            let angle = d.y.atan2(d.x).to_degrees();
            assert!(angle.abs() <= 30.0 + 1e-9, "plate {k} at {angle}°");
        }
    }
}

#[test]
fn compressed_plates_reach_target_and_stresses_agree() {
    let dir = tempfile::tempdir().unwrap();
    let r = common::run(&plates_pipeline(), dir.path(), None, &[], None);
    let s = common::load(dir.path(), &r[2].id).scene;
    let (w, k) = (wall_stress(&s), contact_stress(&s));
    assert!(((w[(1, 1)] - 1e5) / 1e5).abs() < 0.01, "σyy {}", w[(1, 1)]);
    for i in 0..2 {
        let rel = (k[(i, i)] - w[(i, i)]) / w[(i, i)];
        assert!(
            rel.abs() < 0.03,
            "σ{i}{i}: walls {} vs contacts {}",
            w[(i, i)],
            k[(i, i)]
        );
    }
    // Members of one plate are never in contact.
    for c in &s.contacts.pairs {
        let (a, b) = (
            s.particles.clump[c.i as usize],
            s.particles.clump[c.j as usize],
        );
        assert!(a != b, "contact inside plate {a:?}");
    }
}

#[test]
fn plate_pipeline_is_identical_across_threads_and_restart() {
    let (a, b, c) = (
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
        tempfile::tempdir().unwrap(),
    );
    let one = common::run(&plates_pipeline(), a.path(), Some(1), &[], None);
    let two = common::run(&plates_pipeline(), b.path(), Some(2), &[], None);
    assert_eq!(one, two);
    assert_eq!(common::tree(a.path()), common::tree(b.path()));
    // Restart from the cached bond checkpoint (separate process).
    common::run(&plates_pipeline(), c.path(), None, &[], Some("bond"));
    let o = common::cli(&[
        "run",
        "pipeline/plates.toml",
        "--cache",
        c.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let out = common::stdout(&o);
    assert!(out.contains(&format!("bond hit {}", one[3].id)), "{out}");
    assert!(out.contains(&format!("shear miss {}", one[4].id)), "{out}");
}
