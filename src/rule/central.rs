//! ε(v_n): the coefficient of restitution of a *central* collision as a
//! function of the normal impact speed, for the `central` rule and for
//! `restitution = "central"`.
//!
//! - Linear dashpot (Eq. 21): speed-independent, the closed form of Schwager
//!   & Pöschel, Granular Matter 9, 465 (2007), with the F_n = 0 end
//!   ([`crate::theory::collision::dashpot_central`]).
//! - Viscoelastic Hertz (Eq. 24–25): no closed form. Tabulated from the
//!   contact solver at e = 0 on a logarithmic speed grid from
//!   [`CENTRAL_SPEED_MIN`] up to a top speed, interpolated by a cubic in
//!   ln v. Below the grid the series of Schwager & Pöschel, PRE 78, 051304
//!   (2008) through v*⁴ is used (v → 0: ε → 1); at 1e-10 m/s, v* = 0.1 β^{1/2}
//!   and its error is a few v*⁵. Above the top the solver is called directly.

use crate::contact::{NormalLaw, Pair, SolverOptions, hertz_constant, solve};
use crate::theory::collision::{dashpot_central, viscoelastic_restitution_series};
use crate::{Error, Result};

/// Lowest node of the viscoelastic tabulation, m/s.
pub const CENTRAL_SPEED_MIN: f64 = 1e-10;
/// Grid nodes per decade of speed.
pub const NODES_PER_DECADE: usize = 64;

/// ε of a central collision as a function of the normal impact speed.
#[derive(Clone, Debug, PartialEq)]
pub enum CentralRestitution {
    /// Speed-independent (linear dashpot, or any elastic law: ε = 1).
    Constant(f64),
    /// Viscoelastic law: ε on a log-v grid.
    Tabulated(Box<CentralTable>),
}

/// The viscoelastic tabulation and what it needs beyond its range.
#[derive(Clone, Debug, PartialEq)]
pub struct CentralTable {
    ln_speed_min: f64,
    /// 1 / (ln-speed step).
    inv_step: f64,
    /// ε at v_k = CENTRAL_SPEED_MIN · exp(k · step).
    values: Vec<f64>,
    /// top of the grid, m/s.
    speed_max: f64,
    pair: Pair,
    law: NormalLaw,
    options: SolverOptions,
}

impl CentralRestitution {
    /// ε(v_n) for `pair` under `law`, tabulated (viscoelastic) up to at least
    /// `speed_max` (m/s). Each node is one solver run at e = 0.
    pub fn new(
        pair: &Pair,
        law: &NormalLaw,
        speed_max: f64,
        options: &SolverOptions,
    ) -> Result<CentralRestitution> {
        if law.is_elastic() {
            return Ok(CentralRestitution::Constant(1.0));
        }
        match *law {
            NormalLaw::LinearDashpot { stiffness, damping } => Ok(CentralRestitution::Constant(
                dashpot_central(pair.m_eff, stiffness, damping).restitution,
            )),
            NormalLaw::Viscoelastic { .. } => {
                if !(speed_max.is_finite() && speed_max > CENTRAL_SPEED_MIN) {
                    return Err(Error::input(format!(
                        "central restitution: top speed {} m/s out of range (allowed: > {CENTRAL_SPEED_MIN} m/s)",
                        crate::format::distinct(speed_max, CENTRAL_SPEED_MIN).0
                    )));
                }
                let step = std::f64::consts::LN_10 / NODES_PER_DECADE as f64;
                let ln_min = CENTRAL_SPEED_MIN.ln();
                // One node beyond the top so that the cubic stencil fits.
                let nodes = ((speed_max.ln() - ln_min) / step).ceil() as usize + 3;
                let mut values = Vec::with_capacity(nodes);
                for k in 0..nodes {
                    let v = (ln_min + k as f64 * step).exp();
                    values.push(central_solve(pair, law, v, options)?);
                }
                Ok(CentralRestitution::Tabulated(Box::new(CentralTable {
                    ln_speed_min: ln_min,
                    inv_step: 1.0 / step,
                    speed_max: (ln_min + (nodes - 2) as f64 * step).exp(),
                    values,
                    pair: *pair,
                    law: *law,
                    options: *options,
                })))
            }
        }
    }

    /// ε at normal impact speed `normal_speed` (m/s, ≥ 0).
    pub fn at(&self, normal_speed: f64) -> Result<f64> {
        match self {
            CentralRestitution::Constant(eps) => Ok(*eps),
            CentralRestitution::Tabulated(t) => t.at(normal_speed),
        }
    }
}

