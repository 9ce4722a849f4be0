//! The per-run cooling estimator of a study (docs/studies.md): a
//! least-squares quadratic fit of ln T over a window that starts after the
//! start-up, read off at the start of the run.
//!
//! - γ0 = −d ln T/dt at t = 0 (1/s): the primary measure, comparable
//!   across methods (the engine, DSMC and DEM count collisions differently).
//! - ζ0 = −d ln T/dC at C = 0: the same fit in C over the same samples.
//! - the measured collision frequency over the window against Enskog's
//!   at the sampled temperatures.
//!
//! The window starts at t_skip (a few contact times): under the geometric
//! rule a pair's energy is booked at its release, a contact time after it
//! starts, so the first contact time shows almost no cooling.
//! Plain numbers in, plain numbers out.

/// A least-squares fit y ≈ a0 + a1 x + a2 x² with the standard error of
/// each coefficient (from the residuals, n − 3 degrees of freedom).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuadraticFit {
    /// coefficients a0, a1, a2 (units of y, y/x, y/x²).
    pub coefficients: [f64; 3],
    /// standard errors of a0, a1, a2 (NaN with fewer than 4 points).
    pub standard_errors: [f64; 3],
    /// number of points fitted.
    pub points: usize,
}

/// Fit y = a0 + a1 x + a2 x² to the points (x, y) by least squares, with
/// the intercept free. None for fewer than 3 points or x values that do
/// not fix a parabola (fewer than 3 distinct).
///
/// Numerics: x is shifted by its mean and scaled by its half-range before
/// the normal equations are formed (then |u| ≤ 1 and the 3 × 3 system is
/// well conditioned), and the coefficients are transformed back exactly.
pub fn fit_quadratic(x: &[f64], y: &[f64]) -> Option<QuadraticFit> {
    let n = x.len().min(y.len());
    if n < 3 {
        return None;
    }
    let (lo, hi) = x[..n]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let centre = 0.5 * (lo + hi);
    let scale = 0.5 * (hi - lo);
    if !(scale > 0.0 && scale.is_finite()) {
        return None;
    }
    // Normal equations in u = (x − centre)/scale: M b = r, M_jk = Σ u^(j+k).
    let mut powers = [0.0f64; 5];
    let mut rhs = [0.0f64; 3];
    for k in 0..n {
        let u = (x[k] - centre) / scale;
        let mut p = 1.0;
        for (m, power) in powers.iter_mut().enumerate() {
            *power += p;
            if m < 3 {
                rhs[m] += p * y[k];
            }
            p *= u;
        }
    }
    let matrix = [
        [powers[0], powers[1], powers[2]],
        [powers[1], powers[2], powers[3]],
        [powers[2], powers[3], powers[4]],
    ];
    let inverse = invert3(matrix)?;
    let b: [f64; 3] = std::array::from_fn(|j| (0..3).map(|k| inverse[j][k] * rhs[k]).sum());
    let residual_sq: f64 = (0..n)
        .map(|k| {
            let u = (x[k] - centre) / scale;
            let r = y[k] - (b[0] + b[1] * u + b[2] * u * u);
            r * r
        })
        .sum();
    let variance = if n > 3 {
        residual_sq / (n - 3) as f64
    } else {
        f64::NAN
    };
    // Back to x: y = b0 + b1 (x − c)/s + b2 (x − c)²/s², a linear map
    // a = T b with T = [[1, −c/s, c²/s²], [0, 1/s, −2c/s²], [0, 0, 1/s²]].
    let (c, s) = (centre, scale);
    let t = [
        [1.0, -c / s, c * c / (s * s)],
        [0.0, 1.0 / s, -2.0 * c / (s * s)],
        [0.0, 0.0, 1.0 / (s * s)],
    ];
    let coefficients: [f64; 3] = std::array::from_fn(|j| (0..3).map(|k| t[j][k] * b[k]).sum());
    // cov(a) = T cov(b) Tᵀ, cov(b) = variance × M⁻¹.
    let standard_errors: [f64; 3] = std::array::from_fn(|j| {
        let mut v = 0.0;
        for k in 0..3 {
            for l in 0..3 {
                v += t[j][k] * inverse[k][l] * t[j][l];
            }
        }
        (variance * v).sqrt()
    });
    Some(QuadraticFit {
        coefficients,
        standard_errors,
        points: n,
    })
}

/// The inverse of a symmetric positive definite 3 × 3 matrix (adjugate over
/// determinant); None if it is singular to working precision.
fn invert3(m: [[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let cof =
        |r0: usize, r1: usize, c0: usize, c1: usize| m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0];
    let adj = [
        [cof(1, 2, 1, 2), -cof(0, 2, 1, 2), cof(0, 1, 1, 2)],
        [-cof(1, 2, 0, 2), cof(0, 2, 0, 2), -cof(0, 1, 0, 2)],
        [cof(1, 2, 0, 1), -cof(0, 2, 0, 1), cof(0, 1, 0, 1)],
    ];
    let det = m[0][0] * adj[0][0] + m[0][1] * adj[1][0] + m[0][2] * adj[2][0];
    let norm = m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
    if det.is_nan() || det.abs() <= 1e-12 * norm.powi(3) {
        return None;
    }
    Some(std::array::from_fn(|i| {
        std::array::from_fn(|j| adj[i][j] / det)
    }))
}

/// One sample of a run, as the estimator needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// s since the start of the run.
    pub time: f64,
    /// collisions per particle C = 2 × collisions / N.
    pub collisions_per_particle: f64,
    /// granular temperature, J.
    pub temperature: f64,
}

