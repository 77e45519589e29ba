//! Methane hydrate as a store of methane: its composition CH₄·nH₂O and
//! density fix how much methane and water a decaying hydrate disk releases
//! (the decay's mass balance).
//!
//! The thesis (§1.1) gives the ideal structure-I cell, 8 CH₄ · 46 H₂O
//! (n = 5.75, every cage filled), and "the 164 fold volume as methane gas
//! and the 0.9 fold volume as water" per volume of hydrate; the density is
//! the grow stage's default, 920 kg/m³ (0.91–0.93 g/cm³ for methane
//! hydrate, Sloan & Koh 2008, "Clathrate Hydrates of Natural Gases", 3rd
//! ed., ch. 2). `tests` checks the thesis' two volumes against these.

use crate::error::bad_input;
use anyhow::Result;

/// Molar mass of methane, kg/mol (as the equation of state's).
pub const M_METHANE: f64 = super::methane::MOLAR_MASS;
/// Molar mass of water, kg/mol.
pub const M_WATER: f64 = 0.018015268;

/// Composition and density of a hydrate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hydrate {
    /// Water molecules per methane molecule, n of CH₄·nH₂O.
    pub hydration_number: f64,
    /// Density, kg/m³.
    pub density: f64,
}

impl Hydrate {
    /// The thesis' hydrate: 8 CH₄ · 46 H₂O at 920 kg/m³.
    pub const THESIS: Hydrate = Hydrate {
        hydration_number: 46.0 / 8.0,
        density: 920.0,
    };

    /// A hydrate of hydration number `n` (5.75 … 8: from every cage filled
    /// to the least occupancy a structure-I hydrate is stable at) and
    /// density `density` (800 … 1100 kg/m³).
    pub fn new(n: f64, density: f64) -> Result<Hydrate> {
        if !(5.75..=8.0).contains(&n) {
            return Err(bad_input(format!(
                "hydration number {n}: structure-I methane hydrate has 5.75 (every cage \
                 filled) … 8 water molecules per methane"
            )));
        }
        if !(800.0..=1100.0).contains(&density) {
            return Err(bad_input(format!(
                "hydrate density {density} kg/m³: methane hydrate is 800 … 1100 kg/m³"
            )));
        }
        Ok(Hydrate {
            hydration_number: n,
            density,
        })
    }

    /// Mass of methane per mass of hydrate.
    pub fn methane_mass_fraction(&self) -> f64 {
        M_METHANE / (M_METHANE + self.hydration_number * M_WATER)
    }

    /// Mass of water per mass of hydrate.
    pub fn water_mass_fraction(&self) -> f64 {
        1.0 - self.methane_mass_fraction()
    }

    /// (methane, water) masses, kg, released by `mass` kg of hydrate.
    pub fn released(&self, mass: f64) -> (f64, f64) {
        let methane = mass * self.methane_mass_fraction();
        (methane, mass - methane)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::materials::methane;

    #[test]
    fn mass_balance_is_exact_and_fractions_match_the_formula() {
        let h = Hydrate::THESIS;
        let w = h.methane_mass_fraction();
        assert!((w - 16.0428 / (16.0428 + 5.75 * 18.015268)).abs() < 1e-12);
        for m in [1e-15, 1e-6, 1.0, 920.0] {
            let (c, water) = h.released(m);
            assert_eq!(c + water, m);
        }
    }

    /// The thesis' "164 fold volume as methane gas" (at 0 °C, 1 atm, the
    /// methane density from the equation of state) within 5 % — measured:
    /// 172 volumes, +4.8 % (164 at this density means n ≈ 6.1) — and its
    /// "0.9 fold volume as water": n = 5.75 at 920 kg/m³ releases 0.80
    /// volumes of water (999.84 kg/m³ at 0 °C), 11 % below the thesis'
    /// figure — the commonly quoted 0.8 (Kvenvolden 1993).
    #[test]
    fn the_thesis_volumes_of_gas_and_water_per_volume_of_hydrate() {
        let h = Hydrate::THESIS;
        let stp = methane::state(273.15, 101_325.0).unwrap().density;
        let (c, water) = h.released(h.density);
        let gas = c / stp;
        assert!((gas / 164.0 - 1.0).abs() < 0.05, "{gas} volumes of gas");
        let liquid = water / 999.84;
        assert!((liquid - 0.80).abs() < 0.01, "{liquid} volumes of water");
    }

    #[test]
    fn out_of_range_compositions_are_named() {
        assert!(Hydrate::new(5.0, 920.0)
            .unwrap_err()
            .to_string()
            .contains("5.75"));
        assert!(Hydrate::new(6.0, 2000.0)
            .unwrap_err()
            .to_string()
            .contains("2000"));
        assert!(Hydrate::new(f64::NAN, 920.0).is_err());
        assert_eq!(Hydrate::new(6.0, 920.0).unwrap().hydration_number, 6.0);
    }
}
