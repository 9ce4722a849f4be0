//! Where ε_n^HS changes sign in the eccentricity: the seed's negative
//! hard-sphere restitution (Sec. IV, Fig. 6), found with the solver.

use super::{Friction, NormalLaw, Pair, SolverOptions, solve};
use crate::Result;

/// The eccentricity e* in `[lo, hi]` where ε_n^HS(e) = 0 at impact speed
/// `speed` (m/s), for a bracket with ε_n^HS(lo) > 0 ≥ ε_n^HS(hi): the
/// Illinois variant of regula falsi on the solver's ε_n^HS (Eq. 18 at the
/// F_n = 0 end of Eq. 8), to |b − a| < 1e-14 or 200 steps. A step that
/// would leave the bracket bisects instead.
pub fn eps_hs_zero_crossing(
    pair: &Pair,
    law: &NormalLaw,
    friction: Option<&Friction>,
    options: &SolverOptions,
    speed: f64,
    (lo, hi): (f64, f64),
) -> Result<f64> {
    let f = |e: f64| -> Result<f64> { Ok(solve(pair, law, friction, speed, e, options)?.eps_n_hs) };
    let (mut a, mut fa, mut b, mut fb) = (lo, f(lo)?, hi, f(hi)?);
    // which end moved last: the other end's value is halved when the same
    // end moves twice running (Illinois), so that both ends converge.
    let mut side = 0;
    for _ in 0..200 {
        if (b - a).abs() < 1e-14 {
            break;
        }
        let mut c = (a * fb - b * fa) / (fb - fa);
        if !(c > a && c < b) {
            c = 0.5 * (a + b);
        }
        let fc = f(c)?;
        if fc == 0.0 {
            return Ok(c);
        }
        if (fc > 0.0) == (fa > 0.0) {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        } else {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        }
    }
    Ok(0.5 * (a + b))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against plain bisection (an independent root finder on the same
    /// solver) for the seed's Fig. 4 dashpot (k = 1.5e5 N/m, γ = 1000 kg/s,
    /// R = 0.1 m, ρ = 1140 kg/m³) at 10 m/s, whose ε_n^HS is negative
    /// near grazing (Fig. 6).
    #[test]
    fn the_illinois_root_agrees_with_bisection() {
        let pair = Pair::equal(0.1, 1140.0).unwrap();
        let law = NormalLaw::linear_dashpot(1.5e5, 1000.0).unwrap();
        let options = SolverOptions::default();
        let eps = |e: f64| {
            solve(&pair, &law, None, 10.0, e, &options)
                .unwrap()
                .eps_n_hs
        };
        let (lo, hi) = (0.5, 0.999);
        assert!(eps(lo) > 0.0 && eps(hi) < 0.0);
        let root = eps_hs_zero_crossing(&pair, &law, None, &options, 10.0, (lo, hi)).unwrap();
        let (mut a, mut b) = (lo, hi);
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if eps(m) > 0.0 { a = m } else { b = m }
        }
        assert!(
            (root - 0.5 * (a + b)).abs() < 1e-12,
            "{root} against {}",
            0.5 * (a + b)
        );
    }
}