/// What one run's samples give (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunEstimate {
    /// γ0 = −d ln T/dt at t = 0, 1/s.
    pub cooling_rate: f64,
    /// the fit's own standard error of γ0, 1/s (from the residuals).
    pub cooling_rate_fit_se: f64,
    /// ζ0 = −d ln T/dC at C = 0.
    pub zeta0: f64,
    /// the fit's own standard error of ζ0.
    pub zeta0_fit_se: f64,
    /// ΔC over the window divided by Enskog's ∫ ν(T(t)) dt over it.
    pub frequency_ratio: f64,
    /// samples in the window.
    pub samples: usize,
    /// first and last sample time of the window, s.
    pub window: [f64; 2],
}

/// Why a run's samples give no estimate.
#[derive(Clone, Debug, PartialEq)]
pub enum EstimateError {
    /// fewer than 3 usable samples (t ≥ t_skip, T > 0) in the window.
    TooFewSamples { found: usize },
    /// the samples do not fix a parabola (e.g. equal times).
    Degenerate,
}

impl std::fmt::Display for EstimateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EstimateError::TooFewSamples { found } => {
                write!(f, "{found} samples in the fit window (at least 3 needed)")
            }
            EstimateError::Degenerate => {
                write!(f, "the fit window's samples do not fix a parabola")
            }
        }
    }
}

