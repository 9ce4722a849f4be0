//! The driver: adaptive embedded Runge–Kutta integration (DOP853 by default,
//! Dormand–Prince 5(4) on request) from first contact to the end of contact,
//! with friction-mode switches as located events.

use super::dop853::Dop853Step;
use super::dynamics::{
    Dynamics, Formulation, Kernel, Mode, N, PHI, PHI_DOT, SMOOTH, SPIN1, SPIN2, TIME,
    TangentialKernel, XI, XI_DOT, ZETA,
};
use super::events::{self, END, END_DAMPED, REPARAMETRIZE, SWITCH};
use super::law::{Friction, FrictionCap, NormalLaw, SolverOptions, hertz_constant};
use super::outcome::{EndState, Outcome, free_flight};
use super::pair::{Pair, positive};
use super::rk::{Embedded, Integrator, Step, System};
use crate::theory::collision::hertz_time_constant;
use crate::{Error, Result};
use std::f64::consts::PI;

/// The local error of each step is held below `tolerance × LOCAL_SAFETY`
/// (relative to the component scales), so that the accumulated error of the
/// outcomes stays below `tolerance` (checked against independent references
/// in tests/contact_reference.rs and tests/contact_closed_forms.rs; with 1.0
/// the strongly over-damped dashpot misses 1e-9 at tolerance 1e-10).
const LOCAL_SAFETY: f64 = 0.25;

/// Hertz law: the Sundman variables are used while ξ < HYBRID_SWITCH ×
/// (overlap scale), near first contact and near a release at ξ → 0, where
/// √ξ is not smooth in t; in between, ξ is smooth in t and the time
/// formulation takes fewer steps.
const HYBRID_SWITCH: f64 = 0.05;

/// The same switch for DOP853 on the way in (ξ̇ > 0): its higher order
/// feels the √ξ singularity of the time formulation at larger overlaps. The
/// change is made at the end of the step that crosses it, so the actual
/// overlap is usually larger. Larger switches take more work
/// (BENCHMARKS.md, "Tried and not kept").
const HYBRID_SWITCH_DOP853: f64 = 0.1;

/// DOP853 on the way out (ξ̇ < 0): back to the Sundman variables below this
/// fraction of the overlap scale. Higher than on the way in: near release
/// the time steps approach the √ξ singularity, where the largest error of
/// the outcomes comes from with a lower switch (BENCHMARKS.md, "Tried and
/// not kept").
const HYBRID_SWITCH_OUT_DOP853: f64 = 0.6;

/// On the change from the time to the Sundman formulation the step
/// converted by du = dt/σ is multiplied by this: the converted step was
/// rejected once in most collisions (error norm 9–35 at e = 0 and 0.5);
/// with 0.6 it is accepted at e = 0, 0.5, 0.99.
const RESUME_SUNDMAN_STEP: f64 = 0.6;

/// With friction, no step is longer than this fraction of the contact time
/// scale: an event function that dips below zero and back within one step
/// is not seen at the step ends, and DOP853's long steps missed a brief
/// spring → cap → spring episode of the paper's cap (tests/contact_reference.rs,
/// "dashpot paper μ=0.3 e=0.6": 15 steps, one switch pair missed; 1/16 was
/// the largest power-of-two fraction that caught it, 1/32 leaves a factor 2
/// of margin and still takes 3× fewer steps than Dormand–Prince there).
/// A heuristic guard, not a guarantee, for either integrator.
const MAX_STEP_FRICTION: f64 = 1.0 / 32.0;

/// The first step as a fraction of the contact time scale (time
/// formulation, linear dashpot).
const FIRST_STEP: f64 = 0.02;

/// The first step as a fraction of the Sundman time scale `u_scale` at the
/// default tolerance (Hertz law; scaled as tol^{1/8}): the fewest
/// evaluations over e in [0, 0.999] (BENCHMARKS.md, "Tried and not kept").
const FIRST_STEP_SUNDMAN: f64 = 0.08;

