//! Small statistics for time series (figures p2-f14, p2-f15).

/// Mean and (population) standard deviation.
pub fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n;
    (m, var.sqrt())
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
