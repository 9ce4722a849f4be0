//! When a free sphere touches a member of a held pair (the conflict
//! policy of docs/geometric-rule.md, exact form).
//!
//! During a hold the pair's centre of mass c moves uniformly and each
//! member's centre, as the engine would release it (`Engine::release`:
//! at elapsed fraction f, at c ± a n(f φ*)), turns on an arc of radius a
//! about c at the constant rate ω = φ*/τ*. A third sphere moving on a
//! straight line is in conflict with the member only if it comes within
//! the touch distance of that moving point before the release. The
//! bounding sphere of a member (`event_loop::member_bound`) is a fast,
//! conservative filter; this kernel decides exactly, so that a sphere that
//! merely lies inside the bounding sphere at the hold's start (e.g. the
//! member's previous partner, receding) is no conflict.

use glam::DVec3;

/// Iterations after which [`member_touch_time`] stops and reports the time
/// reached (conservative: no touch before it).
const MAX_STEPS: usize = 200;

/// Relative tolerance on the touch distance: h = d² − D² ≤ 2·10⁻¹³ D²
/// (d within 10⁻¹³ D of D) counts as touching. (Near a touch the steps
/// are Newton steps for h, so a tight tolerance costs about one step; it
/// makes the touch time independent of rounding in the inputs to ~10⁻¹³ D
/// over the approach speed.)
const TOUCH_TOLERANCE: f64 = 2e-13;

/// The arc one member of a held pair moves on, in the frame of the
/// pair's centre of mass: centre at `side` · `radius` · n(θ + ω τ) at
/// τ seconds from now, n(θ) = cos θ n0 + sin θ t0 (docs/geometric-rule.md: the pair's
/// axis turns from n0 towards t0 by φ* during τ*).
#[derive(Clone, Copy, Debug)]
pub struct MemberArc {
    /// unit normal at the hold's start (from the first member to the second).
    pub n0: DVec3,
    /// unit tangent of the collision plane (⟂ n0).
    pub t0: DVec3,
    /// −1 for the first member (at c − a n), +1 for the second.
    pub side: f64,
    /// distance a of the member's centre from c, m.
    pub radius: f64,
    /// arc angle now, rad.
    pub angle: f64,
    /// turning rate ω = φ*/τ*, rad/s.
    pub rate: f64,
}

impl MemberArc {
    /// The member's centre and velocity relative to c at τ seconds from
    /// now (m, m/s).
    #[inline(always)]
    fn at(&self, tau: f64) -> (DVec3, DVec3) {
        let (s, c) = (self.angle + self.rate * tau).sin_cos();
        let n = self.n0 * c + self.t0 * s;
        let velocity = self.side * self.radius * self.rate * (self.t0 * c - self.n0 * s);
        (self.side * self.radius * n, velocity)
    }
}