/// Solve one collision of the pair `pair` under the normal law `law` and the
/// optional friction law, at impact speed `speed` v (m/s, > 0) and
/// eccentricity `eccentricity` e = d/l in [0, 1).
///
/// Integrates Eq. 6 (smooth) or Eq. 28 (friction) from first contact
/// (r = l, ṙ = −v√(1−e²), φ̇ = e v/l; Eq. 13, 29) to the end of contact
/// (Eq. 8), then the free flight back to r = l. Allocation-free. Uses the
/// default integrator ([`Integrator::default`], DOP853).
pub fn solve(
    pair: &Pair,
    law: &NormalLaw,
    friction: Option<&Friction>,
    speed: f64,
    eccentricity: f64,
    options: &SolverOptions,
) -> Result<Outcome> {
    solve_with(
        pair,
        law,
        friction,
        speed,
        eccentricity,
        options,
        Integrator::default(),
    )
}

/// [`solve`] with an explicit choice of the embedded Runge–Kutta pair.
pub fn solve_with(
    pair: &Pair,
    law: &NormalLaw,
    friction: Option<&Friction>,
    speed: f64,
    eccentricity: f64,
    options: &SolverOptions,
    integrator: Integrator,
) -> Result<Outcome> {
    law.validate()?;
    options.validate()?;
    if let Some(f) = friction {
        Friction::new(f.stiffness, f.coefficient, f.cap)?;
    }
    positive("speed", speed, "m/s")?;
    if !(eccentricity.is_finite() && (0.0..1.0).contains(&eccentricity)) {
        return Err(Error::input(format!(
            "eccentricity = {eccentricity} is out of range (allowed: 0 <= eccentricity < 1)"
        )));
    }
    let v = speed;
    let e = eccentricity;
    let w = v * (1.0 - e * e).sqrt();
    let l = pair.l;
    let m = pair.m_eff;
    let phi_dot0 = e * v / l;

    let (kernel, formulation, central_time) = match *law {
        NormalLaw::LinearDashpot { stiffness, damping } => (
            Kernel::Dashpot {
                k: stiffness,
                gamma: damping,
            },
            Formulation::Time,
            // Elastic τ (Eq. 22), or the damping time 2 m_eff/γ if shorter
            // (over-damped contacts end within a few of those).
            (PI * (m / stiffness).sqrt()).min(2.0 * m / damping),
        ),
        NormalLaw::Viscoelastic {
            young,
            poisson,
            dissipation,
        } => {
            let rho = hertz_constant(young, poisson, pair.r_eff);
            (
                Kernel::Hertz {
                    rho,
                    a: 1.5 * dissipation,
                },
                Formulation::Sundman,
                hertz_time_constant() * (m / rho).powf(0.4) * w.powf(-0.2),
            )
        }
    };
    // Contact time estimate: the central one, or the chord time of a grazing
    // straight line through the overlap region if that is shorter.
    let time_scale = central_time.min(2.0 * l * w / (v * v));
    let xi_scale = w * time_scale / 3.0;

    let tangential = friction.map(|f| TangentialKernel {
        kt: f.stiffness,
        mu: f.coefficient,
        cap: f.cap,
    });
    let mode = initial_mode(tangential.as_ref(), kernel, w, e * v);
    let mut dy = Dynamics {
        m_eff: m,
        inv_m_eff: 1.0 / m,
        l,
        radius1: pair.radius1,
        radius2: pair.radius2,
        inertia1: pair.inertia1,
        inertia2: pair.inertia2,
        kernel,
        formulation,
        l_per_mass: v * e * l,
        tangential,
        mode,
        xi_switch_out: match kernel {
            Kernel::Hertz { .. } => match integrator {
                Integrator::DormandPrince54 => HYBRID_SWITCH * xi_scale,
                Integrator::Dop853 => HYBRID_SWITCH_OUT_DOP853 * xi_scale,
            },
            Kernel::Dashpot { .. } => 0.0,
        },
        xi_switch: match kernel {
            Kernel::Hertz { .. } => match integrator {
                Integrator::DormandPrince54 => HYBRID_SWITCH * xi_scale,
                Integrator::Dop853 => HYBRID_SWITCH_DOP853 * xi_scale,
            },
            Kernel::Dashpot { .. } => 0.0,
        },
    };

    let mut y = [0.0; N];
    y[XI_DOT] = w;
    y[PHI_DOT] = phi_dot0;
    // Component scales for the error norm (relative accuracy asked of each).
    let mut scale = [0.0; N];
    let (u_scale, first_scale) = match formulation {
        Formulation::Time => (time_scale, xi_scale),
        Formulation::Sundman => (2.0 * (time_scale / w).sqrt(), xi_scale.sqrt()),
    };
    scale[XI] = first_scale;
    scale[XI_DOT] = w;
    scale[TIME] = time_scale;
    scale[PHI] = phi_dot0 * time_scale;
    scale[PHI_DOT] = v / l;
    scale[SPIN1] = v / pair.radius1;
    scale[SPIN2] = v / pair.radius2;
    scale[ZETA] = v * time_scale;
    let run = Run {
        xi_scale,
        tolerance: options.tolerance * LOCAL_SAFETY,
        max_steps: options.max_steps,
        u_scale,
        time_scale,
        l,
        v,
        max_step_fraction: if dy.tangential.is_some() {
            MAX_STEP_FRICTION
        } else {
            f64::INFINITY
        },
        first_step: match formulation {
            Formulation::Time => FIRST_STEP * u_scale,
            // The local error of a step of order 8 grows as h⁸: the first
            // step follows the tolerance as tol^{1/8}, capped at 2× the value
            // at the default tolerance.
            Formulation::Sundman => {
                let ratio = options.tolerance * LOCAL_SAFETY / 2.5e-11;
                FIRST_STEP_SUNDMAN * u_scale * ratio.sqrt().sqrt().sqrt().min(2.0)
            }
        },
    };
    let (end, work) = if dy.tangential.is_some() {
        match integrator {
            Integrator::DormandPrince54 => integrate::<N, Step<N>>(&mut dy, y, scale, &run)?,
            Integrator::Dop853 => integrate::<N, Dop853Step<N>>(&mut dy, y, scale, &run)?,
        }
    } else {
        // Smooth spheres: only ξ, ξ̇, t, φ are integrated.
        let mut small = [0.0; SMOOTH];
        let mut small_scale = [0.0; SMOOTH];
        small.copy_from_slice(&y[..SMOOTH]);
        small_scale.copy_from_slice(&scale[..SMOOTH]);
        let (end, work) = match integrator {
            Integrator::DormandPrince54 => {
                integrate::<SMOOTH, Step<SMOOTH>>(&mut dy, small, small_scale, &run)?
            }
            Integrator::Dop853 => {
                integrate::<SMOOTH, Dop853Step<SMOOTH>>(&mut dy, small, small_scale, &run)?
            }
        };
        y[..SMOOTH].copy_from_slice(&end);
        (y, work)
    };
    Ok(outcome(&dy, &end, v, e, pair, work))
}

