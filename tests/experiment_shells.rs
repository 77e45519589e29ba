//! Close-packed shells (thesis p2 §3.1): the engine's Mie pass against the
//! analytic separation energies.

use clathrate::experiments::shells::{analytic_energy, pull_out, ShellsParams};

fn params() -> ShellsParams {
    toml::from_str("gamma = 1.0\ndiameter = 0.5").unwrap()
}

#[test]
fn one_shell_separation_energy_is_two_gamma_sigma() {
    let p = params();
    let expected = 2.0 * p.gamma * p.diameter; // 1 J/m
    assert!((analytic_energy(&p, 1) - expected).abs() < 1e-12);
    let e = pull_out(&p, 1, 2000).unwrap();
    assert!(
        ((e - expected) / expected).abs() < 1e-3,
        "DEM one shell: {e} vs {expected}"
    );
}

#[test]
fn shells_curve_flattens_at_the_thesis_asymptote() {
    let p = params();
    let one = 2.0 * p.gamma * p.diameter;
    let e: Vec<f64> = (1..=10)
        .map(|k| pull_out(&p, k, 2000).unwrap() / one)
        .collect();
    // Thesis: 132.9 % of the nearest-neighbour value.
    assert!(
        ((e[9] - 1.329) / 1.329).abs() < 0.005,
        "10 shells: {:.4}",
        e[9]
    );
    // Rising, and flat (within 1 %) from 4 shells on but not before.
    assert!(e.windows(2).all(|w| w[1] > w[0]), "{e:?}");
    for (k, v) in e.iter().enumerate() {
        let off = (e[9] - v) / e[9];
        if k + 1 >= 4 {
            assert!(
                off < 0.01,
                "shell {}: {v:.4} is {off:.4} below 10 shells",
                k + 1
            );
        } else {
            assert!(off > 0.01, "shell {} already flat: {v:.4}", k + 1);
        }
    }
    // The DEM sum converges on the analytic value with the step count.
    let a = analytic_energy(&p, 10) / one;
    let coarse = pull_out(&p, 10, 100).unwrap() / one;
    assert!((e[9] - a).abs() < (coarse - a).abs());
    assert!(
        ((e[9] - a) / a).abs() < 0.002,
        "2000 steps {:.5} vs analytic {a:.5}",
        e[9]
    );
}

#[test]
fn cutoff_and_correction_scale_the_energy() {
    let mut p = params();
    p.correction = 1.0 / 1.329;
    let e = pull_out(&p, 10, 2000).unwrap();
    assert!(((e - 1.0) / 1.0).abs() < 0.005, "corrected 10 shells: {e}");
    p.correction = 1.0;
    p.cutoff = Some(2.5);
    let with_cut = analytic_energy(&p, 10);
    assert!(with_cut < analytic_energy(&params(), 10));
    assert!(with_cut > 1.0);
}
