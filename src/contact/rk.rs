//! Dormand–Prince 5(4) embedded Runge–Kutta pair with its 4th-order dense
//! output (Dormand & Prince, J. Comput. Appl. Math. 6, 19 (1980); dense
//! output coefficients of Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.6).
//! Fixed-size state arrays: no allocation per step.
//!
//! [`Embedded`] abstracts over this pair and DOP853 ([`super::dop853`]) so
//! that the driver and the event location work with either ([`Integrator`]).

/// An autonomous system y' = f(y) of dimension `N`.
pub trait System<const N: usize> {
    /// Write f(y) into `dy`.
    fn rhs(&self, y: &[f64; N], dy: &mut [f64; N]);
}

// Nodes c = (0, 1/5, 3/10, 4/5, 8/9, 1, 1): not needed, the systems here
// are autonomous (time is a state component).
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// One attempted step from `y0` with step `h`: the 5th-order result, the
/// stage derivatives needed for dense output, and the embedded error.
#[derive(Clone, Copy, Debug)]
pub struct Step<const N: usize> {
    pub h: f64,
    pub y0: [f64; N],
    pub y1: [f64; N],
    /// Stage derivatives k1..k7 (k7 = f(y1), reused as the next k1).
    pub k: [[f64; N]; 7],
    /// Local error estimate y1 − ŷ1 of the embedded 4th-order solution.
    pub err: [f64; N],
}

/// Take one Dormand–Prince step of size `h` from `y0`, where `k1 = f(y0)`.
/// Costs six evaluations of the right-hand side.
#[inline]
pub fn step<const N: usize, S: System<N>>(
    sys: &S,
    y0: &[f64; N],
    k1: &[f64; N],
    h: f64,
) -> Step<N> {
    let mut k = [[0.0; N]; 7];
    k[0] = *k1;
    let mut y = [0.0; N];
    for i in 0..N {
        y[i] = y0[i] + h * (A21 * k[0][i]);
    }
    sys.rhs(&y, &mut k[1]);
    for i in 0..N {
        y[i] = y0[i] + h * (A31 * k[0][i] + A32 * k[1][i]);
    }
    sys.rhs(&y, &mut k[2]);
    for i in 0..N {
        y[i] = y0[i] + h * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
    }
    sys.rhs(&y, &mut k[3]);
    for i in 0..N {
        y[i] = y0[i] + h * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
    }
    sys.rhs(&y, &mut k[4]);
    for i in 0..N {
        y[i] = y0[i]
            + h * (A61 * k[0][i] + A62 * k[1][i] + A63 * k[2][i] + A64 * k[3][i] + A65 * k[4][i]);
    }
    sys.rhs(&y, &mut k[5]);
    let mut y1 = [0.0; N];
    for i in 0..N {
        y1[i] =
            y0[i] + h * (B1 * k[0][i] + B3 * k[2][i] + B4 * k[3][i] + B5 * k[4][i] + B6 * k[5][i]);
    }
    sys.rhs(&y1, &mut k[6]);
    let mut err = [0.0; N];
    for i in 0..N {
        err[i] = h
            * (E1 * k[0][i]
                + E3 * k[2][i]
                + E4 * k[3][i]
                + E5 * k[4][i]
                + E6 * k[5][i]
                + E7 * k[6][i]);
    }
    Step {
        h,
        y0: *y0,
        y1,
        k,
        err,
    }
}

impl<const N: usize> Step<N> {
    /// Dense output y(u0 + θ h) for θ in [0, 1] (4th order, continuous).
    pub fn dense(&self, theta: f64) -> [f64; N] {
        let t1 = 1.0 - theta;
        let mut out = [0.0; N];
        let k = &self.k;
        for i in 0..N {
            let ydiff = self.y1[i] - self.y0[i];
            let bspl = self.h * k[0][i] - ydiff;
            let r4 = ydiff - self.h * k[6][i] - bspl;
            let r5 = self.h
                * (D1 * k[0][i]
                    + D3 * k[2][i]
                    + D4 * k[3][i]
                    + D5 * k[4][i]
                    + D6 * k[5][i]
                    + D7 * k[6][i]);
            out[i] = self.y0[i] + theta * (ydiff + t1 * (bspl + theta * (r4 + t1 * r5)));
        }
        out
    }
}

