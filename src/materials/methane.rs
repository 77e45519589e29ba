//! Methane's density and isothermal bulk modulus at a pressure and a
//! temperature, from the reference equation of state of
//! U. Setzmann & W. Wagner (1991), "A new equation of state and tables of
//! thermodynamic properties for methane covering the range from the
//! melting line to 625 K at pressures up to 1000 MPa", J. Phys. Chem. Ref.
//! Data 20(6), 1061–1155 — the equation behind the NIST Webbook's and
//! CoolProp's methane tables.
//!
//! The equation is a fundamental one in the reduced Helmholtz energy,
//! α(δ, τ) = α⁰(δ, τ) + αʳ(δ, τ), δ = ρ/ρc, τ = Tc/T. Pressure and its
//! density derivative need only the residual part:
//! p = ρRT (1 + δ αʳ_δ), ∂p/∂ρ|_T = RT (1 + 2δ αʳ_δ + δ² αʳ_δδ).
//! αʳ has 36 power terms n δ^d τ^t e^(−δ^l) (l = 0: no exponential) and
//! four Gaussian bell terms n δ^d τ^t e^(−η(δ−ε)² − β(τ−γ)²); the
//! coefficients are the paper's Table 5 (as CoolProp 8.1 distributes them).
//!
//! Only supercritical states are solved (T ≥ Tc = 190.564 K, every
//! seafloor temperature): there p(ρ) rises monotonically and a pressure
//! has one density. Below Tc a pressure can have a gas and a liquid root;
//! such a state is refused rather than guessed.

use crate::error::bad_input;
use anyhow::Result;

/// Critical temperature, K (Setzmann & Wagner 1991).
pub const T_CRITICAL: f64 = 190.564;
/// Critical density, mol/m³.
pub const RHO_CRITICAL_MOLAR: f64 = 10139.128;
/// Molar gas constant of the equation, J/(mol K).
pub const R_MOLAR: f64 = 8.31451;
/// Molar mass of methane, kg/mol.
pub const MOLAR_MASS: f64 = 0.0160428;
/// The equation's upper temperature, K.
pub const T_MAX: f64 = 625.0;
/// The equation's upper pressure, Pa.
pub const P_MAX: f64 = 1.0e9;

/// (n, d, t, l) of the 36 power terms.
const POWER: [(f64, i32, f64, i32); 36] = [
    (0.04367901028, 1, -0.5, 0),
    (0.6709236199, 1, 0.5, 0),
    (-1.765577859, 1, 1.0, 0),
    (0.8582330241, 2, 0.5, 0),
    (-1.206513052, 2, 1.0, 0),
    (0.512046722, 2, 1.5, 0),
    (-0.0004000010791, 2, 4.5, 0),
    (-0.01247842423, 3, 0.0, 0),
    (0.03100269701, 4, 1.0, 0),
    (0.001754748522, 4, 3.0, 0),
    (-3.171921605e-06, 8, 1.0, 0),
    (-2.24034684e-06, 9, 3.0, 0),
    (2.947056156e-07, 10, 3.0, 0),
    (0.1830487909, 1, 0.0, 1),
    (0.1511883679, 1, 1.0, 1),
    (-0.4289363877, 1, 2.0, 1),
    (0.06894002446, 2, 0.0, 1),
    (-0.01408313996, 4, 0.0, 1),
    (-0.0306305483, 5, 2.0, 1),
    (-0.02969906708, 6, 2.0, 1),
    (-0.01932040831, 1, 5.0, 2),
    (-0.1105739959, 2, 5.0, 2),
    (0.09952548995, 3, 5.0, 2),
    (0.008548437825, 4, 2.0, 2),
    (-0.06150555662, 4, 4.0, 2),
    (-0.04291792423, 3, 12.0, 3),
    (-0.0181320729, 5, 8.0, 3),
    (0.0344590476, 5, 10.0, 3),
    (-0.00238591945, 8, 10.0, 3),
    (-0.01159094939, 2, 10.0, 4),
    (0.06641693602, 3, 14.0, 4),
    (-0.0237154959, 4, 12.0, 4),
    (-0.03961624905, 4, 18.0, 4),
    (-0.01387292044, 4, 22.0, 4),
    (0.03389489599, 5, 18.0, 4),
    (-0.002927378753, 6, 14.0, 4),
];

/// (n, d, t, η, β, γ, ε) of the four Gaussian terms.
const GAUSSIAN: [(f64, i32, f64, f64, f64, f64, f64); 4] = [
    (9.324799946e-05, 2, 2.0, 20.0, 200.0, 1.07, 1.0),
    (-6.287171518, 0, 0.0, 40.0, 250.0, 1.11, 1.0),
    (12.71069467, 0, 1.0, 40.0, 250.0, 1.11, 1.0),
    (-6.423953466, 0, 2.0, 40.0, 250.0, 1.11, 1.0),
];

