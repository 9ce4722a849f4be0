//! Means and standard errors over a configuration's replicas, and ratios
//! between rules with their errors. Plain numbers in, plain numbers out.

/// A mean over replicas with its standard error s/√n (s the sample
/// standard deviation, n − 1 in its denominator; NaN for n < 2).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Stat {
    pub mean: f64,
    pub se: f64,
    pub n: usize,
}

/// The mean and standard error of the finite `values` (NaN ones are left
/// out and not counted); None if none is finite.
pub fn mean_se(values: &[f64]) -> Option<Stat> {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let n = finite.len();
    if n == 0 {
        return None;
    }
    let mean = finite.iter().sum::<f64>() / n as f64;
    let se = if n > 1 {
        let var = finite.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        (var / n as f64).sqrt()
    } else {
        f64::NAN
    };
    Some(Stat { mean, se, n })
}

/// A ratio of two means with its standard error.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Ratio {
    pub value: f64,
    pub se: f64,
}

/// R = mean(x)/mean(y) over replicas paired by index (x_r and y_r ran from
/// the same seed, so they are correlated), with the delta-method error
/// se(R) = s_d / (√n |mean(y)|), s_d the standard deviation of
/// d_r = x_r − R y_r: this keeps the correlation that independent error
/// propagation would throw away. Pairs with a non-finite member are left
/// out; None if none is left or mean(y) = 0; se NaN for one pair.
pub fn paired_ratio(x: &[f64], y: &[f64]) -> Option<Ratio> {
    let pairs: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .map(|(a, b)| (*a, *b))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect();
    let n = pairs.len();
    if n == 0 {
        return None;
    }
    let mx = pairs.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let my = pairs.iter().map(|p| p.1).sum::<f64>() / n as f64;
    if my == 0.0 {
        return None;
    }
    let value = mx / my;
    let se = if n > 1 {
        let var = pairs
            .iter()
            .map(|(a, b)| (a - value * b).powi(2))
            .sum::<f64>()
            / (n - 1) as f64;
        (var / n as f64).sqrt() / my.abs()
    } else {
        f64::NAN
    };
    Some(Ratio { value, se })
}

/// z = (mean − theory)/se; None when the se is not positive and finite.
pub fn z_score(stat: &Stat, theory: f64) -> Option<f64> {
    (stat.se > 0.0 && stat.se.is_finite() && theory.is_finite())
        .then(|| (stat.mean - theory) / stat.se)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_standard_error_of_a_known_set() {
        // 1..=5: mean 3, sample variance 2.5, se = √(2.5/5) = √0.5.
        let s = mean_se(&[1.0, 2.0, 3.0, 4.0, 5.0, f64::NAN]).unwrap();
        assert_eq!(s.n, 5);
        assert_eq!(s.mean, 3.0);
        assert!((s.se - 0.5f64.sqrt()).abs() < 1e-15);
        assert!(mean_se(&[2.0]).unwrap().se.is_nan());
        assert!(mean_se(&[f64::NAN]).is_none());
    }

    #[test]
    fn a_paired_ratio_of_proportional_sets_has_no_error() {
        // x_r = 1.1 y_r exactly: R = 1.1 and every d_r = 0 — the common
        // noise of paired replicas cancels (independent propagation would
        // give R √((s_x/x)² + (s_y/y)²) > 0).
        let y = [1.0, 2.0, 3.0, 4.0];
        let x: Vec<f64> = y.iter().map(|v| 1.1 * v).collect();
        let r = paired_ratio(&x, &y).unwrap();
        assert!((r.value - 1.1).abs() < 1e-15);
        assert!(r.se < 1e-15);
    }

    #[test]
    fn a_paired_ratio_of_independent_noise_matches_the_delta_method() {
        // y constant 2, x = 3 ± 1 (values 2, 4): R = 1.5, d = x − 1.5·2 =
        // ∓1, s_d = √2, se = √2/√2/2 = 0.5 = se(x)/y.
        let r = paired_ratio(&[2.0, 4.0], &[2.0, 2.0]).unwrap();
        assert_eq!(r.value, 1.5);
        assert!((r.se - 0.5).abs() < 1e-15);
    }
}
