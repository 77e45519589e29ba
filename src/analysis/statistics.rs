//! Small statistics: time series (figures p2-f14, p2-f15), straight-line
//! fits with confidence intervals and proportions (the fabric sweep).

/// Mean and (population) standard deviation.
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n;
    (m, var.sqrt())
}

/// Mean and the half-width of its two-sided 95 % Student interval,
/// t(0.975, n − 1) · s / √n with the sample standard deviation s (n − 1
/// in the denominator; `mean_sd` gives the population one). NaN
/// half-width for fewer than two values.
pub fn mean_ci95(v: &[f64]) -> (f64, f64) {
    let (m, s) = mean_sample_sd(v);
    if v.len() < 2 {
        return (m, f64::NAN);
    }
    let n = v.len() as f64;
    (m, t_quantile(0.95, n - 1.0) * s / n.sqrt())
}

/// Mean and sample standard deviation (n − 1 in the denominator; NaN for
/// fewer than two values).
pub fn mean_sample_sd(v: &[f64]) -> (f64, f64) {
    let (m, sd_pop) = mean_sd(v);
    let n = v.len() as f64;
    if v.len() < 2 {
        return (m, f64::NAN);
    }
    (m, sd_pop * (n / (n - 1.0)).sqrt())
}

/// Trailing moving average of `w` values (len − w + 1 values).
pub fn moving_average(v: &[f64], w: usize) -> Vec<f64> {
    if w == 0 || v.len() < w {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(v.len() - w + 1);
    let mut s: f64 = v[..w].iter().sum();
    out.push(s / w as f64);
    for k in w..v.len() {
        s += v[k] - v[k - w];
        out.push(s / w as f64);
    }
    out
}

/// Normalised autocorrelation for lags 0..lags.
pub fn autocorrelation(v: &[f64], lags: usize) -> Vec<f64> {
    let (m, sd) = mean_sd(v);
    let var = sd * sd;
    let n = v.len();
    (0..lags.min(n))
        .map(|l| {
            if var == 0.0 {
                return if l == 0 { 1.0 } else { 0.0 };
            }
            (0..n - l).map(|k| (v[k] - m) * (v[k + l] - m)).sum::<f64>() / ((n - l) as f64 * var)
        })
        .collect()
}

/// Fit ρ(k) = exp(−k/τ) by least squares on ln ρ over the lags before ρ
/// first drops below 0.2; returns (τ, half-life τ ln 2), both in lags.
pub fn exp_fit_half_life(ac: &[f64]) -> (f64, f64) {
    let pts: Vec<(f64, f64)> = ac
        .iter()
        .enumerate()
        .skip(1)
        .take_while(|(_, r)| **r > 0.2)
        .map(|(k, r)| (k as f64, r.ln()))
        .collect();
    if pts.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    // Through the origin (ρ(0) = 1): slope = Σ k ln ρ / Σ k².
    let slope =
        pts.iter().map(|p| p.0 * p.1).sum::<f64>() / pts.iter().map(|p| p.0 * p.0).sum::<f64>();
    let tau = -1.0 / slope;
    (tau, tau * std::f64::consts::LN_2)
}

/// Student-t quantile for a two-sided `level` (0.95) with `dof` degrees
/// of freedom.
pub fn t_quantile(level: f64, dof: f64) -> f64 {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    StudentsT::new(0.0, 1.0, dof)
        .expect("dof > 0")
        .inverse_cdf(0.5 + 0.5 * level)
}

/// Ordinary least-squares line y = intercept + slope · x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineFit {
    pub slope: f64,
    pub intercept: f64,
    /// Standard error of the slope.
    pub slope_se: f64,
    /// Half-width of the 95 % confidence interval of the slope (Student t,
    /// n − 2 degrees of freedom).
    pub slope_ci95: f64,
    /// Standard error of the intercept and the half-width of its 95 %
    /// confidence interval.
    pub intercept_se: f64,
    pub intercept_ci95: f64,
    pub n: usize,
    pub r2: f64,
    /// Two-sided p-value of slope = 0.
    pub p_value: f64,
}

/// Fit a line through `pts`; `None` for fewer than three points or no
/// spread in x.
pub fn line_fit(pts: &[(f64, f64)]) -> Option<LineFit> {
    use statrs::distribution::{ContinuousCDF, StudentsT};
    let n = pts.len();
    if n < 3 {
        return None;
    }
    let nf = n as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / nf;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let rss: f64 = pts
        .iter()
        .map(|p| (p.1 - intercept - slope * p.0).powi(2))
        .sum();
    let dof = nf - 2.0;
    let slope_se = (rss / dof / sxx).sqrt();
    let intercept_se = (rss / dof * (1.0 / nf + mx * mx / sxx)).sqrt();
    let t = StudentsT::new(0.0, 1.0, dof).expect("dof > 0");
    let p_value = if slope_se > 0.0 {
        2.0 * (1.0 - t.cdf((slope / slope_se).abs()))
    } else {
        0.0
    };
    Some(LineFit {
        slope,
        intercept,
        slope_se,
        slope_ci95: t.inverse_cdf(0.975) * slope_se,
        intercept_se,
        intercept_ci95: t.inverse_cdf(0.975) * intercept_se,
        n,
        r2: if syy > 0.0 { 1.0 - rss / syy } else { 1.0 },
        p_value,
    })
}

