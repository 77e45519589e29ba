//! The compress stage: servo walls reach their target stress, and the wall
//! stress agrees with the Love–Weber contact stress at equilibrium.

mod common;

use clathrate::analysis::{contact_stress, wall_stress};
use clathrate::model::walls::{RIGHT, TOP};
use clathrate::model::Scene;

fn wall_normal_stress(s: &Scene, w: usize) -> f64 {
    let f: f64 = s
        .contacts
        .walls
        .iter()
        .filter(|c| c.w as usize == w)
        .map(|c| c.fn_)
        .sum();
    f / s.walls.length(w)
}

#[test]
fn oedometric_compression_reaches_target_within_one_percent() {
    let dir = tempfile::tempdir().unwrap();
    let r = common::run(&common::oedometer(), dir.path(), None, &[], None);
    let c = common::load(dir.path(), &r[1].id);
    let target = 1.0e5;
    let top = wall_normal_stress(&c.scene, TOP);
    assert!(
        ((top - target) / target).abs() < 0.01,
        "top wall stress {top} Pa vs target {target}"
    );

    // Walls vs contacts (Love–Weber), within 3 %.
    let (w, k) = (wall_stress(&c.scene), contact_stress(&c.scene));
    for (i, name) in [(0, "xx"), (1, "yy")] {
        let rel = (k[(i, i)] - w[(i, i)]) / w[(i, i)];
        assert!(
            rel.abs() < 0.03,
            "σ{name}: walls {} vs contacts {} ({rel:+.3})",
            w[(i, i)],
            k[(i, i)]
        );
    }
    // Oedometric: K0 = σxx/σyy is a real lateral stress ratio, not a target.
    let k0 = w[(0, 0)] / w[(1, 1)];
    assert!(k0 > 0.2 && k0 < 1.5, "K0 = {k0}");
}

#[test]
fn isotropic_compression_holds_both_axes() {
    let dir = tempfile::tempdir().unwrap();
    let sets = ["compress.mode=\"isotropic\"", "compress.stress_x=8e4"];
    let r = common::run(&common::oedometer(), dir.path(), None, &sets, None);
    let c = common::load(dir.path(), &r[1].id);
    let top = wall_normal_stress(&c.scene, TOP);
    let right = wall_normal_stress(&c.scene, RIGHT);
    assert!(((top - 1e5) / 1e5).abs() < 0.01, "top {top}");
    assert!(((right - 8e4) / 8e4).abs() < 0.01, "right {right}");
    let (w, k) = (wall_stress(&c.scene), contact_stress(&c.scene));
    assert!(((k[(0, 0)] - w[(0, 0)]) / w[(0, 0)]).abs() < 0.03);
    assert!(((k[(1, 1)] - w[(1, 1)]) / w[(1, 1)]).abs() < 0.03);
}
