//! The record of a held pair, as seen by one member, and the bounding
//! sphere of each member's release arc.

use glam::DVec3;

use crate::engine::cells::CellGrid;

/// A held pair under a delayed (geometric) rule, as seen by one member
/// (docs/geometric-rule.md). Both members keep a copy; `sign` is −1 for the
/// first member (i of the pair event that started the hold) and +1 for the
/// second (j), with n0 from i to j. The other member is
/// `Engine::held_with` (NONE when free); the record means something only
/// while that is set.
#[derive(Clone, Copy)]
pub struct Hold {
    /// −1 for the first member, +1 for the second.
    pub sign: f64,
    /// the hold's start t0 and its planned release t0 + τ*, s.
    pub start: f64,
    pub release: f64,
    /// the pair's centre of mass minus own position (own image), m.
    pub offset: DVec3,
    /// centre of this member's bounding sphere minus own position, m, and
    /// its radius, m (see [`member_bound`]).
    pub bound: DVec3,
    pub bound_radius: f64,
    /// the partner's bounding sphere: centre minus own position, m;
    /// radius, m.
    pub partner_bound: DVec3,
    pub partner_bound_radius: f64,
    /// who scans the hold grid's coarse cells for other pairs' members.
    pub coarse_scan: CoarseScan,
    /// whether a cell of this pair's box (`scan_box`) was already flagged
    /// by another pair's box, with a later release, when the first member
    /// last scanned it (`Engine::predict_with_hold_grid`). When not, no
    /// other held pair's member can touch these members during this hold,
    /// unless it is a pair that starts later, which finds these members
    /// itself: both members then skip the coarse scan.
    pub box_shared: bool,
    /// the fine cells (x, y, z from–to, unwrapped) where a free sphere can
    /// touch either member's bounding sphere during the hold (both spheres
    /// moving with the pair from t0 to the release); the first member
    /// scans them for free particles, and they carry the hold grid's
    /// reach flags.
    pub scan_box: [i32; 6],
    /// own velocity before the hold (what samples book), m/s.
    pub incoming: DVec3,
    /// incoming and outgoing relative velocity g = v_j − v_i, m/s.
    pub g_in: DVec3,
    pub g_out: DVec3,
    /// collision frame and the release normal (cos φ*, sin φ*) in it, from
    /// the rule: n* = cos φ* n0 + sin φ* t0 without a `sin_cos`, and φ*
    /// itself (an `atan2`) only where an arc is followed
    /// ([`Hold::rotation`]).
    pub n0: DVec3,
    pub t0: DVec3,
    pub release_normal: [f64; 2],
}

/// Who scans the hold grid's coarse cells for the members of other held
/// pairs (a member's bounding sphere against theirs; the hold grid only).
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum CoarseScan {
    /// Each member, for its own bounding sphere.
    EachMember,
    /// The first member, for both spheres: another pair's sphere touching
    /// either lies within one coarse cell of it (`Engine::start_hold`).
    /// The second member's prediction keeps only its release.
    FirstForBoth,
}

/// Size of a [`Hold`] record (bytes): several cache lines, which is why
/// the free particles' member tests read `Engine::held_with` instead.
pub const HOLD_BYTES: usize = 280;
const _: () = assert!(std::mem::size_of::<Hold>() == HOLD_BYTES);

impl Hold {
    /// φ* (rad, positive towards t0): the arc's angle, for conflicts and
    /// positions during the hold (not at every start: an `atan2` is ~90
    /// instructions).
    pub fn rotation(&self) -> f64 {
        self.release_normal[1].atan2(self.release_normal[0])
    }
}

/// The record of a free particle (never read: see [`Hold`]).
pub const NO_HOLD: Hold = Hold {
    sign: 0.0,
    start: 0.0,
    release: 0.0,
    offset: DVec3::ZERO,
    bound: DVec3::ZERO,
    bound_radius: 0.0,
    partner_bound: DVec3::ZERO,
    partner_bound_radius: 0.0,
    coarse_scan: CoarseScan::EachMember,
    box_shared: true,
    scan_box: [0; 6],
    incoming: DVec3::ZERO,
    g_in: DVec3::ZERO,
    g_out: DVec3::ZERO,
    n0: DVec3::ZERO,
    t0: DVec3::ZERO,
    release_normal: [1.0, 0.0],
};

