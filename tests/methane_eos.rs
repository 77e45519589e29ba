//! Methane's equation of state (Setzmann & Wagner 1991, src/materials/
//! methane.rs) against the reference table data/reference/methane_density.csv
//! (CoolProp 8.1's implementation of the same equation; the NIST Webbook
//! tables come from it too): 35 states, 0–40 °C, 0.1–100 MPa.

use clathrate::materials::methane;

fn reference() -> Vec<(f64, f64, f64, f64)> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/data/reference/methane_density.csv"
    );
    let mut r = csv::Reader::from_path(path).expect("the reference table");
    r.records()
        .map(|row| {
            let row = row.expect("a row");
            let v: Vec<f64> = row.iter().map(|x| x.parse().expect("a number")).collect();
            (v[0], v[1], v[2], v[3])
        })
        .collect()
}

/// The issue asks for 0.5 %; the same equation solved to machine
/// precision agrees to the table's 11 digits, so a wrong coefficient
/// cannot hide.
const DENSITY_TOLERANCE: f64 = 1e-9;
/// The bulk modulus (a derivative) to the same digits.
const BULK_TOLERANCE: f64 = 1e-9;

#[test]
fn density_and_bulk_modulus_match_the_reference_table() {
    let table = reference();
    assert_eq!(table.len(), 35);
    for (t, p, rho, k) in table {
        let s = methane::state(t, p).unwrap();
        let e_rho = s.density / rho - 1.0;
        let e_k = s.bulk_modulus / k - 1.0;
        assert!(
            e_rho.abs() < DENSITY_TOLERANCE,
            "{t} K {p} Pa: ρ {} vs {rho}",
            s.density
        );
        assert!(
            e_k.abs() < BULK_TOLERANCE,
            "{t} K {p} Pa: K {} vs {k}",
            s.bulk_modulus
        );
    }
}

/// The three states the issue names, at 4 °C, within its 0.5 %.
#[test]
fn seafloor_densities_at_five_ten_and_twenty_mpa() {
    for (p, rho) in [(5e6, 39.1164), (10e6, 87.3150), (20e6, 181.2668)] {
        let s = methane::state(277.15, p).unwrap();
        assert!((s.density / rho - 1.0).abs() < 0.005, "{p}: {}", s.density);
    }
}

#[test]
fn states_outside_the_equation_are_named_errors() {
    let e = methane::state(100.0, 1e6).unwrap_err();
    assert_eq!(
        clathrate::error::kind(&e),
        Some(clathrate::error::Kind::BadInput)
    );
    assert!(e.to_string().contains("100 K"), "{e}");
    let e = methane::state(277.15, 5e9).unwrap_err();
    assert!(e.to_string().contains("5000000000 Pa"), "{e}");
}