/// Wilson score interval (95 %) of a proportion k of n: (low, high).
pub fn wilson95(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (z, nf) = (1.959_963_984_540_054, n as f64);
    let p = k as f64 / nf;
    let d = 1.0 + z * z / nf;
    let c = (p + z * z / (2.0 * nf)) / d;
    let h = z * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt() / d;
    // The bounds are exactly 0 at k = 0 and 1 at k = n (not rounding).
    let lo = if k == 0 { 0.0 } else { (c - h).max(0.0) };
    let hi = if k == n { 1.0 } else { (c + h).min(1.0) };
    (lo, hi)
}

/// One-sided Fisher exact test that group A (a of na) has a higher
/// proportion than group B (b of nb): P(X ≥ a) under the hypergeometric
/// law with the margins fixed.
pub fn fisher_greater(a: usize, na: usize, b: usize, nb: usize) -> f64 {
    let ln_choose = |n: usize, k: usize| -> f64 {
        statrs::function::factorial::ln_binomial(n as u64, k as u64)
    };
    let (n, k) = (na + nb, a + b);
    let total = ln_choose(n, k);
    (a..=na.min(k))
        .filter(|&x| k - x <= nb)
        .map(|x| (ln_choose(na, x) + ln_choose(nb, k - x) - total).exp())
        .sum::<f64>()
        .min(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moving_average_and_moments() {
        assert_eq!(
            moving_average(&[1.0, 2.0, 3.0, 4.0], 2),
            vec![1.5, 2.5, 3.5]
        );
        let (m, s) = mean_sd(&[1.0, 3.0]);
        assert_eq!((m, s), (2.0, 1.0));
        // 1, 2, 3, 4: sample sd √(5/3) = 1.2910, t(0.975, 3) = 3.1824, so
        // the 95 % half-width is 3.1824 · 1.2910 / 2 = 2.0543.
        let (m, h) = mean_ci95(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        assert!((h - 2.0543).abs() < 1e-3, "{h}");
        assert!(mean_ci95(&[1.0]).1.is_nan());
    }

    #[test]
    fn half_life_of_an_ar1_series() {
        // x_k = φ x_(k−1) + noise has ρ(k) = φ^k: τ = −1/ln φ.
        let phi: f64 = 0.9;
        let mut s = 1u64;
        let mut x = 0.0;
        let v: Vec<f64> = (0..200_000)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                let u = (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
                x = phi * x + u;
                x
            })
            .collect();
        let (tau, half) = exp_fit_half_life(&autocorrelation(&v, 40));
        let want = -1.0 / phi.ln();
        assert!((tau - want).abs() / want < 0.05, "tau {tau} vs {want}");
        assert!((half - want * std::f64::consts::LN_2).abs() < 0.5);
    }
}

#[cfg(test)]
mod fit_tests {
    use super::*;

    #[test]
    fn an_exact_line_and_a_textbook_fit() {
        let f = line_fit(&[(1.0, 3.0), (2.0, 5.0), (3.0, 7.0), (4.0, 9.0)]).unwrap();
        assert!((f.slope - 2.0).abs() < 1e-12 && (f.intercept - 1.0).abs() < 1e-12);
        assert!(f.slope_se < 1e-12 && (f.r2 - 1.0).abs() < 1e-12);
        // y = 0, 1, 1, 3 at x = 0..3: slope 0.9, residuals (0.1, 0.2, −0.7,
        // 0.4) → RSS 0.7, se = √(0.35 / 5) = 0.2646; t(0.975, 2) = 4.3027.
        let f = line_fit(&[(0.0, 0.0), (1.0, 1.0), (2.0, 1.0), (3.0, 3.0)]).unwrap();
        assert!((f.slope - 0.9).abs() < 1e-12);
        assert!((f.slope_se - (0.35f64 / 5.0).sqrt()).abs() < 1e-12);
        assert!((f.slope_ci95 - 4.302_652_73 * f.slope_se).abs() < 1e-6);
        assert!((t_quantile(0.95, 10.0) - 2.228_138_85).abs() < 1e-6);
        assert!(line_fit(&[(1.0, 1.0), (1.0, 2.0), (1.0, 3.0)]).is_none());
    }

    #[test]
    fn proportions() {
        // Wilson 95 % of 5/10: 0.2366 … 0.7634.
        let (lo, hi) = wilson95(5, 10);
        assert!((lo - 0.2366).abs() < 1e-4 && (hi - 0.7634).abs() < 1e-4);
        // Fisher, 3/3 vs 0/3: P = 1/20.
        assert!((fisher_greater(3, 3, 0, 3) - 0.05).abs() < 1e-12);
        assert!((fisher_greater(0, 3, 3, 3) - 1.0).abs() < 1e-12);
    }
}
