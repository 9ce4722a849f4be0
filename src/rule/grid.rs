//! The table's grid: two uniform axes in transformed variables, and the
//! local Lagrange stencils that interpolate on them.
//!
//! - Eccentricity axis: x = ln(1 + c/b) / ln(1 + 1/b) ∈ [0, 1] with
//!   c = √(1−e²) (the incoming normal speed over v, Eq. 13). Quantities that
//!   are even in e are analytic in c near e = 0; near grazing (c → 0) they
//!   depend on c through c/s(v), where s(v) is the grazing angle below which
//!   the centrifugal term dominates the contact. x is linear in c for c ≪ b
//!   and logarithmic above, so every scale of c between b = s(VMIN) and 1 is
//!   resolved equally (a plain θ = asin e grid would need ~1/s(VMIN) nodes).
//! - Speed axis: y = ln v, uniform between ln VMIN and ln VMAX.

/// One uniform axis in a transformed variable u ∈ [lo, hi] with `count` nodes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub count: usize,
}

impl Axis {
    /// Node `k` (k = 0 … count−1), computed as lo + (hi−lo)·k/(count−1).
    pub fn node(&self, k: usize) -> f64 {
        self.at_fraction(k as f64 / (self.count - 1) as f64)
    }

    /// The point at fraction `f` ∈ [0, 1] of the axis.
    pub fn at_fraction(&self, f: f64) -> f64 {
        if f >= 1.0 { self.hi } else { self.lo + (self.hi - self.lo) * f }
    }

    /// Position in units of the node spacing: (u − lo)/(hi − lo)·(count−1).
    #[inline]
    pub fn position(&self, u: f64) -> f64 {
        (u - self.lo) * ((self.count - 1) as f64 / (self.hi - self.lo))
    }
}

/// The eccentricity transform x(c) = ln(1 + c/b)/ln(1 + 1/b), evaluated as
/// (ln(c + b) − ln b)/ln(1 + 1/b) (one logarithm per lookup).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GrazingMap {
    /// The linear–logarithmic crossover b (dimensionless, > 0).
    pub b: f64,
}

impl GrazingMap {
    /// x(c) for c = √(1−e²) ∈ [0, 1].
    #[inline]
    pub fn x_of_c(&self, c: f64) -> f64 {
        ((c + self.b).ln() - self.b.ln()) / (1.0 / self.b).ln_1p()
    }

    /// c(x), the inverse of [`GrazingMap::x_of_c`].
    pub fn c_of_x(&self, x: f64) -> f64 {
        if x >= 1.0 {
            return 1.0;
        }
        (self.b * (x * (1.0 / self.b).ln_1p()).exp_m1()).min(1.0)
    }
}

/// Start index and weights of the `P`-point Lagrange stencil for position
/// `p` (in node spacings) on an axis of `count` nodes (count ≥ P). The
/// stencil is centred on the cell holding `p` and shifted inwards at the
/// ends (one-sided there). Exact at nodes (weights 0/1 when p is integral).
#[inline]
pub fn stencil<const P: usize>(p: f64, count: usize) -> (usize, [f64; P]) {
    let cell = (p.floor() as isize).clamp(0, count as isize - 2);
    let start = (cell - (P as isize / 2 - 1)).clamp(0, (count - P) as isize) as usize;
    let u = p - start as f64;
    (start, lagrange_weights::<P>(u))
}

/// The cubic case of [`stencil`] with the weights written out (the lookup's
/// hot path): nodes start … start+3, u ∈ [0, 3].
#[inline(always)]
pub fn cubic_stencil(p: f64, count: usize) -> (usize, [f64; 4]) {
    let cell = (p as isize).clamp(0, count as isize - 2);
    let start = (cell - 1).clamp(0, count as isize - 4) as usize;
    let a = p - start as f64;
    let (b, c, d) = (a - 1.0, a - 2.0, a - 3.0);
    let ab = a * b;
    let cd = c * d;
    (start, [-(b * cd) * (1.0 / 6.0), a * cd * 0.5, -(ab * d) * 0.5, ab * c * (1.0 / 6.0)])
}

/// Weights of the Lagrange polynomial through nodes 0, 1, …, P−1 at `u`.
#[inline]
pub fn lagrange_weights<const P: usize>(u: f64) -> [f64; P] {
    let mut w = [0.0; P];
    // Denominators ∏_{j≠i}(i−j) = (−1)^{P−1−i} i! (P−1−i)!.
    let mut fact = [1.0; P];
    for i in 1..P {
        fact[i] = fact[i - 1] * i as f64;
    }
    // Prefix and suffix products of (u − j).
    let mut left = [1.0; P];
    for i in 1..P {
        left[i] = left[i - 1] * (u - (i - 1) as f64);
    }
    let mut right = 1.0;
    for i in (0..P).rev() {
        let sign = if (P - 1 - i) % 2 == 0 { 1.0 } else { -1.0 };
        w[i] = sign * left[i] * right / (fact[i] * fact[P - 1 - i]);
        right *= u - i as f64;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_reproduce_cubics_exactly() {
        // Reference: Lagrange interpolation of degree P−1 is exact for
        // polynomials of that degree (uniqueness of the interpolant).
        let f = |t: f64| 2.0 - 3.0 * t + 0.5 * t * t - 0.25 * t * t * t;
        for k in 0..=30 {
            let u = -0.5 + 0.13 * k as f64;
            let w = lagrange_weights::<4>(u);
            let value: f64 = (0..4).map(|i| w[i] * f(i as f64)).sum();
            assert!((value - f(u)).abs() < 1e-12, "u={u}");
        }
    }

    #[test]
    fn cubic_stencil_matches_the_general_weights() {
        // Reference: the general Lagrange formula (lagrange_weights).
        for k in 0..=100 {
            let p = 0.097 * k as f64;
            let (s1, w1) = stencil::<4>(p, 10);
            let (s2, w2) = cubic_stencil(p, 10);
            assert_eq!(s1, s2);
            for i in 0..4 {
                assert!((w1[i] - w2[i]).abs() < 1e-13, "p={p}");
            }
        }
    }

    #[test]
    fn grazing_map_round_trips() {
        // Reference: x(c(x)) = x (inverse functions).
        let map = GrazingMap { b: 1e-3 };
        for k in 0..=20 {
            let x = k as f64 / 20.0;
            assert!((map.x_of_c(map.c_of_x(x)) - x).abs() < 1e-14);
        }
    }
}