/// Time (s from now) at which a sphere whose centre is at `x + g τ`
/// relative to the pair's centre of mass (x, m; g, m/s) first comes
/// within `reach` (m, the sum of the two radii) of the member on `arc`,
/// searched on [`from`, `window`) — `from` (s) a time before which no
/// touch is possible (the bounding-sphere time), `window` (s) the rest of
/// the hold. +∞ if there is no touch before `window`.
///
/// Method: h(τ) = |x + g τ − p(τ)|² − reach², p the member on its arc,
/// has |h''| ≤ M = 2|g|² + 2a(2|ω||g| + ω² (Y + a)) with Y ≥ |x + g τ| on
/// the rest of the window (|x + g τ| is convex in τ, so Y is its larger end
/// value): with d = y − p and p'' = −ω² p, h''/2 = |g − p'|² + ω²(y·p − a²)
/// lies between −a ω² (Y + a) and |g|² + 2a|ω||g| + a ω² Y. From τ with h(τ) ≥ 0, h stays ≥ 0 for a further
/// s = (h' + √(h'² + 2 M h)) / M (the root of the lower bound
/// h + h' s − M s²/2), so the search steps by s until h ≤ the tolerance
/// while approaching (touch), τ reaches the window (no touch), or
/// `MAX_STEPS` (200) steps (τ reached is returned: never later than a touch).
pub fn member_touch_time(
    x: DVec3,
    g: DVec3,
    arc: &MemberArc,
    reach: f64,
    from: f64,
    window: f64,
) -> f64 {
    let reach_sq = reach * reach;
    let a = arc.radius;
    let w = arc.rate.abs();
    let g_sq = g.length_squared();
    let g_len = g_sq.sqrt();
    let far_end = (x + g * window).length();
    let mut tau = from.max(0.0);
    for _ in 0..MAX_STEPS {
        if tau >= window {
            return f64::INFINITY;
        }
        let y = x + g * tau;
        let (p, p_velocity) = arc.at(tau);
        let d = y - p;
        let h = d.length_squared() - reach_sq;
        let dh = 2.0 * d.dot(g - p_velocity);
        if h <= TOUCH_TOLERANCE * reach_sq && dh < 0.0 {
            return tau;
        }
        let y_max = y.length().max(far_end);
        let m = 2.0 * g_sq + 2.0 * a * (2.0 * w * g_len + w * w * (y_max + a));
        let h = h.max(0.0);
        let root = (dh * dh + 2.0 * m * h).sqrt();
        let step = if dh < 0.0 {
            2.0 * h / (root - dh)
        } else if m > 0.0 {
            (dh + root) / m
        } else {
            f64::INFINITY
        };
        if step.is_nan() || step <= 0.0 {
            // h = 0 while not approaching (dh = 0): a grazing touch now.
            return tau;
        }
        tau += step;
    }
    tau
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference: the first time on a fine grid (10⁶ points over the
    /// window) at which the distance falls below `reach`, from the closed
    /// form of the member's position; None if it never does.
    fn brute_force(x: DVec3, g: DVec3, arc: &MemberArc, reach: f64, window: f64) -> Option<f64> {
        let steps = 1_000_000;
        (0..=steps)
            .map(|k| window * k as f64 / steps as f64)
            .find(|&tau| {
                let (p, _) = arc.at(tau);
                (x + g * tau - p).length() < reach
            })
    }

    fn arc(angle: f64, rate: f64, side: f64) -> MemberArc {
        MemberArc {
            n0: DVec3::X,
            t0: DVec3::Y,
            side,
            radius: 0.5,
            angle,
            rate,
        }
    }

    #[test]
    fn touch_times_match_a_fine_time_grid() {
        // Reference: `brute_force` (the distance sampled every 10⁻⁶ of the
        // window): the kernel's time must lie within one grid step (plus
        // the 10⁻¹³ distance tolerance, ≪ 10⁻⁹ of the window here) of
        // the first sampled touch, and +∞ exactly when no sample touches
        // (cases chosen with margins ≫ the grid step).
        let window = 1.0;
        let cases = [
            // head-on approach towards the first member's start position
            (
                DVec3::new(-3.0, 0.0, 0.0),
                DVec3::new(2.0, 0.0, 0.0),
                arc(0.0, 1.0, -1.0),
            ),
            // the arc turns away from a sphere approaching slowly: no touch
            (
                DVec3::new(-0.5, -1.1, 0.0),
                DVec3::new(0.0, 0.05, 0.0),
                arc(0.0, -1.0, -1.0),
            ),
            // the member turns into a sphere at rest next to its arc
            (
                DVec3::new(-0.3, -1.35, 0.0),
                DVec3::ZERO,
                arc(0.0, 1.0, -1.0),
            ),
            // out-of-plane approach, second member, mid-contact angle
            (
                DVec3::new(0.4, 0.2, 2.5),
                DVec3::new(0.0, 0.0, -1.6),
                arc(0.3, 0.8, 1.0),
            ),
            // receding from the start position while the member turns after it
            (
                DVec3::new(-1.5, -0.2, 0.0),
                DVec3::new(-0.1, -0.3, 0.0),
                arc(0.0, 2.5, -1.0),
            ),
        ];
        let mut touches = 0;
        for (k, (x, g, arc)) in cases.iter().enumerate() {
            let got = member_touch_time(*x, *g, arc, 1.0, 0.0, window);
            match brute_force(*x, *g, arc, 1.0, window) {
                None => assert!(got.is_infinite(), "case {k}: {got}, reference none"),
                Some(t) => {
                    touches += 1;
                    assert!(
                        got <= t + 1e-9 && got >= t - 1e-6 - 1e-9,
                        "case {k}: {got}, reference {t}"
                    )
                }
            }
        }
        // the cases cover both outcomes (cases 1 and 4 miss)
        assert_eq!(touches, 3);
    }

    #[test]
    fn a_sphere_that_never_comes_near_is_never_in_conflict() {
        // Reference: a sphere at distance 5 moving away stays > 4 from
        // every point within 0.5 of the centre (triangle inequality).
        let t = member_touch_time(
            DVec3::new(5.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            &arc(0.0, 3.0, 1.0),
            1.0,
            0.0,
            10.0,
        );
        assert!(t.is_infinite());
    }
}
