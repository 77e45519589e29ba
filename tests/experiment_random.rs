//! Random ensembles (thesis p2 §3.2): the extraction energy settles from
//! 10–20 disks on, a 6σ cutoff matches no cutoff, 3σ is close.

use clathrate::experiments::random_ensemble::{big_block, ensemble, extract, RandomEnsembleParams};

fn normalized(
    p: &RandomEnsembleParams,
    block: &clathrate::model::Scene,
    n: u32,
    cutoff: Option<f64>,
) -> f64 {
    let (mut s, half) = ensemble(p, block, n, cutoff, 1.0);
    let d = 2.0 * s.particles.radius[s.particles.len() - 1];
    let (e, _) = extract(p, &mut s, half, false).unwrap();
    e / (6.0 * p.gamma * d)
}

#[test]
fn extraction_energy_plateaus_and_cutoff_six_is_quasi_perfect() {
    let p: RandomEnsembleParams = toml::from_str("sizes = [200]\nsteps = 800").unwrap();
    let block = big_block(&p, 1).unwrap();
    let e50 = normalized(&p, &block, 50, None);
    let e200 = normalized(&p, &block, 200, None);
    let e5 = normalized(&p, &block, 5, None);
    assert!(
        ((e200 - e50) / e200).abs() < 0.02,
        "plateau: 50 → {e50:.4}, 200 → {e200:.4}"
    );
    assert!(
        e5 < 0.9 * e200,
        "a 5-disk ensemble is not on the plateau: {e5:.4}"
    );
    // Averaged over blocks (one block scatters by about ±10 %): more than
    // the nearest-neighbour energy (long-range part), less than the
    // close-packed 1.329.
    let mean = (1..=3)
        .map(|seed| normalized(&p, &big_block(&p, seed).unwrap(), 200, None))
        .sum::<f64>()
        / 3.0;
    assert!(mean > 1.0 && mean < 1.329, "plateau value {mean:.4}");
    let six = normalized(&p, &block, 200, Some(6.0));
    let three = normalized(&p, &block, 200, Some(3.0));
    assert!(
        ((six - e200) / e200).abs() < 0.01,
        "6σ: {six:.4} vs {e200:.4}"
    );
    assert!(
        ((three - e200) / e200).abs() < 0.08,
        "3σ: {three:.4} vs {e200:.4}"
    );
    assert!(three < six);
}
