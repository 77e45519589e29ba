//! The critical time step estimate (`engine::critical_dt`), which hoists
//! the radius-free law stiffness per kind and runs chunked loops, against
//! the plain per-disk fold of every law it replaced: the same bits.
//! (An integration test: the scene comes from the benchmark module, which
//! the hashed engine code must not use.)

use clathrate::bench::growth::growing_cluster;
use clathrate::engine::critical_dt;
use clathrate::model::{KindId, Scene};

/// The estimate as first written: every law folded per disk.
fn reference(scene: &Scene) -> Option<f64> {
    let p = &scene.particles;
    let nk = scene.kinds.len();
    let mut r_min = vec![f64::INFINITY; nk];
    for i in 0..p.len() {
        let k = p.kind[i].index();
        r_min[k] = r_min[k].min(p.radius[i]);
    }
    (0..p.len())
        .filter(|&i| !p.fixed[i])
        .map(|i| {
            let own = &scene.kind_of(i).material;
            let mut k = own.kn.max(own.ks);
            for b in (0..nk).filter(|&b| r_min[b].is_finite()) {
                if let Some(law) = scene.interactions.law(p.kind[i], KindId(b as u32)) {
                    k = k.max(law.law().timestep_stiffness(own, p.radius[i], r_min[b]));
                }
            }
            p.mass(i) / k
        })
        .reduce(f64::min)
        .map(f64::sqrt)
}

#[test]
fn the_hoisted_estimate_is_the_per_disk_fold_bit_for_bit() {
    // Hydrate (Mie 7-6 with its own kind, linear contact with grains)
    // and grains, over more than one chunk, some disks fixed.
    let mut s = growing_cluster(9000);
    for i in (0..s.particles.len()).step_by(7) {
        s.particles.fixed[i] = true;
    }
    let dt = critical_dt(&s).expect("free disks");
    assert_eq!(dt.to_bits(), reference(&s).unwrap().to_bits());
    // The smallest free disk sets it; freeing nothing changes nothing.
    s.particles.radius[1] *= 0.5;
    assert_eq!(
        critical_dt(&s).map(f64::to_bits),
        reference(&s).map(f64::to_bits)
    );
    assert!(critical_dt(&s).unwrap() < dt);
    // Nothing free: nothing to integrate.
    s.particles.fixed.iter_mut().for_each(|f| *f = true);
    assert_eq!(critical_dt(&s), None);
}
