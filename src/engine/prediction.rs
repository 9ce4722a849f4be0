//! Event prediction kernels: pure functions of plain numbers.
//!
//! Times are durations from the moment the inputs describe, in seconds;
//! "never" is `f64::INFINITY`. Nothing here knows about the engine.

use glam::DVec3;

/// Time until two spheres reach centre distance `sigma` (`sigma_sq` = σ²).
///
/// `r` is the relative position (partner − particle, the image to use) and
/// `g` the relative velocity (partner − particle). The earlier root of
/// |r + g t|² = σ² is computed in the cancellation-free form
/// t = c / (−b + √(b² − a c)) with a = g·g, b = r·g, c = r·r − σ².
///
/// Overlap tolerance: a receding pair (b ≥ 0) never collides, even when it
/// overlaps; an overlapping (c ≤ 0) approaching pair collides now (0).
#[inline(always)]
pub fn pair_collision_time(r: DVec3, g: DVec3, sigma_sq: f64) -> f64 {
    let b = r.dot(g);
    if b >= 0.0 {
        return f64::INFINITY;
    }
    let c = r.length_squared() - sigma_sq;
    if c <= 0.0 {
        return 0.0;
    }
    let a = g.length_squared();
    let discriminant = b * b - a * c;
    if discriminant < 0.0 {
        return f64::INFINITY;
    }
    c / (discriminant.sqrt() - b)
}

/// Time until a coordinate `x` moving at speed `v` leaves the interval
/// `[lower, upper)`; never negative (a point already outside, moving out,
/// leaves now), infinite for `v = 0`.
///
/// The bound is selected rather than branched to: the sign of a velocity
/// component is a coin flip the branch predictor loses half the time.
#[inline(always)]
pub fn interval_exit_time(x: f64, v: f64, lower: f64, upper: f64) -> f64 {
    let bound = select(v > 0.0, upper, lower);
    let time = ((bound - x) / v).max(0.0);
    // (not `v != 0.0`: a NaN speed, like zero, never leaves)
    if v.abs() > 0.0 { time } else { f64::INFINITY }
}

/// The earlier of two times (s): one `minsd`, where `f64::min` adds the
/// handling of NaN (about four more instructions). Equal to `a.min(b)`
/// unless `a` is NaN (then NaN) or both are zeros of opposite signs.
#[inline(always)]
pub fn earlier(a: f64, b: f64) -> f64 {
    if b < a { b } else { a }
}

/// The earliest pair event found so far for one particle: its time (s
/// from the moment scanned; +∞ = none) and its partner (`NO_PARTNER` =
/// `u32::MAX` = none). Scans [`Candidate::offer`] each partner's time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// s from the scan's moment.
    pub time: f64,
    /// the partner's particle id, or `u32::MAX`.
    pub partner: u32,
}

impl Candidate {
    /// No event yet: +∞, no partner.
    pub const NONE: Candidate = Candidate {
        time: f64::INFINITY,
        partner: u32::MAX,
    };

    /// Keep `partner` at `time` (s) if strictly earlier than the present
    /// one (ties keep the first offered).
    #[inline(always)]
    pub fn offer(&mut self, time: f64, partner: u32) {
        if time < self.time {
            self.time = time;
            self.partner = partner;
        }
    }
}

/// `if condition { a } else { b }` through bit masks, without a branch.
#[inline(always)]
fn select(condition: bool, a: f64, b: f64) -> f64 {
    let mask = (condition as u64).wrapping_neg();
    f64::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn head_on_pair_meets_at_closed_form_time() {
        // Two unit-diameter spheres 3 apart closing at speed 2: contact when
        // the gap 3 − 1 = 2 is closed, t = 2 / 2 = 1 (elementary kinematics).
        let t = pair_collision_time(DVec3::new(3.0, 0.0, 0.0), DVec3::new(-2.0, 0.0, 0.0), 1.0);
        assert!((t - 1.0).abs() < 1e-15);
    }

    #[test]
    fn oblique_pair_uses_the_earlier_root() {
        // r = (2, 0.6, 0), g = (−1, 0, 0): contact when (2 − t)² + 0.36 = 1,
        // t = 2 − 0.8 = 1.2 (closed form).
        let t = pair_collision_time(DVec3::new(2.0, 0.6, 0.0), DVec3::new(-1.0, 0.0, 0.0), 1.0);
        assert!((t - 1.2).abs() < 1e-14);
    }

    #[test]
    fn overlap_rules() {
        let overlapping = DVec3::new(0.9, 0.0, 0.0);
        assert_eq!(
            pair_collision_time(overlapping, DVec3::new(-1.0, 0.0, 0.0), 1.0),
            0.0
        );
        assert_eq!(
            pair_collision_time(overlapping, DVec3::new(1.0, 0.0, 0.0), 1.0),
            f64::INFINITY
        );
    }

    #[test]
    fn near_contact_root_is_accurate() {
        // Head-on pair 1e-7 from contact closing at 3 m/s: t = gap/speed
        // (closed form). The relative error is bounded by the rounding of
        // c = r·r − σ² (~1e-16/2e-7 = 5e-10), whatever the root formula.
        let gap = 1e-7;
        let t = pair_collision_time(
            DVec3::new(1.0 + gap, 0.0, 0.0),
            DVec3::new(-3.0, 0.0, 0.0),
            1.0,
        );
        let exact = ((1.0 + gap) - 1.0) / 3.0;
        assert!((t / exact - 1.0).abs() < 1e-9, "{t} vs {exact}");
    }

    #[test]
    fn exit_times() {
        assert_eq!(interval_exit_time(0.25, 0.5, 0.0, 1.0), 1.5);
        assert_eq!(interval_exit_time(0.25, -0.5, 0.0, 1.0), 0.5);
        assert_eq!(interval_exit_time(0.25, 0.0, 0.0, 1.0), f64::INFINITY);
        assert_eq!(interval_exit_time(1.1, 1.0, 0.0, 1.0), 0.0);
    }

    #[test]
    fn earlier_is_the_minimum_of_ordered_times() {
        // the definition of a minimum, including +∞ ("never")
        for (a, b) in [
            (1.0, 2.0),
            (2.0, 1.0),
            (3.0, 3.0),
            (f64::INFINITY, 0.5),
            (0.5, f64::INFINITY),
        ] {
            assert_eq!(earlier(a, b), if a < b { a } else { b });
        }
        assert_eq!(earlier(f64::INFINITY, f64::INFINITY), f64::INFINITY);
    }
}
