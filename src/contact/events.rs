//! Event functions and their location on a step: a sign change of g from
//! positive to ≤ 0 is bracketed on the step, refined on the dense output by the
//! Illinois method, then polished by Newton on the step fraction: exact
//! re-steps from the step start, the last (tiny) correction by a midpoint
//! step from the exact state.

use super::dynamics::{Dynamics, Formulation, Kernel, Mode, XI, XI_DOT, ZETA, at};
use super::law::FrictionCap;
use super::rk::{self, DenseOutput, Embedded};

/// Number of event functions.
pub const EVENTS: usize = 4;
/// End of contact, Eq. 8: F_n (dashpot) or σ (Hertz) crossing zero downward.
pub const END: usize = 0;
/// End of contact, Hertz with damping: F_n/(ρ_el σ) = σ² + a ξ̇ reaching zero.
pub const END_DAMPED: usize = 1;
/// Stick/slip (Coulomb) or spring/cap (paper) switch of Eq. 31.
pub const SWITCH: usize = 2;
/// Hertz law: the overlap crosses `xi_switch`, time to change formulation
/// (Sundman near ξ = 0, time in between). Not located: the change of
/// variables is exact at any overlap, so the solver makes it at the end of
/// the step on which this value becomes ≤ 0 (`locate` is passed +∞ for it).
pub const REPARAMETRIZE: usize = 3;

/// The event functions at `y` in the current mode; disabled ones are +∞.
/// Each fires when it crosses from > 0 to ≤ 0.
pub fn values<const N: usize>(dy: &Dynamics, y: &[f64; N]) -> [f64; EVENTS] {
    let mut g = [f64::INFINITY; EVENTS];
    match (dy.kernel, dy.formulation) {
        (Kernel::Hertz { a, .. }, Formulation::Sundman) => {
            g[END] = y[XI];
            if a > 0.0 {
                // σ² + a ξ̇ = 0 written as σ = √(−a ξ̇): unlike σ² + a ξ̇ it
                // does not turn back up when a long step carries σ below 0,
                // so its sign change cannot hide inside one step.
                g[END_DAMPED] = y[XI] - (-a * y[XI_DOT]).max(0.0).sqrt();
            }
            if dy.xi_switch > 0.0 && y[XI_DOT] > 0.0 {
                g[REPARAMETRIZE] = dy.xi_switch - y[XI] * y[XI];
            }
        }
        (Kernel::Hertz { a, .. }, Formulation::Time) => {
            // F_n = ρ √ξ (ξ + a ξ̇): the factors, not their product, which is
            // clamped to 0 for ξ < 0 and would have a flat "root".
            g[END] = y[XI];
            if a > 0.0 {
                g[END_DAMPED] = y[XI] + a * y[XI_DOT];
            }
            if y[XI_DOT] < 0.0 {
                g[REPARAMETRIZE] = y[XI] - dy.xi_switch_out;
            }
        }
        _ => g[END] = dy.normal_force(y),
    }
    if let Some(t) = dy.tangential {
        let loc = dy.local(y);
        let paper_load = dy.m_eff * loc.r * loc.phi_dot * loc.phi_dot + loc.normal_force;
        g[SWITCH] = match (dy.mode, t.cap) {
            (Mode::Stick, _) => t.mu * loc.normal_force - t.kt * at(y, ZETA).abs(),
            (Mode::Slip(s), _) => {
                s * t.kt * loc.tangential_velocity - t.mu * dy.normal_force_rate(y, &loc)
            }
            (Mode::Spring, FrictionCap::Paper) => t.mu * paper_load - t.kt * at(y, ZETA).abs(),
            (Mode::Cap(s), FrictionCap::Paper) => t.kt * s * at(y, ZETA) - t.mu * paper_load,
            _ => f64::INFINITY,
        };
    }
    g
}

/// Result of locating an event inside an accepted step.
pub struct Located<const N: usize> {
    /// Which event fired.
    pub which: usize,
    /// The state at the event (from an exact re-step).
    pub state: [f64; N],
    /// Right-hand-side evaluations spent on the location.
    pub rhs_evaluations: u64,
}