/// Which embedded Runge–Kutta pair integrates the contact.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Integrator {
    /// Dormand–Prince 5(4), 6 evaluations per step, 4th-order dense output.
    DormandPrince54,
    /// DOP853, 12 evaluations per step, 7th-order dense output (3 more
    /// evaluations, only on steps where an event fires). The default:
    /// cheaper at the default tolerance (BENCHMARKS.md, "Contact solver").
    #[default]
    Dop853,
}

/// The dense output of one step: y(u0 + θ h) for θ in [0, 1].
pub trait DenseOutput<const N: usize> {
    fn at(&self, theta: f64) -> [f64; N];
}

/// An embedded pair with error estimate and dense output, as the driver
/// needs it.
pub trait Embedded<const N: usize>: Sized {
    type Dense: DenseOutput<N>;
    /// Right-hand-side evaluations per attempted step (FSAL counted once).
    const EVALUATIONS: u64;
    /// Extra evaluations to build the dense output of a step.
    const DENSE_EVALUATIONS: u64;
    /// One step of size `h` from `y0` with `k1 = f(y0)`.
    fn take<S: System<N>>(sys: &S, y0: &[f64; N], k1: &[f64; N], h: f64) -> Self;
    fn start(&self) -> &[f64; N];
    fn end(&self) -> &[f64; N];
    fn size(&self) -> f64;
    /// f(end), the next step's k1.
    fn last_derivative(&self) -> &[f64; N];
    /// Local error relative to `tolerance × max(scale_i, |y0_i|, |y1_i|)`;
    /// ≤ 1 accepts the step.
    fn error_norm(&self, scale: &[f64; N], tolerance: f64) -> f64;
    /// Step-size ratio norm^{−1/(q+1)}, q the order the estimate controls.
    fn step_factor(norm: f64) -> f64;
    fn dense_output<S: System<N>>(&self, sys: &S) -> Self::Dense;
}

/// max_i |err_i| / max(scale_i, |y0_i|, |y1_i|) (∞ if an error is not
/// finite or a size is 0 where the error is not), by cross-multiplication:
/// one division.
#[inline]
pub fn weighted_max<const N: usize>(
    err: &[f64; N],
    y0: &[f64; N],
    y1: &[f64; N],
    scale: &[f64; N],
) -> f64 {
    let (mut num, mut den) = (0.0_f64, 1.0_f64);
    for i in 0..N {
        let size = scale[i].max(y0[i].abs()).max(y1[i].abs());
        let e = err[i].abs();
        if !e.is_finite() {
            return f64::INFINITY;
        }
        if size > 0.0 {
            if e * den > num * size {
                num = e;
                den = size;
            }
        } else if e != 0.0 {
            return f64::INFINITY;
        }
    }
    num / den
}

/// [`weighted_max`] of two error vectors with the same sizes, in one pass:
/// max_i |a_i| / size_i and max_i |b_i| / size_i with size_i =
/// max(scale_i, |y0_i|, |y1_i|). A size 0 with a zero error is skipped, with
/// a non-zero one gives ∞; a non-finite error gives ∞ (the sum check).
/// Plain comparisons instead of `f64::max`, whose NaN rules cost
/// instructions in this hot loop (NaN is handled by the sum check).
#[inline]
pub fn dual_weighted_max<const N: usize>(
    a: &[f64; N],
    b: &[f64; N],
    y0: &[f64; N],
    y1: &[f64; N],
    scale: &[f64; N],
) -> (f64, f64) {
    let (mut ma, mut mb, mut sum) = (0.0_f64, 0.0_f64, 0.0_f64);
    for i in 0..N {
        let (u, v) = (y0[i].abs(), y1[i].abs());
        let mut size = scale[i];
        if u > size {
            size = u;
        }
        if v > size {
            size = v;
        }
        let (ea, eb) = (a[i].abs(), b[i].abs());
        sum += ea + eb;
        if ea + eb == 0.0 {
            continue;
        }
        let inv = 1.0 / size;
        let (ra, rb) = (ea * inv, eb * inv);
        if ra > ma {
            ma = ra;
        }
        if rb > mb {
            mb = rb;
        }
    }
    if !sum.is_finite() {
        return (f64::INFINITY, f64::INFINITY);
    }
    (ma, mb)
}