/// Fixed data of one integration.
struct Run {
    xi_scale: f64,
    tolerance: f64,
    max_steps: u64,
    u_scale: f64,
    time_scale: f64,
    l: f64,
    v: f64,
    /// Largest step as a fraction of the contact time scale (in the current
    /// independent variable).
    max_step_fraction: f64,
    /// The first step (in the first independent variable).
    first_step: f64,
}

/// The adaptive loop from first contact to the end of contact; returns the
/// end state and the work counters [steps, rejected, rhs evaluations, switches].
fn integrate<const M: usize, P: Embedded<M>>(
    dy: &mut Dynamics,
    mut y: [f64; M],
    mut scale: [f64; M],
    run: &Run,
) -> Result<([f64; M], [u64; 4])>
where
    Dynamics: System<M>,
{
    let mut k1 = [0.0; M];
    dy.rhs(&y, &mut k1);
    let mut rhs_evaluations: u64 = 1;
    let mut steps: u64 = 0;
    let mut rejected: u64 = 0;
    let mut switches: u64 = 0;
    // After a rejection the next accepted step may not grow (HNW I, §II.4).
    let mut just_rejected = false;
    let mut g0 = events::values(dy, &y);
    let mut h = run.first_step;
    let mut h_min = 1e-13 * run.u_scale;
    let l = run.l;

    loop {
        if steps + rejected >= run.max_steps {
            return Err(Error::input(format!(
                "the collision did not end within --max-steps {} integration steps \
                 (t = {:.6e} s, {:.3e} estimated contact times, overlap {:.3e} m): \
                 the force law does not release the spheres for these parameters",
                run.max_steps,
                y[TIME],
                y[TIME] / run.time_scale,
                dy.overlap(&y)
            )));
        }
        let h_max = run.max_step_fraction
            * match dy.formulation {
                Formulation::Time => run.time_scale,
                Formulation::Sundman => run.u_scale,
            };
        h = h.min(h_max);
        let step = P::take(dy, &y, &k1, h);
        rhs_evaluations += P::EVALUATIONS;
        let norm = step.error_norm(&scale, run.tolerance);
        if !norm.is_finite() || norm > 1.0 {
            rejected += 1;
            just_rejected = true;
            let factor = if norm.is_finite() {
                (0.9 * P::step_factor(norm)).clamp(0.1, 0.9)
            } else {
                0.1
            };
            h *= factor;
            if h < h_min {
                return Err(Error::internal(format!(
                    "contact solver: step size underflow at t = {:.6e} s (overlap {:.3e} m)",
                    y[TIME],
                    dy.overlap(&y)
                )));
            }
            continue;
        }
        steps += 1;
        let y1 = *step.end();
        if dy.overlap(&y1) >= 0.999 * l {
            return Err(Error::input(format!(
                "the overlap reached {:.4e} m, the whole separation l = {l:.4e} m: the force law \
                 is far too soft for speed {} m/s (no physical collision)",
                dy.overlap(&y1),
                run.v
            )));
        }
        let g1 = events::values(dy, &y1);
        // The change of variables σ = √ξ ↔ ξ is exact at any overlap, so it
        // is not located: it is made at the end of the step on which
        // REPARAMETRIZE fires (below). Only the physical events are located.
        let mut located = g1;
        located[REPARAMETRIZE] = f64::INFINITY;
        if let Some(hit) = events::locate(dy, &step, &k1, &g0, &located) {
            rhs_evaluations += hit.rhs_evaluations;
            y = hit.state;
            if hit.which == END || hit.which == END_DAMPED {
                if y[XI_DOT] < 0.0 {
                    return Ok((y, [steps, rejected, rhs_evaluations, switches]));
                }
                return Err(Error::internal(format!(
                    "contact solver: F_n = 0 while approaching at t = {:.6e} s",
                    y[TIME]
                )));
            }
            debug_assert_eq!(hit.which, SWITCH);
            switches += 1;
            if switches > 10_000 {
                return Err(Error::internal(
                    "contact solver: more than 10000 stick/slip switches (chattering)",
                ));
            }
            switch_mode(dy, &mut y);
        } else {
            y = y1;
            k1 = *step.last_derivative();
            g0 = g1;
            let growth = if just_rejected { 1.0 } else { 5.0 };
            just_rejected = false;
            h *= (0.9 * P::step_factor(norm.max(1e-10))).clamp(0.2, growth);
            if g0[REPARAMETRIZE] > 0.0 {
                continue;
            }
        }
        // A restart: after a friction switch, or at a step end where the
        // overlap has crossed `xi_switch` (REPARAMETRIZE ≤ 0, also when a
        // switch state lies past it).
        let g = events::values(dy, &y);
        if g[REPARAMETRIZE] <= 0.0 {
            change_formulation(dy, &mut y, &mut scale, &mut h, &mut h_min, run)?;
        }
        dy.rhs(&y, &mut k1);
        rhs_evaluations += 1;
        g0 = events::values(dy, &y);
        if ended(&g0, &y) {
            return Ok((y, [steps, rejected, rhs_evaluations, switches]));
        }
    }
}