/// Find the earliest event that changes sign on `step` (from `g0` at its
/// start to `g1` at its end), or `None`. `k1` is f(step start). The dense
/// output is built only if some event changes sign.
pub fn locate<const N: usize, P: Embedded<N>>(
    dy: &Dynamics,
    step: &P,
    k1: &[f64; N],
    g0: &[f64; EVENTS],
    g1: &[f64; EVENTS],
) -> Option<Located<N>>
where
    Dynamics: rk::System<N>,
{
    if !(0..EVENTS).any(|i| g0[i] > 0.0 && g1[i] <= 0.0) {
        return None;
    }
    let dense = step.dense_output(dy);
    let mut evaluations = P::DENSE_EVALUATIONS;
    let mut best: Option<(usize, f64)> = None;
    for i in 0..EVENTS {
        if g0[i] > 0.0 && g1[i] <= 0.0 {
            let theta = illinois(|th| values(dy, &dense.at(th))[i], g0[i], g1[i]);
            // Ties (e.g. a friction cap ∝ F_n vanishing with F_n) go to the
            // end of contact, whose indices come first.
            if best.is_none_or(|(_, b)| theta < b - 1e-12) {
                best = Some((i, theta));
            }
        }
    }
    let (which, mut theta) = best?;
    // Polish with exact steps: Newton on θ, slope from the dense output.
    // Once a Newton correction δ is below 1e-6 (the dense-output root is
    // already that close), the next iterate is exact to rounding: its error
    // is (slope error ~1e-9) × δ + (g″/2g′) × δ² ≲ 1e-12 in θ. The state
    // there is not re-stepped from the step start but reached from the exact
    // state by one explicit midpoint step of size δh, whose first stage
    // f(state) the exact step has already computed: one evaluation instead
    // of a whole step, with a local error O((δh)³), ≲ 1e-18 relative.
    let exact = P::take(dy, step.start(), k1, theta * step.size());
    evaluations += P::EVALUATIONS;
    let mut state = *exact.end();
    let mut slope_at_state = *exact.last_derivative();
    for _ in 0..4 {
        let g = values(dy, &state)[which];
        let d = 1e-7;
        let (lo, hi) = ((theta - d).max(0.0), (theta + d).min(1.0));
        let slope =
            (values(dy, &dense.at(hi))[which] - values(dy, &dense.at(lo))[which]) / (hi - lo);
        if !(slope.is_finite() && slope != 0.0) {
            break;
        }
        let next = (theta - g / slope).clamp(0.0, 1.0);
        let change = next - theta;
        if change.abs() < 4.0 * f64::EPSILON {
            break;
        }
        if change.abs() < 1e-6 {
            state = midpoint(dy, &state, &slope_at_state, change * step.size());
            evaluations += 1;
            break;
        }
        theta = next;
        let exact = P::take(dy, step.start(), k1, theta * step.size());
        evaluations += P::EVALUATIONS;
        state = *exact.end();
        slope_at_state = *exact.last_derivative();
    }
    Some(Located {
        which,
        state,
        rhs_evaluations: evaluations,
    })
}

/// One explicit midpoint step of size `h` from `y` with `f0` = f(y).
fn midpoint<const N: usize>(dy: &Dynamics, y: &[f64; N], f0: &[f64; N], h: f64) -> [f64; N]
where
    Dynamics: rk::System<N>,
{
    let mut half = [0.0; N];
    for i in 0..N {
        half[i] = y[i] + 0.5 * h * f0[i];
    }
    let mut f_half = [0.0; N];
    rk::System::rhs(dy, &half, &mut f_half);
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = y[i] + h * f_half[i];
    }
    out
}

/// The Illinois iteration stops when the bracket is this narrow (in θ).
/// The root is then polished by exact re-steps (Newton, `locate`), which
/// need it only to 1e-6; 1e-12 rather than a few ulps saved 4% of the
/// instructions of a Hertz collision with identical outcomes over e in
/// [0, 0.999] (BENCHMARKS.md). Two events with the same root then end at
/// most this far apart, so the tie rule of `locate` (1e-12) still sends
/// them to the lower index.
const ILLINOIS_WIDTH: f64 = 1e-12;

/// First root of `f` on [0, 1] with f(0) = `f0` > 0 ≥ `f1` = f(1): Illinois
/// (modified regula falsi) safeguarded by bisection whenever the secant
/// point leaves the bracket or the bracket shrinks too slowly, to a width of
/// [`ILLINOIS_WIDTH`].
/// The bracket keeps f(a) > 0 ≥ f(b), so a flat zero region (f ≡ 0 past the
/// root) converges to its left end.
fn illinois(f: impl Fn(f64) -> f64, f0: f64, f1: f64) -> f64 {
    let (mut a, mut fa, mut b, mut fb) = (0.0_f64, f0, 1.0_f64, f1);
    let mut side = 0;
    let mut width = b - a;
    for _ in 0..200 {
        if b - a <= ILLINOIS_WIDTH {
            break;
        }
        let mut c = (a * fb - b * fa) / (fb - fa);
        let lo = a + 0.01 * (b - a);
        let hi = b - 0.01 * (b - a);
        if !(c.is_finite() && c > lo && c < hi) {
            c = 0.5 * (a + b);
        }
        let fc = f(c);
        if fc > 0.0 {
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
        // Bisect if two iterations did not halve the bracket.
        if b - a > 0.5 * width {
            let m = 0.5 * (a + b);
            let fm = f(m);
            if fm > 0.0 {
                a = m;
                fa = fm;
            } else {
                b = m;
                fb = fm;
            }
        }
        width = b - a;
    }
    b
}