/// δ αʳ_δ and δ² αʳ_δδ at (δ, τ).
fn residual_delta_derivatives(delta: f64, tau: f64) -> (f64, f64) {
    let (mut d1, mut d2) = (0.0, 0.0);
    for &(n, d, t, l) in &POWER {
        let df = f64::from(d);
        let (e, ld) = if l == 0 {
            (1.0, 0.0)
        } else {
            let dl = delta.powi(l);
            ((-dl).exp(), f64::from(l) * dl)
        };
        let term = n * delta.powi(d) * tau.powf(t) * e;
        let a = df - ld;
        d1 += term * a;
        d2 += term * (a * a - df - (f64::from(l) - 1.0) * ld);
    }
    for &(n, d, t, eta, beta, gamma, eps) in &GAUSSIAN {
        let df = f64::from(d);
        let term = n
            * delta.powi(d)
            * tau.powf(t)
            * (-eta * (delta - eps).powi(2) - beta * (tau - gamma).powi(2)).exp();
        let a = df - 2.0 * eta * delta * (delta - eps);
        d1 += term * a;
        d2 += term * (a * a - df - 2.0 * eta * delta * delta);
    }
    (d1, d2)
}

/// Pressure, Pa, at molar density `rho` (mol/m³) and temperature `t` (K).
pub fn pressure(rho: f64, t: f64) -> f64 {
    let (d1, _) = residual_delta_derivatives(rho / RHO_CRITICAL_MOLAR, T_CRITICAL / t);
    rho * R_MOLAR * t * (1.0 + d1)
}

/// ∂p/∂ρ at constant temperature, Pa m³/mol.
fn pressure_slope(rho: f64, t: f64) -> f64 {
    let (d1, d2) = residual_delta_derivatives(rho / RHO_CRITICAL_MOLAR, T_CRITICAL / t);
    R_MOLAR * t * (1.0 + 2.0 * d1 + d2)
}

/// Methane at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MethaneState {
    /// Temperature, K.
    pub temperature: f64,
    /// Pressure, Pa.
    pub pressure: f64,
    /// Mass density, kg/m³.
    pub density: f64,
    /// Molar density, mol/m³.
    pub molar_density: f64,
    /// Compressibility factor Z = p / (ρRT).
    pub compressibility_factor: f64,
    /// Isothermal bulk modulus K_T = ρ ∂p/∂ρ|_T, Pa: the gas's stiffness.
    pub bulk_modulus: f64,
}

/// Methane at `temperature` (K) and `pressure` (Pa), supercritical only
/// (module docs); a state outside the equation's range is a named error.
pub fn state(temperature: f64, pressure_pa: f64) -> Result<MethaneState> {
    if !(T_CRITICAL..=T_MAX).contains(&temperature) {
        return Err(bad_input(format!(
            "methane temperature {temperature} K: the equation of state is solved for \
             {T_CRITICAL} K (critical point) … {T_MAX} K only"
        )));
    }
    if !(pressure_pa > 0.0 && pressure_pa <= P_MAX) {
        return Err(bad_input(format!(
            "methane pressure {pressure_pa} Pa: the equation of state holds for 0 < p ≤ {P_MAX:e} Pa"
        )));
    }
    // Bracket the root: p(0) = 0 and p rises with ρ above Tc.
    let (mut lo, mut hi) = (0.0, pressure_pa / (R_MOLAR * temperature));
    let rho_limit = 6.0 * RHO_CRITICAL_MOLAR;
    while pressure(hi, temperature) < pressure_pa {
        lo = hi;
        hi *= 2.0;
        if hi > rho_limit {
            return Err(bad_input(format!(
                "methane at {temperature} K and {pressure_pa} Pa: no density below \
                 {rho_limit} mol/m³ reaches the pressure"
            )));
        }
    }
    // Newton's method kept inside the bracket (bisection where it leaves).
    let mut rho = 0.5 * (lo + hi);
    for _ in 0..200 {
        let f = pressure(rho, temperature) - pressure_pa;
        if f > 0.0 {
            hi = rho;
        } else {
            lo = rho;
        }
        let slope = pressure_slope(rho, temperature);
        let newton = rho - f / slope;
        let next = if slope > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        let done = (next - rho).abs() <= 1e-14 * rho;
        rho = next;
        if done {
            break;
        }
    }
    let slope = pressure_slope(rho, temperature);
    Ok(MethaneState {
        temperature,
        pressure: pressure_pa,
        density: rho * MOLAR_MASS,
        molar_density: rho,
        compressibility_factor: pressure_pa / (rho * R_MOLAR * temperature),
        bulk_modulus: rho * slope,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_states_outside_the_equation() {
        for (t, p) in [
            (150.0, 1e6),
            (700.0, 1e6),
            (277.15, 0.0),
            (277.15, -1.0),
            (277.15, 2e9),
            (f64::NAN, 1e6),
            (277.15, f64::NAN),
        ] {
            let e = state(t, p).unwrap_err().to_string();
            assert!(e.contains("methane"), "{e}");
        }
    }

    #[test]
    fn dilute_methane_is_an_ideal_gas() {
        let s = state(277.15, 1e3).unwrap();
        assert!((s.compressibility_factor - 1.0).abs() < 1e-4, "{s:?}");
        assert!((s.bulk_modulus / 1e3 - 1.0).abs() < 2e-4, "{s:?}");
    }

    #[test]
    fn the_solved_density_reproduces_its_pressure() {
        for p in [1e5, 5e6, 1e7, 2e7, 1e8, 5e8] {
            let s = state(300.0, p).unwrap();
            let back = pressure(s.molar_density, 300.0);
            assert!((back / p - 1.0).abs() < 1e-12, "{p}: {back}");
        }
    }
}