/// Estimate γ0, ζ0 and the collision-frequency ratio from `samples` (in
/// time order), fitting those at t ≥ `t_skip` (s). `enskog_frequency` is
/// Enskog's collision frequency per particle at the initial temperature
/// `t0` (1/s at J): ν(T) = ν(T0) √(T/T0) is integrated over the window by
/// the trapezoid rule for the frequency ratio.
pub fn estimate(
    samples: &[Sample],
    t_skip: f64,
    enskog_frequency: f64,
    t0: f64,
) -> Result<RunEstimate, EstimateError> {
    let window: Vec<Sample> = samples
        .iter()
        .copied()
        .filter(|s| s.time >= t_skip && s.temperature > 0.0 && s.temperature.is_finite())
        .collect();
    if window.len() < 3 {
        return Err(EstimateError::TooFewSamples {
            found: window.len(),
        });
    }
    let ln_t: Vec<f64> = window.iter().map(|s| s.temperature.ln()).collect();
    let times: Vec<f64> = window.iter().map(|s| s.time).collect();
    let cs: Vec<f64> = window.iter().map(|s| s.collisions_per_particle).collect();
    let in_time = fit_quadratic(&times, &ln_t).ok_or(EstimateError::Degenerate)?;
    let in_c = fit_quadratic(&cs, &ln_t).ok_or(EstimateError::Degenerate)?;
    let (first, last) = (window[0], window[window.len() - 1]);
    let expected: f64 = window
        .windows(2)
        .map(|w| {
            let root = |s: &Sample| (s.temperature / t0).sqrt();
            0.5 * (root(&w[0]) + root(&w[1])) * (w[1].time - w[0].time)
        })
        .sum::<f64>()
        * enskog_frequency;
    Ok(RunEstimate {
        cooling_rate: -in_time.coefficients[1],
        cooling_rate_fit_se: in_time.standard_errors[1],
        zeta0: -in_c.coefficients[1],
        zeta0_fit_se: in_c.standard_errors[1],
        frequency_ratio: (last.collisions_per_particle - first.collisions_per_particle) / expected,
        samples: window.len(),
        window: [first.time, last.time],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_exact_parabola_is_recovered_to_round_off() {
        // Reference: the parabola itself, sampled without noise away from
        // x = 0 (the fit is read off outside its window, as a study does).
        let x: Vec<f64> = (0..50).map(|k| 0.3 + 0.01 * k as f64).collect();
        let y: Vec<f64> = x.iter().map(|x| 1.5 - 2.0 * x + 0.7 * x * x).collect();
        let fit = fit_quadratic(&x, &y).unwrap();
        for (got, want) in fit.coefficients.iter().zip([1.5, -2.0, 0.7]) {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        assert!(fit.standard_errors[1] < 1e-10);
    }

    #[test]
    fn too_few_or_equal_abscissae_give_no_fit() {
        assert!(fit_quadratic(&[1.0, 2.0], &[1.0, 2.0]).is_none());
        assert!(fit_quadratic(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]).is_none());
        assert!(fit_quadratic(&[1.0, 1.0, 2.0, 2.0], &[1.0, 2.0, 3.0, 4.0]).is_none());
    }

    /// Samples of ln T = −a t − b t² (+ noise of standard deviation
    /// `noise` from a fixed seed) at `n` equally spaced times on [0, 1] s,
    /// with C = 2t.
    fn synthetic(a: f64, b: f64, noise: f64, n: usize, seed: u64) -> Vec<Sample> {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let normal = Normal::new(0.0, noise.max(1e-300)).unwrap();
        (0..n)
            .map(|k| {
                let t = k as f64 / (n - 1) as f64;
                let e = if noise > 0.0 {
                    normal.sample(&mut rng)
                } else {
                    0.0
                };
                Sample {
                    time: t,
                    collisions_per_particle: 2.0 * t,
                    temperature: (-a * t - b * t * t + e).exp(),
                }
            })
            .collect()
    }

    #[test]
    fn the_fit_recovers_the_initial_rate_within_its_stated_error() {
        // Reference: the synthetic law itself, a = 0.8 1/s, b = −0.1 1/s²
        // (ln T concave up, as for a cooling gas whose rate falls with T),
        // noise 1e-3 in ln T, 200 samples, window t ≥ 0.05 s. The fit's
        // standard error is honest if z = (γ̂ − a)/se has E[z²] = 1: over
        // 400 seeds the mean of z² has a standard deviation ≈ √(2/400) =
        // 0.071 (t with 187 degrees of freedom: E[z²] = 1.011), so
        // [0.78, 1.24] is ±3.2σ. In C (C = 2t) the same samples give
        // ζ0 = a/2 with se/2.
        let (a, b) = (0.8, -0.1);
        let mut z2 = 0.0;
        let trials = 400;
        for seed in 0..trials {
            let samples = synthetic(a, b, 1e-3, 200, seed);
            let e = estimate(&samples, 0.05, 1.0, 1.0).unwrap();
            let z = (e.cooling_rate - a) / e.cooling_rate_fit_se;
            z2 += z * z;
            assert!(z.abs() < 5.0, "seed {seed}: z = {z}");
            assert!((e.zeta0 - e.cooling_rate / 2.0).abs() < 1e-12);
            assert!((e.zeta0_fit_se - e.cooling_rate_fit_se / 2.0).abs() < 1e-12);
        }
        let mean = z2 / trials as f64;
        assert!((0.78..1.24).contains(&mean), "mean z² = {mean}");
    }

    #[test]
    fn the_skip_moves_the_window_and_removes_the_start_up() {
        // A start-up that does not cool (ln T flat for t < 0.2 s, as the
        // geometric rule books no energy during the first contacts), then
        // ln T = −a (t − 0.2) exactly: with t_skip = 0.2 s the window holds
        // exactly the samples at t ≥ 0.2 and the fit, read at t = 0, is the
        // straight line's slope a; from t = 0 the flat part biases it.
        let a = 0.5;
        let samples: Vec<Sample> = (0..101)
            .map(|k| {
                let t = k as f64 / 100.0;
                Sample {
                    time: t,
                    collisions_per_particle: t,
                    temperature: (-a * (t - 0.2).max(0.0)).exp(),
                }
            })
            .collect();
        let skipped = estimate(&samples, 0.2, 1.0, 1.0).unwrap();
        assert_eq!(skipped.samples, 81);
        assert!((skipped.window[0] - 0.2).abs() < 1e-15);
        assert_eq!(skipped.window[1], 1.0);
        assert!(
            (skipped.cooling_rate - a).abs() < 1e-10,
            "{}",
            skipped.cooling_rate
        );
        let whole = estimate(&samples, 0.0, 1.0, 1.0).unwrap();
        assert_eq!(whole.samples, 101);
        assert!(
            (whole.cooling_rate - a).abs() > 0.05,
            "{}",
            whole.cooling_rate
        );
        assert_eq!(
            estimate(&samples[..3], 0.5, 1.0, 1.0),
            Err(EstimateError::TooFewSamples { found: 0 })
        );
    }

    #[test]
    fn the_frequency_ratio_of_a_gas_colliding_at_enskog_rate_is_one() {
        // Haff's law T = T0/(1 + t)² with ν(T) = ν0 √(T/T0) gives C(t) =
        // ν0 ln(1 + t) exactly; the trapezoid rule over 1001 samples on
        // [0.1, 2] s is exact to O(h²) ≈ 1e-7 here.
        let (nu0, t0) = (3.0, 60.0);
        let samples: Vec<Sample> = (0..1001)
            .map(|k| {
                let t = 0.1 + 1.9 * k as f64 / 1000.0;
                Sample {
                    time: t,
                    collisions_per_particle: nu0 * (1.0 + t).ln(),
                    temperature: t0 / (1.0 + t).powi(2),
                }
            })
            .collect();
        let e = estimate(&samples, 0.0, nu0, t0).unwrap();
        assert!(
            (e.frequency_ratio - 1.0).abs() < 1e-6,
            "{}",
            e.frequency_ratio
        );
        // ln T = ln T0 − 2 ln(1 + t): γ(0) = 2 1/s, which a quadratic over
        // [0.1, 2] only approximates (the law is not a parabola): it is
        // tested for its exact cases above.
    }
}