impl CentralTable {
    fn at(&self, v: f64) -> Result<f64> {
        if v <= CENTRAL_SPEED_MIN {
            return Ok(self.series(v));
        }
        if v > self.speed_max {
            return central_solve(&self.pair, &self.law, v, &self.options);
        }
        let u = (v.ln() - self.ln_speed_min) * self.inv_step;
        // Cubic Lagrange on nodes k−1 … k+2 (k−1 ≥ 0 except in the first cell,
        // where the stencil shifts right).
        let k = (u.floor() as usize).clamp(1, self.values.len() - 3);
        let x = u - k as f64;
        let f = &self.values[k - 1..k + 3];
        let w = [
            -x * (x - 1.0) * (x - 2.0) / 6.0,
            (x + 1.0) * (x - 1.0) * (x - 2.0) / 2.0,
            -(x + 1.0) * x * (x - 2.0) / 2.0,
            (x + 1.0) * x * (x - 1.0) / 6.0,
        ];
        Ok(w[0] * f[0] + w[1] * f[1] + w[2] * f[2] + w[3] * f[3])
    }

    /// The v → 0 series through v*⁴ (Schwager & Pöschel 2008).
    fn series(&self, v: f64) -> f64 {
        let NormalLaw::Viscoelastic {
            young,
            poisson,
            dissipation,
        } = self.law
        else {
            unreachable!("tabulated only for the viscoelastic law");
        };
        let rho = hertz_constant(young, poisson, self.pair.r_eff);
        viscoelastic_restitution_series(self.pair.m_eff, rho, dissipation, v).0
    }
}

/// ε_n of one central collision from the contact solver.
fn central_solve(pair: &Pair, law: &NormalLaw, v: f64, options: &SolverOptions) -> Result<f64> {
    solve(pair, law, None, v, 0.0, options)
        .map(|o| o.eps_n)
        .map_err(|e| Error::internal(format!("central collision at {v} m/s: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rubber() -> (Pair, NormalLaw) {
        // Soft silicon rubber of the seed's Table I (Y = 10 MPa, ν = 0.5), A = 1e-4 s.
        (
            Pair::equal(0.01, 1000.0).unwrap(),
            NormalLaw::viscoelastic(1e7, 0.5, 1e-4).unwrap(),
        )
    }

    #[test]
    fn dashpot_is_the_closed_form() {
        // Reference: Schwager & Pöschel (2007) closed form, evaluated by hand
        // here: k = 1e5 N/m, γ = 1 kg/s, m_eff = m/2.
        let pair = Pair::equal(0.01, 1000.0).unwrap();
        let law = NormalLaw::linear_dashpot(1e5, 1.0).unwrap();
        let curve = CentralRestitution::new(&pair, &law, 10.0, &SolverOptions::default()).unwrap();
        let m = pair.m_eff;
        let beta = 1.0 / (2.0 * m);
        let omega = (1e5 / m - beta * beta).sqrt();
        let tau = (2.0 * beta * omega).atan2(beta * beta - omega * omega) / omega;
        let expected = (-beta * tau).exp();
        for v in [1e-3, 1.0, 100.0] {
            assert!((curve.at(v).unwrap() - expected).abs() < 1e-14);
        }
    }

    #[test]
    fn viscoelastic_matches_solver_off_grid_and_series_at_low_speed() {
        let (pair, law) = rubber();
        let options = SolverOptions::default();
        let curve = CentralRestitution::new(&pair, &law, 20.0, &options).unwrap();
        // Off-grid points against fresh solver runs (reference: the solver,
        // accurate to 1e-10). Cubic interpolation with h = ln10/64 in ln v:
        // error ~ h⁴ |d⁴ε/d(ln v)⁴| / 24 ≲ 1e-8 (ε varies as v^{1/5}).
        for v in [3.3e-9, 1.7e-5, 0.0123, 0.77, 5.5, 19.9] {
            let exact = solve(&pair, &law, None, v, 0.0, &options).unwrap().eps_n;
            let got = curve.at(v).unwrap();
            assert!((got - exact).abs() < 1e-8, "v = {v}: {got} vs {exact}");
        }
        // Below the grid: the series (reference: Schwager & Pöschel 2008);
        // v → 0 gives ε → 1.
        let rho = hertz_constant(1e7, 0.5, pair.r_eff);
        let (series, vstar) = viscoelastic_restitution_series(pair.m_eff, rho, 1e-4, 1e-12);
        assert!((curve.at(1e-12).unwrap() - series).abs() < 1e-15);
        assert!((1.0 - curve.at(1e-300).unwrap()) < 1e-25);
        // At the first node the series and the solver agree to a few v*⁵.
        let (s, vs) = viscoelastic_restitution_series(pair.m_eff, rho, 1e-4, CENTRAL_SPEED_MIN);
        let exact = solve(&pair, &law, None, CENTRAL_SPEED_MIN, 0.0, &options)
            .unwrap()
            .eps_n;
        assert!((s - exact).abs() < 5.0 * vs.powi(5), "{s} {exact} {vstar}");
        // Above the top: the solver itself.
        let v = 60.0;
        let exact = solve(&pair, &law, None, v, 0.0, &options).unwrap().eps_n;
        assert_eq!(curve.at(v).unwrap(), exact);
    }
}