/// The bounding sphere of one member of a held pair (docs/geometric-rule.md,
/// conflict policy): every position the member can be released at, on the
/// arc of radius `a` (the member's distance from the centre of mass, m)
/// around the centre from n0 to n* (`release_normal` = (cos φ*, sin φ*),
/// unit, in the (n0, t0) frame), as a sphere of the member's radius
/// `radius` (m) lies inside it. Returns the sphere's centre minus the
/// centre of mass (`side` = ∓1 for the member at c ∓ a n) and its radius,
/// m.
///
/// For |φ*| ≤ π/2 (cos φ* ≥ 0) the centre is the chord midpoint
/// a (n0 + n*)/2 and the radius R + a sin(|φ*|/2): the arc's ends are at
/// exactly a sin(|φ*|/2) from the midpoint and its middle at
/// a (1 − cos(φ*/2)) ≤ a sin(|φ*|/2) (for |φ*|/2 ≤ π/2), and the distance
/// is largest at the ends. sin(|φ*|/2) = |sin φ*| / √(2 (1 + cos φ*)),
/// the half-angle form without cancellation for small φ* (and without
/// the `atan2` and `sin` of φ* itself). For |φ*| > π/2 it is the
/// composite sphere: centre c, radius a + R.
#[inline]
pub fn member_bound(
    n0: DVec3,
    n_star: DVec3,
    release_normal: [f64; 2],
    a: f64,
    radius: f64,
    side: f64,
) -> (DVec3, f64) {
    let [cos, sin] = release_normal;
    if cos >= 0.0 {
        (
            side * a * 0.5 * (n0 + n_star),
            radius + a * (sin.abs() / (2.0 * (1.0 + cos)).sqrt()),
        )
    } else {
        (DVec3::ZERO, a + radius)
    }
}

/// The box of a held pair (`Hold::scan_box`): the fine cells of `cells`
/// that both members' bounding spheres (`spheres`: centre minus the first
/// member's position `first` (m), radius (m)), dilated by a free sphere's
/// radius `half` (m), sweep from the hold's start to its release, moving
/// by `motion` (m) with the centre of mass; x, y, z from–to, unwrapped
/// (from ≥ −n, to < 2n for n cells per axis, as `cells::for_box` needs).
#[inline(always)]
pub fn pair_box(
    first: DVec3,
    spheres: [(DVec3, f64); 2],
    motion: DVec3,
    half: f64,
    cells: &CellGrid,
) -> [i32; 6] {
    let width = cells.width;
    let mut scan_box = [0i32; 6];
    let n = cells.per_axis as i32;
    for axis in 0..3 {
        let p = first[axis];
        let spheres = spheres.map(|(c, r)| (c[axis], r));
        let lo = spheres
            .iter()
            .map(|&(c, r)| p + c + motion[axis].min(0.0) - r - half)
            .fold(f64::INFINITY, f64::min);
        let hi = spheres
            .iter()
            .map(|&(c, r)| p + c + motion[axis].max(0.0) + r + half)
            .fold(f64::NEG_INFINITY, f64::max);
        // a rounding margin of 1e-9 cell; at most all cells once (then
        // lo ≥ −n and hi < 2n: the spheres are within 3σ of the member,
        // which lies in [0, L))
        let (lo, hi) = (floor_cell(lo / width - 1e-9), floor_cell(hi / width + 1e-9));
        let (lo, hi) = if hi - lo + 1 >= n {
            (0, n - 1)
        } else {
            (lo, hi)
        };
        scan_box[axis] = lo;
        scan_box[axis + 3] = hi;
    }
    scan_box
}

/// ⌊x⌋ for a cell coordinate |x| < 2³¹ (`f64::floor` is a libm call
/// without SSE4.1: ~55 instructions, six per hold start).
#[inline(always)]
fn floor_cell(x: f64) -> i32 {
    let t = x as i32;
    t - ((t as f64) > x) as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The member's sphere at arc angle θ (member at side · a · n(θ) from
    /// the centre) lies inside the bounding sphere for every θ between 0
    /// and φ*, checked on a fine grid of the arc itself (the reference),
    /// and the bound is tight for |φ*| ≤ π/2: the arc's ends touch it.
    #[test]
    fn bounding_sphere_holds_the_arc_and_touches_its_ends() {
        let (n0, t0) = (DVec3::new(0.6, 0.0, 0.8), DVec3::Y);
        let (a, radius) = (0.05, 0.1);
        let phis = [
            0.0, 1e-12, 1e-8, 1e-3, -0.3, 0.7, 1.2, -1.5, 1.57, 1.58, -2.5, 3.1,
        ];
        for &phi in &phis {
            let (sin, cos) = f64::sin_cos(phi);
            let n_star = n0 * cos + t0 * sin;
            for side in [-1.0, 1.0] {
                let (centre, bound) = member_bound(n0, n_star, [cos, sin], a, radius, side);
                let mut farthest = 0.0f64;
                for k in 0..=2000 {
                    let theta = phi * k as f64 / 2000.0;
                    let (s, c) = theta.sin_cos();
                    let member = side * a * (n0 * c + t0 * s);
                    farthest = farthest.max((member - centre).length() + radius);
                }
                assert!(
                    farthest <= bound * (1.0 + 1e-14),
                    "φ* = {phi}, side {side}: arc reaches {farthest}, bound {bound}"
                );
                if phi.abs() <= std::f64::consts::FRAC_PI_2 {
                    // the ends are exactly at radius + a sin(|φ*|/2)
                    let expected = radius + a * (0.5 * phi.abs()).sin();
                    assert!(
                        (bound - expected).abs() <= 4.0 * f64::EPSILON * bound,
                        "φ* = {phi}: bound {bound}, closed form {expected}"
                    );
                    assert!(bound - farthest <= 1e-15 * bound, "φ* = {phi}: not tight");
                }
            }
        }
    }
}