/// Change between the Sundman and the time formulation at state `y`:
/// σ = √ξ ↔ ξ, dt = σ du for the step size `h` and its floor `h_min`, and
/// the error scale of the first component.
fn change_formulation<const M: usize>(
    dy: &mut Dynamics,
    y: &mut [f64; M],
    scale: &mut [f64; M],
    h: &mut f64,
    h_min: &mut f64,
    run: &Run,
) -> Result<()> {
    let sigma = match dy.formulation {
        Formulation::Sundman => {
            let sigma = y[XI];
            y[XI] = sigma * sigma;
            dy.formulation = Formulation::Time;
            scale[XI] = run.xi_scale;
            *h *= sigma;
            *h_min = 1e-13 * run.time_scale;
            sigma
        }
        Formulation::Time => {
            let sigma = y[XI].max(0.0).sqrt();
            y[XI] = sigma;
            dy.formulation = Formulation::Sundman;
            scale[XI] = run.xi_scale.sqrt();
            *h *= RESUME_SUNDMAN_STEP / sigma;
            *h_min = 1e-13 * run.u_scale;
            sigma
        }
    };
    if !(sigma > 0.0 && h.is_finite()) {
        return Err(Error::internal("contact solver: bad change of formulation"));
    }
    Ok(())
}

/// True if the end-of-contact condition (Eq. 8) already holds at an event
/// state where the integration restarts, so that it cannot be missed as a
/// sign change that happened exactly there.
fn ended<const M: usize>(g: &[f64; events::EVENTS], y: &[f64; M]) -> bool {
    y[XI_DOT] < 0.0 && (g[END] <= 0.0 || g[END_DAMPED] <= 0.0)
}