/// norm^{−1/5}, the step-size ratio of a 5(4) pair, via exp/ln-free
/// arithmetic: one Newton refinement of a bit-level initial guess
/// (relative error < 1e-3, ample for a step-size factor that is clamped).
#[inline]
pub fn inverse_fifth_root(norm: f64) -> f64 {
    // Initial guess from the exponent: bits(x^p) ≈ (1−p)·bits(1) + p·bits(x).
    let one = 1.0_f64.to_bits() as f64;
    let guess = f64::from_bits((one * 1.2 - 0.2 * norm.to_bits() as f64) as u64);
    // Newton for f(g) = g^{−5} − x: g ← g (6 − x g⁵)/5.
    let mut g = guess;
    for _ in 0..2 {
        let g5 = g * g * g * g * g;
        g *= (6.0 - norm * g5) * 0.2;
    }
    g
}

impl<const N: usize> DenseOutput<N> for Step<N> {
    #[inline]
    fn at(&self, theta: f64) -> [f64; N] {
        self.dense(theta)
    }
}

impl<const N: usize> Embedded<N> for Step<N> {
    type Dense = Step<N>;
    const EVALUATIONS: u64 = 6;
    const DENSE_EVALUATIONS: u64 = 0;
    #[inline]
    fn take<S: System<N>>(sys: &S, y0: &[f64; N], k1: &[f64; N], h: f64) -> Self {
        step(sys, y0, k1, h)
    }
    fn start(&self) -> &[f64; N] {
        &self.y0
    }
    fn end(&self) -> &[f64; N] {
        &self.y1
    }
    fn size(&self) -> f64 {
        self.h
    }
    fn last_derivative(&self) -> &[f64; N] {
        &self.k[6]
    }
    #[inline]
    fn error_norm(&self, scale: &[f64; N], tolerance: f64) -> f64 {
        weighted_max(&self.err, &self.y0, &self.y1, scale) / tolerance
    }
    #[inline]
    fn step_factor(norm: f64) -> f64 {
        inverse_fifth_root(norm)
    }
    fn dense_output<S: System<N>>(&self, _sys: &S) -> Self::Dense {
        *self
    }
}

impl<const N: usize> DenseOutput<N> for super::dop853::Dop853Dense<N> {
    #[inline]
    fn at(&self, theta: f64) -> [f64; N] {
        super::dop853::Dop853Dense::at(self, theta)
    }
}

impl<const N: usize> Embedded<N> for super::dop853::Dop853Step<N> {
    type Dense = super::dop853::Dop853Dense<N>;
    const EVALUATIONS: u64 = 12;
    const DENSE_EVALUATIONS: u64 = 3;
    #[inline]
    fn take<S: System<N>>(sys: &S, y0: &[f64; N], k1: &[f64; N], h: f64) -> Self {
        super::dop853::step(sys, y0, k1, h)
    }
    fn start(&self) -> &[f64; N] {
        &self.y0
    }
    fn end(&self) -> &[f64; N] {
        &self.y1
    }
    fn size(&self) -> f64 {
        self.h
    }
    fn last_derivative(&self) -> &[f64; N] {
        &self.k[12]
    }
    /// HNW §II.10: ‖e5‖² / √(‖e5‖² + 0.01 ‖e3‖²), here with weighted max
    /// norms; O(h⁸) as h → 0.
    #[inline]
    fn error_norm(&self, scale: &[f64; N], tolerance: f64) -> f64 {
        let (e5, e3) = dual_weighted_max(&self.err5, &self.err3, &self.y0, &self.y1, scale);
        if !(e5.is_finite() && e3.is_finite()) {
            return f64::INFINITY;
        }
        let den = (e5 * e5 + 0.01 * e3 * e3).sqrt();
        if den > 0.0 {
            e5 * e5 / (den * tolerance)
        } else {
            e5 / tolerance
        }
    }
    /// norm^{−1/8} by three square roots.
    #[inline]
    fn step_factor(norm: f64) -> f64 {
        1.0 / norm.sqrt().sqrt().sqrt()
    }
    fn dense_output<S: System<N>>(&self, sys: &S) -> Self::Dense {
        super::dop853::Dop853Step::dense_output(self, sys)
    }
}
