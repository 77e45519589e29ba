//! Mohr–Coulomb envelope τ = c + σ tan φ fitted by least squares to
//! (normal stress, peak shear stress) pairs of shear-box tests.

/// Fitted envelope: friction angle φ (degrees), cohesion c (Pa) and the
/// coefficient of determination R².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MohrCoulomb {
    pub friction_angle_deg: f64,
    pub cohesion: f64,
    pub r_squared: f64,
}

impl MohrCoulomb {
    /// Least-squares line through (σ, τ); `None` with fewer than two
    /// distinct normal stresses.
    pub fn fit(points: &[(f64, f64)]) -> Option<Self> {
        let n = points.len() as f64;
        if points.len() < 2 {
            return None;
        }
        let (sx, sy) = points
            .iter()
            .fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
        let (mx, my) = (sx / n, sy / n);
        let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
        if sxx == 0.0 {
            return None;
        }
        let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let slope = sxy / sxx;
        let c = my - slope * mx;
        let ss_res: f64 = points.iter().map(|p| (p.1 - c - slope * p.0).powi(2)).sum();
        let ss_tot: f64 = points.iter().map(|p| (p.1 - my).powi(2)).sum();
        Some(MohrCoulomb {
            friction_angle_deg: slope.atan().to_degrees(),
            cohesion: c,
            r_squared: if ss_tot > 0.0 {
                1.0 - ss_res / ss_tot
            } else {
                1.0
            },
        })
    }

    pub fn shear_strength(&self, sigma: f64) -> f64 {
        self.cohesion + sigma * self.friction_angle_deg.to_radians().tan()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_angle_and_cohesion_of_synthetic_data() {
        let (phi, c) = (28.0_f64, 15e3);
        let pts: Vec<(f64, f64)> = [50e3, 100e3, 200e3, 400e3]
            .iter()
            .map(|&s| (s, c + s * phi.to_radians().tan()))
            .collect();
        let f = MohrCoulomb::fit(&pts).unwrap();
        assert!((f.friction_angle_deg - phi).abs() < 1e-9);
        assert!((f.cohesion - c).abs() < 1e-6);
        assert!((f.r_squared - 1.0).abs() < 1e-12);
        // With ±2 % scatter the fit stays within a degree and 20 % of c.
        let noisy: Vec<(f64, f64)> = pts
            .iter()
            .enumerate()
            .map(|(k, p)| (p.0, p.1 * if k % 2 == 0 { 1.02 } else { 0.98 }))
            .collect();
        let g = MohrCoulomb::fit(&noisy).unwrap();
        assert!((g.friction_angle_deg - phi).abs() < 1.0, "{g:?}");
        assert!((g.cohesion - c).abs() < 0.2 * c + 5e3, "{g:?}");
    }

    #[test]
    fn needs_two_normal_stresses() {
        assert!(MohrCoulomb::fit(&[(1.0, 1.0)]).is_none());
        assert!(MohrCoulomb::fit(&[(1.0, 1.0), (1.0, 2.0)]).is_none());
    }
}
