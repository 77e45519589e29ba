//! Methane hydrate stability in seawater (thesis introduction, fig. t-f2).
//!
//! Phase boundary: the seawater fit of Dickens & Quinby-Hunt (1994),
//! "Methane hydrate stability in seawater", Geophys. Res. Lett. 21(19),
//! 2115–2118: 1/T = 3.79×10⁻³ − 2.83×10⁻⁴ log₁₀ P, T in K, P in MPa
//! (fitted for 2.5–10 MPa; used beyond that as an extrapolation).
//! Pressure is hydrostatic, P = P_atm + ρ_sw g z, in the water column and in
//! the pore water below the seafloor. The water column follows
//! T(z) = T_deep + (T_surface − T_deep) e^(−z/z_T); below the seafloor the
//! temperature rises with a constant geothermal gradient.

/// Equilibrium temperature, °C, at pressure `p_mpa`.
pub fn equilibrium_temperature(p_mpa: f64) -> f64 {
    1.0 / (3.79e-3 - 2.83e-4 * p_mpa.log10()) - 273.15
}

#[derive(Clone, Debug, PartialEq)]
pub struct Ocean {
    /// Sea-surface temperature, °C.
    pub t_surface: f64,
    /// Deep-water temperature, °C.
    pub t_deep: f64,
    /// e-folding depth of the thermocline, m.
    pub thermocline: f64,
    /// Geothermal gradient in the sediment, K/m.
    pub gradient: f64,
    /// Seawater density, kg/m³.
    pub density: f64,
}

impl Default for Ocean {
    fn default() -> Self {
        // Cold-margin values (e.g. the Norwegian margin): −1 °C bottom water.
        Ocean {
            t_surface: 12.0,
            t_deep: -1.0,
            thermocline: 300.0,
            gradient: 0.03,
            density: 1030.0,
        }
    }
}

impl Ocean {
    /// Pressure at depth `z` below sea level, MPa.
    pub fn pressure(&self, z: f64) -> f64 {
        0.101325 + self.density * 9.81 * z * 1e-6
    }

    pub fn water_temperature(&self, z: f64) -> f64 {
        self.t_deep + (self.t_surface - self.t_deep) * (-z / self.thermocline).exp()
    }

    /// Temperature at depth `z` for a seafloor at `water_depth`.
    pub fn temperature(&self, z: f64, water_depth: f64) -> f64 {
        if z <= water_depth {
            self.water_temperature(z)
        } else {
            self.water_temperature(water_depth) + self.gradient * (z - water_depth)
        }
    }

    /// Thickness of the gas hydrate stability zone below a seafloor at
    /// `water_depth`, m (0 when the seafloor itself is too warm).
    pub fn ghsz_thickness(&self, water_depth: f64) -> f64 {
        let margin = |h: f64| {
            let z = water_depth + h;
            equilibrium_temperature(self.pressure(z)) - self.temperature(z, water_depth)
        };
        if margin(0.0) <= 0.0 {
            return 0.0;
        }
        // The geotherm outruns the boundary: bracket, then bisect.
        let mut hi = 100.0;
        while margin(hi) > 0.0 {
            hi *= 2.0;
        }
        let mut lo = 0.0;
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if margin(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dickens_fit_values() {
        // 1/T = 3.79e-3 − 2.83e-4 log10(5) → T = 278.4 K at 5 MPa.
        assert!((equilibrium_temperature(5.0) - 5.24).abs() < 0.05);
        assert!(equilibrium_temperature(10.0) > equilibrium_temperature(5.0));
    }

    #[test]
    fn stability_zone_thickens_with_water_depth() {
        let o = Ocean::default();
        assert_eq!(o.ghsz_thickness(100.0), 0.0);
        let t: Vec<f64> = [500.0, 1000.0, 2000.0, 3000.0]
            .iter()
            .map(|&d| o.ghsz_thickness(d))
            .collect();
        assert!(t.windows(2).all(|w| w[1] > w[0]), "{t:?}");
        assert!(t[1] > 100.0 && t[1] < 1000.0, "{t:?}");
    }
}