/// The friction branch at first contact (ζ = 0). Coulomb cap: sticking if
/// the cap μF_n is already positive or grows faster than the spring load,
/// else sliding; paper cap: the spring branch (its cap starts at
/// μ m_eff l φ̇0² > 0).
fn initial_mode(t: Option<&TangentialKernel>, kernel: Kernel, w: f64, vt0: f64) -> Mode {
    let Some(t) = t else { return Mode::Smooth };
    if t.cap == FrictionCap::Paper {
        return Mode::Spring;
    }
    if vt0 == 0.0 {
        return Mode::Stick;
    }
    if t.mu == 0.0 {
        // No friction force at all: stay on the (zero) sliding branch.
        return Mode::Slip(vt0.signum());
    }
    let sticks = match kernel {
        // F_n(0) = γ w > 0, or F_n ≈ k w t against k_t |ζ| ≈ k_t v_t t.
        Kernel::Dashpot { k, gamma } => gamma > 0.0 || t.mu * k * w >= t.kt * vt0,
        // F_n ≈ ρ a w^{3/2} t^{1/2} outgrows k_t v_t t; elastic F_n ∝ t^{3/2} does not.
        Kernel::Hertz { a, .. } => a > 0.0,
    };
    if sticks {
        Mode::Stick
    } else {
        Mode::Slip(vt0.signum())
    }
}

/// Switch the friction branch at a located switch event.
fn switch_mode<const M: usize>(dy: &mut Dynamics, y: &mut [f64; M]) {
    let Some(t) = dy.tangential else { return };
    dy.mode = match dy.mode {
        Mode::Stick => Mode::Slip(if y[ZETA] >= 0.0 { 1.0 } else { -1.0 }),
        Mode::Slip(s) => {
            y[ZETA] = s * t.mu * dy.normal_force(y) / t.kt;
            Mode::Stick
        }
        Mode::Spring => Mode::Cap(if y[ZETA] >= 0.0 { 1.0 } else { -1.0 }),
        Mode::Cap(_) => Mode::Spring,
        Mode::Smooth => Mode::Smooth,
    };
}

fn outcome(dy: &Dynamics, y: &[f64; N], v: f64, e: f64, pair: &Pair, work: [u64; 4]) -> Outcome {
    let loc = dy.local(y);
    let w = v * (1.0 - e * e).sqrt();
    let end = EndState {
        time: y[TIME],
        r: loc.r,
        r_dot: -loc.xi_dot,
        phi: y[PHI],
        phi_dot: loc.phi_dot,
    };
    let (flight, turn) = free_flight(&end, pair.l);
    let (sin, cos) = end.phi.sin_cos();
    let radial = end.r_dot;
    let tangential = end.r * end.phi_dot;
    let g_normal = radial * cos - tangential * sin;
    let g_tangential = radial * sin + tangential * cos;
    let spring = match dy.tangential {
        Some(t) => loc.tangential_force * loc.tangential_force / (2.0 * t.kt),
        None => 0.0,
    };
    Outcome {
        contact_time: end.time,
        rotation: end.phi,
        eps_n: end.r_dot / w,
        eps_n_hs: g_normal / w,
        separation: end.r / pair.l,
        energy_ratio: (radial * radial + tangential * tangential) / (v * v),
        release_rotation: end.phi + turn,
        release_time: end.time + flight,
        out_normal: g_normal / v,
        out_tangential: g_tangential / v,
        spin1: y[SPIN1],
        spin2: y[SPIN2],
        spring_energy_fraction: spring / (0.5 * dy.m_eff * v * v),
        steps: work[0],
        rejected_steps: work[1],
        rhs_evaluations: work[2],
        friction_switches: work[3],
    }
}

#[cfg(test)]
mod tests {
    use crate::contact::rk::inverse_fifth_root as step_factor;

    #[test]
    fn step_factor_is_the_minus_one_fifth_power() {
        // Reference: f64::powf.
        for i in 0..=200 {
            let x = 10f64.powf(-10.0 + 0.07 * i as f64);
            let exact = x.powf(-0.2);
            assert!((step_factor(x) / exact - 1.0).abs() < 1e-2, "x={x}");
        }
    }
}
