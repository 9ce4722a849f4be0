//! Pairs in contact under a delayed (geometric) rule (docs/geometric-rule.md): the
//! contact record, member bounding spheres, predictions against members,
//! conflicts, contact start and release.

use std::mem::MaybeUninit;

use glam::DVec3;

use super::flight::{MEMBERS_REPORTED, MEMBERS_SKIPPED};
use super::wrap;
use super::{Engine, SystemGeometry, check_geometry};
use crate::engine::cells::lists;
use crate::engine::conflict::{MemberArc, member_touch_time};
use crate::engine::contact_grid::{ContactGrid, flag};
use crate::engine::observer::CollisionEvent;
use crate::engine::prediction::pair_collision_time;
use crate::engine::queue::Scheduler;
use crate::engine::rule::CollisionRule;
use crate::engine::state::NONE;

/// A pair in contact under a delayed (geometric) rule, as seen by one
/// member (docs/geometric-rule.md). Both members keep a copy; `sign` is −1 for the
/// first (i) and +1 for the second (j), with n0 from i to j. The other
/// member is `Engine::contact_partner` (NONE when not in contact); the
/// record is only meaningful while that is set.
#[derive(Clone, Copy)]
pub(super) struct Contact {
    sign: f64,
    /// contact start t0 and release t0 + τ*, s.
    start: f64,
    release: f64,
    /// composite centre minus own position (own image), m.
    offset: DVec3,
    /// centre of this member's bounding sphere minus own position, m, and
    /// its radius, m (see [`member_bound`]).
    bound: DVec3,
    bound_radius: f64,
    /// the partner's bounding sphere (centre minus own position, m; radius,
    /// m) and whether the first member scans the coarse cells for both
    /// spheres (contact grid, when both are within its coarse reach; see
    /// `start_contact`).
    partner_bound: DVec3,
    partner_bound_radius: f64,
    single: bool,
    /// no other pair's box (`scan_box`) met this pair's box when the first
    /// member scanned it at the contact's start: no other pair's member can
    /// touch these members during this contact, unless it is a pair that
    /// starts later, which finds these members itself (see
    /// `predict_with_contact_grid`); both members then skip the coarse scan.
    alone: bool,
    /// the fine cells (x, y, z from–to, unwrapped) where a free sphere can
    /// touch either member's bounding sphere during the contact (both
    /// spheres moving with the pair from t0 to the release); the first
    /// member scans them for free particles and they carry the reach
    /// flags of the contact grid.
    scan_box: [i32; 6],
    /// own velocity before the contact (for energy at sampling), m/s.
    pub(super) incoming: DVec3,
    /// incoming and outgoing relative velocity g = v_j − v_i, m/s.
    g_in: DVec3,
    g_out: DVec3,
    /// collision frame and the release normal (cos φ*, sin φ*) in it, from
    /// the rule: n* = cos φ* n0 + sin φ* t0 without a `sin_cos`, and φ*
    /// itself (an `atan2`) only where an arc is followed
    /// ([`Contact::rotation`]).
    n0: DVec3,
    t0: DVec3,
    release_normal: [f64; 2],
}

/// Size of a [`Contact`] record (bytes): several cache lines, which is why
/// the free particles' member tests read `Engine::contact_partner` instead.
pub(super) const CONTACT_BYTES: usize = 280;
const _: () = assert!(std::mem::size_of::<Contact>() == CONTACT_BYTES);

impl Contact {
    /// φ* (rad, positive towards t0): the arc's angle, for conflicts and
    /// positions during the contact (not per contact: an `atan2` is ~90
    /// instructions).
    fn rotation(&self) -> f64 {
        self.release_normal[1].atan2(self.release_normal[0])
    }
}

pub(super) const NO_CONTACT: Contact = Contact {
    sign: 0.0,
    start: 0.0,
    release: 0.0,
    offset: DVec3::ZERO,
    bound: DVec3::ZERO,
    bound_radius: 0.0,
    partner_bound: DVec3::ZERO,
    partner_bound_radius: 0.0,
    single: false,
    alone: false,
    scan_box: [0; 6],
    incoming: DVec3::ZERO,
    g_in: DVec3::ZERO,
    g_out: DVec3::ZERO,
    n0: DVec3::ZERO,
    t0: DVec3::ZERO,
    release_normal: [1.0, 0.0],
};

/// Time until centre distance `d` (`d_sq` = d²) with a composite (a pair
/// in contact): already inside = now, else [`pair_collision_time`].
#[inline]
fn composite_time(r: DVec3, g: DVec3, d_sq: f64) -> f64 {
    if r.length_squared() <= d_sq {
        0.0
    } else {
        pair_collision_time(r, g, d_sq)
    }
}

/// ⌊x⌋ for a cell coordinate |x| < 2³¹ (`f64::floor` is a libm call
/// without SSE4.1: ~55 instructions, six per contact start).
#[inline(always)]
fn floor_cell(x: f64) -> i32 {
    let t = x as i32;
    t - ((t as f64) > x) as i32
}

/// Call `visit(slot)` for every fine cell of a pair's box (`scan_box` of
/// [`Contact`]: x, y, z from–to, unwrapped) in a grid of `per_axis` cells
/// per axis (x fastest).
#[inline(always)]
pub(crate) fn for_box(per_axis: usize, scan_box: &[i32; 6], visit: impl FnMut(usize)) {
    for_box_rows::<true>(per_axis, scan_box, visit)
}

/// [`for_box`] for a box that does not wrap along x (`scan_box[0]` ≥ 0,
/// `scan_box[3]` < `per_axis`): each row's slots counted up without the
/// wrap test (3 instructions per cell less).
#[inline(always)]
pub(crate) fn for_box_inside_x(per_axis: usize, scan_box: &[i32; 6], visit: impl FnMut(usize)) {
    debug_assert!(scan_box[0] >= 0 && scan_box[3] < per_axis as i32);
    for_box_rows::<false>(per_axis, scan_box, visit)
}

/// [`for_box`] (`WRAP_X`), or [`for_box_inside_x`].
#[inline(always)]
fn for_box_rows<const WRAP_X: bool>(
    per_axis: usize,
    scan_box: &[i32; 6],
    mut visit: impl FnMut(usize),
) {
    let n = per_axis as i32;
    // a box spans at most `per_axis` cells from ≥ −per_axis: one fold each
    let wrap = |c: i32| {
        (if c < 0 {
            c + n
        } else if c >= n {
            c - n
        } else {
            c
        }) as usize
    };
    // One call site of `visit`, so that the compiler inlines it (with
    // two, for rows inside the grid and wrapped ones, the first member's
    // box scan was a call per cell: ~60 instructions per cell).
    // Along x a running wrapped index (a fold per cell cost ~12
    // instructions).
    // So are y and z (counted loops: a `..=` range costs a test more).
    let count = |axis: usize| (scan_box[axis + 3] - scan_box[axis] + 1).max(0);
    let (x_first, y_first) = (wrap(scan_box[0]), wrap(scan_box[1]));
    let (x_cells, y_cells) = (count(0), count(1));
    let mut z = wrap(scan_box[2]);
    for _ in 0..count(2) {
        let mut y = y_first;
        for _ in 0..y_cells {
            let row = per_axis * (y + per_axis * z);
            if WRAP_X {
                let mut x = x_first;
                for _ in 0..x_cells {
                    visit(row + x);
                    x += 1;
                    if x == per_axis {
                        x = 0;
                    }
                }
            } else {
                let first = row + x_first;
                for slot in first..first + x_cells as usize {
                    visit(slot);
                }
            }
            y += 1;
            if y == per_axis {
                y = 0;
            }
        }
        z += 1;
        if z == per_axis {
            z = 0;
        }
    }
}

/// The bounding sphere of one member of a pair in contact (docs/geometric-rule.md,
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

/// Cell edge over σ above which a delayed rule needs no contact grid.
/// Equal masses: a member's bounding sphere (see [`member_bound`]) has its
/// centre at most (σ/2) sin(|φ*|/2) from the member and radius
/// σ/2 + (σ/2) sin(|φ*|/2) for |φ*| ≤ π/2, i.e. centre offset ≤ 0.354σ and
/// radius ≤ 0.854σ; else centre offset σ/2 and radius σ. Each member scans
/// with its own sphere, so a free sphere touching a member's sphere is at
/// most 0.354 + 0.854 + 0.5 = 1.707σ (composite case 0.5 + 1 + 0.5 = 2σ)
/// from that member, and two touching bounding spheres of different pairs
/// have their members at most 2(0.354 + 0.854) = 2.414σ apart (two
/// composites: the spheres are shared by both members, so the nearer
/// members count, ≤ √5 σ = 2.236σ apart; a composite against a member
/// sphere: nearer composite member ≤ √(2.207² + 0.5²) σ = 2.263σ). Below
/// it, the cells keep edge ≥ σ and pairs in contact are found through a
/// [`ContactGrid`] (cells per axis a multiple of 3, at least 9).
pub const DELAYED_CELL_EDGE: f64 = 2.5;

/// The first member's box scan gathers up to this many occupied cells
/// before testing their particles (boxes hold ~40 cells).
const BOX_GATHER: usize = 128;
const _: () = assert!(BOX_GATHER.is_power_of_two());

/// The first `occupied` (≤ [`BOX_GATHER`]) entries of a box scan's gather
/// array, all written: the gather writes each entry at index `occupied`
/// before it counts it.
#[inline(always)]
fn gathered(firsts: &[MaybeUninit<u32>; BOX_GATHER], occupied: usize) -> &[u32] {
    assert!(occupied <= BOX_GATHER);
    // SAFETY: entries 0..occupied are initialised (above), and
    // MaybeUninit<u32> has the layout of u32.
    unsafe { std::slice::from_raw_parts(firsts.as_ptr().cast::<u32>(), occupied) }
}

/// Cells per axis for a delayed rule: the fine cells of edge ≥ σ (rounded
/// down to a multiple of 3 for the contact grid) when there are at least 9,
/// else cells of edge ≥ [`DELAYED_CELL_EDGE`] σ without a contact grid.
pub(super) fn delayed_cells_per_axis(geometry: &SystemGeometry, n: usize) -> Result<usize, String> {
    let fine = check_geometry(geometry, n)?;
    let width = geometry.box_edge / fine as f64;
    if width >= DELAYED_CELL_EDGE * geometry.diameter {
        return Ok(fine);
    }
    let split = fine - fine % crate::engine::contact_grid::BLOCK;
    if ContactGrid::fits(split) {
        return Ok(split);
    }
    check_geometry(
        &SystemGeometry {
            diameter: DELAYED_CELL_EDGE * geometry.diameter,
            ..*geometry
        },
        n,
    )
}

impl<R: CollisionRule, Q: Scheduler> Engine<R, Q> {
    /// Where member `i` of a pair in contact stands at `t` (its state at
    /// `t`) on its release arc (docs/geometric-rule.md; where a conflict at `t` would
    /// release it), minus its rigidly moved position, m; zero when free.
    pub(super) fn arc_displacement(&self, i: usize, t: f64) -> DVec3 {
        let c = &self.contacts[i];
        if self.contact_partner[i] == NONE || c.release <= c.start {
            return DVec3::ZERO;
        }
        let fraction = ((t - c.start) / (c.release - c.start)).clamp(0.0, 1.0);
        let (sin, cos) = (c.rotation() * fraction).sin_cos();
        let n = c.n0 * cos + c.t0 * sin;
        c.sign * 0.5 * self.geometry.diameter * (n - c.n0)
    }

    /// [`Self::min_separation`] for delayed rules, from `positions` (every
    /// particle's at one time t, m, members of pairs in contact at their
    /// places on the release arc, [`Self::arc_displacement`]: at most σ
    /// from their rigid positions, so a member's partners within σ are
    /// within 3σ of its rigid position, in the cells around it).
    pub(super) fn min_separation_delayed(&self, positions: &[DVec3]) -> f64 {
        let items = &self.particles.items;
        let in_contact = |k: usize| self.contact_partner[k] != NONE;
        let sigma = self.geometry.diameter;
        let radius = (3.0 * sigma / self.cells.width).ceil() as usize;
        let whole_box = 2 * radius + 1 > self.cells.per_axis;
        let mut min_sq = f64::INFINITY;
        for (i, p) in items.iter().enumerate() {
            let here = positions[i];
            if !in_contact(i) {
                self.cells.for_neighbourhood(p.cell, |slot, shift| {
                    let mut k = self.cells.head(slot);
                    while k != NONE {
                        if (k as usize) > i && !in_contact(k as usize) {
                            min_sq =
                                min_sq.min((positions[k as usize] + shift - here).length_squared());
                        }
                        k = items[k as usize].next;
                    }
                });
                continue;
            }
            let mut visit = |k: usize, shift: DVec3| {
                // pairs of two members once (k > i), member–free pairs here
                if k != i && (k > i || !in_contact(k)) {
                    let there = positions[k] + shift;
                    min_sq = min_sq.min((there - here).length_squared());
                }
            };
            if whole_box {
                let l = self.geometry.box_edge;
                for (k, &there) in positions.iter().enumerate() {
                    // nearest image
                    let d = there - here;
                    visit(k, -(d / l).round() * l);
                }
            } else {
                self.cells.for_block(p.cell, radius, |slot, shift| {
                    let mut k = self.cells.head(slot);
                    while k != NONE {
                        visit(k as usize, shift);
                        k = items[k as usize].next;
                    }
                });
            }
        }
        min_sq.sqrt() / self.geometry.diameter
    }

    /// The sphere that stands for particle `i` in delayed-rule predictions:
    /// its own when free, its member bounding sphere ([`member_bound`],
    /// docs/geometric-rule.md) when in contact. (Offset of the centre from the
    /// particle's position, m; radius, m.)
    #[inline(always)]
    fn prediction_sphere(&self, i: usize) -> (DVec3, f64) {
        if self.contact_partner[i] != NONE {
            let c = &self.contacts[i];
            (c.bound, c.bound_radius)
        } else {
            (DVec3::ZERO, 0.5 * self.geometry.diameter)
        }
    }

    /// Earliest conflict (s from `t`) of a free sphere with the member on
    /// `side` of the pair in contact whose record (either member's) is
    /// `contact` (docs/geometric-rule.md, conflict policy): vectors from the free
    /// sphere's centre at `t` to the member's bounding-sphere centre
    /// (`ball`, m; radius from `contact` by side) and to the pair's centre
    /// of mass (`centre`, m); `g` = pair velocity − free velocity, m/s. The
    /// bounding-sphere time ([`member_bound`]), refined within the contact
    /// by [`member_touch_time`] (the member moving on its release arc).
    #[inline(always)]
    fn free_member_time(
        &self,
        ball: DVec3,
        centre: DVec3,
        g: DVec3,
        contact: &Contact,
        side: f64,
        t: f64,
    ) -> f64 {
        let half = 0.5 * self.geometry.diameter;
        let ball_radius = if side == contact.sign {
            contact.bound_radius
        } else {
            contact.partner_bound_radius
        };
        let reach = ball_radius + half;
        let from = composite_time(ball, g, reach * reach);
        let window = contact.release - t;
        if from >= window {
            // No touch before the release. After it the member is a free
            // sphere on its outgoing line, which the released members'
            // fresh predictions test against every free sphere of their 27
            // cells, and any other sphere crossing into their reach tests
            // as it crosses (the cell-list rule of the constant rule): no
            // candidate here (a time ≥ the release would only be an event
            // that the release makes stale).
            return f64::INFINITY;
        }
        let duration = contact.release - contact.start;
        let rate = contact.rotation() / duration;
        let arc = MemberArc {
            n0: contact.n0,
            t0: contact.t0,
            side,
            radius: half,
            angle: rate * (t - contact.start),
            rate,
        };
        member_touch_time(-centre, -g, &arc, self.geometry.diameter, from, window)
    }

    /// [`Self::scan_list`] for delayed rules, of the cell list that starts
    /// at particle `first` (not [`NONE`]): a member of a pair in contact is
    /// its bounding sphere ([`member_bound`], docs/geometric-rule.md).
    #[inline(always)]
    fn scan_list_delayed(
        &self,
        i: usize,
        t: f64,
        first: u32,
        shift: DVec3,
        best: &mut f64,
        partner: &mut u32,
    ) {
        let mut k = first;
        let items = &self.particles.items;
        let me = &items[i];
        // (a contact record is CONTACT_BYTES long: its fields are read for
        // members only)
        let mine = &self.contacts[i];
        let me_in = self.contact_partner[i] != NONE;
        let (offset, my_radius) = self.prediction_sphere(i);
        let origin = me.position - shift + offset;
        let vi = me.velocity;
        while k != NONE {
            let q = &items[k as usize];
            if k as usize != i && !(me_in && k == self.contact_partner[i]) {
                // (the record itself only for a member)
                let theirs = &self.contacts[k as usize];
                let q_in = self.contact_partner[k as usize] != NONE;
                let r = q.position + q.velocity * (t - q.time) - origin;
                let dt = if me_in && q_in {
                    // two pairs in contact: their bounding spheres
                    let d = my_radius + theirs.bound_radius;
                    composite_time(r + theirs.bound, q.velocity - vi, d * d)
                } else if q_in {
                    // free `i` against member `k` (vectors from `i`)
                    self.free_against_member(k as usize, r, q.velocity - vi, t)
                } else if me_in {
                    // member `i` against free `k` (vectors from `k`; `r`
                    // is from `i`'s bounding-sphere centre)
                    self.free_member_time(
                        -r,
                        mine.offset - mine.bound - r,
                        vi - q.velocity,
                        mine,
                        mine.sign,
                        t,
                    )
                } else {
                    pair_collision_time(r, q.velocity - vi, self.sigma_sq)
                };
                if dt < *best {
                    *best = dt;
                    *partner = k;
                }
            }
            k = q.next;
        }
    }

    /// Earliest conflict (s from `t`) of a free sphere with member `k`:
    /// `r` from the free sphere's centre to the member's rigidly moved
    /// position at `t`, `g` = member velocity − free velocity (for
    /// [`Self::scan_list_delayed`]; rare, out of line).
    #[cold]
    #[inline(never)]
    pub(super) fn free_against_member(&self, k: usize, r: DVec3, g: DVec3, t: f64) -> f64 {
        let theirs = &self.contacts[k];
        self.free_member_time(
            r + theirs.bound,
            r + theirs.offset,
            g,
            theirs,
            theirs.sign,
            t,
        )
    }

    /// The earliest collision or conflict (s from `t`, partner) of free
    /// particle `i` (state at `t`; no contact grid) with the particles of
    /// its 27 cells, or (`layer` = the entered cell's coordinates, head-array
    /// index, axis and direction) of the 9 it met on a crossing; members on
    /// their release arcs, improving `before` (the (best, partner) the
    /// caller had before that scan: the result is the one-pass scan's, ties
    /// included). The rescan of a [`MEMBERS_REPORTED`] scan that met a
    /// member; rare, out of line.
    #[cold]
    #[inline(never)]
    pub(super) fn free_with_members(
        &self,
        i: usize,
        t: f64,
        layer: Option<([usize; 3], usize, usize, isize)>,
        (mut best, mut partner): (f64, u32),
    ) -> (f64, u32) {
        let mut scan =
            |first, shift| self.scan_list_delayed(i, t, first, shift, &mut best, &mut partner);
        match layer {
            Some((c, slot, axis, sign)) => self
                .cells
                .for_occupied_new_layer_at(c, slot, axis, sign, &mut scan),
            None => self
                .cells
                .for_occupied_neighbourhood(self.particles.items[i].cell, &mut scan),
        }
        (best, partner)
    }

    /// Collision candidates of particle `i` (state at `t`) when pairs in
    /// contact live in the contact grid; improves (`best`, `partner`). A
    /// free particle scans the free particles of its 27 fine cells as under
    /// the constant rule and, when its cell is flagged as within reach of
    /// a member (contact_grid.rs), the members of the 27 coarse cells
    /// around it; the first member of a pair scans the free particles of
    /// the pair's box (`Contact::scan_box`) for both members' spheres
    /// (exact conflict times, [`member_touch_time`]), and a member scans
    /// the other members of the 27 coarse cells for its own bounding
    /// sphere ([`member_bound`]; the first for both when `single`). Both
    /// members are in the contact grid: a free sphere
    /// touching a member's sphere is at most 2σ from that member, two
    /// touching member spheres have their members at most 3σ apart, and
    /// coarse cells have edge ≥ 3σ.
    ///
    /// `flags`: the contact grid's reach flags, lent out when `i` is a
    /// first member ([`ContactGrid::take_flags`]; empty otherwise), which
    /// this scan flags for the pair's box.
    ///
    /// Members skip the coarse scan when the pair is `alone`: returns, for
    /// a first member, whether no cell of the box was flagged (by another
    /// pair, with a release after `t`) before this scan flagged it (false
    /// otherwise). Why that suffices: if a member's bounding sphere touches
    /// another pair's member sphere at some time during both contacts, the
    /// touch point lies in both swept spheres, so its cell lies in both
    /// boxes; if the other pair started first, its flag there exceeds `t`;
    /// if it starts later, its own first scan finds this pair's flag and
    /// scans the coarse cells itself (one side predicting a conflict is
    /// enough, as for free particles against members). A rescan (at a
    /// coarse-cell change, or after a stale event) meets the pair's own
    /// flags and scans in full.
    #[inline(always)]
    fn predict_with_contact_grid(
        &self,
        i: usize,
        t: f64,
        flags: &mut [f64],
        best: &mut f64,
        partner: &mut u32,
    ) -> bool {
        let Some(grid) = self.contact_grid.as_ref() else {
            return false;
        };
        let cell = self.particles.items[i].cell;
        if self.contact_partner[i] != NONE {
            let contact = &self.contacts[i];
            if contact.sign < 0.0 {
                let flagged = self.scan_box_first_member(i, t, flags, best, partner);
                if !flagged {
                    // no other pair within reach (see above)
                    return true;
                }
            } else if contact.single || contact.alone {
                // The first member also scans for both spheres in the
                // contact grid (or no other pair is within reach); this
                // one keeps only the release.
                return false;
            }
        } else {
            // (the occupied cells gathered first, in the same order, as in
            // the constant rule's prediction: no branch per empty cell)
            self.cells.for_occupied_neighbourhood(cell, |first, shift| {
                self.scan_list::<MEMBERS_SKIPPED>(i, t, first, shift, best, partner, &mut false)
            });
            if !grid.near(self.cells.slot(cell), t) {
                // no member within reach (reach flags, contact_grid.rs)
                return false;
            }
            if ContactGrid::free_reach_fits(self.cells.width, self.geometry.diameter) {
                // only the coarse cells within a free sphere's reach
                grid.for_free_reach(cell, |slot, shift| {
                    self.scan_composites(grid, i, t, slot, shift, best, partner)
                });
                return false;
            }
        }
        grid.grid
            .for_neighbourhood(ContactGrid::coarse_cell(cell), |slot, shift| {
                self.scan_composites(grid, i, t, slot, shift, best, partner)
            });
        false
    }

    /// The first member's box scan of [`Self::predict_with_contact_grid`]
    /// (`i` a first member, state at `t`): flags the box (`flags`) and
    /// improves (`best`, `partner`); returns whether a cell of the box was
    /// flagged (by another pair, with a release after `t`) before. Kept out
    /// of line: inlined into `predict` it costs every prediction registers
    /// (BENCHMARKS.md, "Tried and not kept").
    #[inline(never)]
    fn scan_box_first_member(
        &self,
        i: usize,
        t: f64,
        flags: &mut [f64],
        best: &mut f64,
        partner: &mut u32,
    ) -> bool {
        let contact = &self.contacts[i];
        // The first member scans the pair's box for free particles,
        // for both members' spheres.
        // Both bounding spheres lie in the sphere of radius `hull`
        // about the centre of mass (mirror images of each other): a
        // free sphere that does not reach it before the release
        // meets neither.
        let hull = (contact.bound - contact.offset).length() + contact.bound_radius;
        let hull_reach = hull + 0.5 * self.geometry.diameter;
        let hull_reach_sq = hull_reach * hull_reach;
        // The same pass flags the box for free particles until the
        // release (reach flags, contact_grid.rs; again at a rescan).
        let until = contact.release;
        // the latest flag met (flags are never NaN: `>` selects `maxsd`)
        let mut latest = 0.0f64;
        // The occupied cells' first particles are gathered (no
        // branch per empty cell) and scanned in the box's order, a
        // batch of up to BOX_GATHER at a time; a box of at most
        // BOX_GATHER cells (boxes hold ~40; with cells of edge ≥ σ a
        // box spans ≤ 3.71σ + |V| τ* per axis, so ≤ 5 cells unless the
        // pair drifts by > 0.29σ during τ*) in one batch, without a test
        // per cell.
        // (not initialised: a 512-byte memset per contact, ~50 Ir)
        let mut firsts = [MaybeUninit::<u32>::uninit(); BOX_GATHER];
        let mut occupied = 0;
        let mut visit =
            |slot: usize, firsts: &mut [MaybeUninit<u32>; BOX_GATHER], occupied: &mut usize| {
                let cell = flag(flags, slot, until);
                // (in this order the select is a `maxsd` into its own operand)
                latest = if latest > cell { latest } else { cell };
                let first = self.cells.head(slot);
                // (the caller keeps occupied < BOX_GATHER, a power of two:
                // the mask only spares a bounds check)
                firsts[*occupied & (BOX_GATHER - 1)] = MaybeUninit::new(first);
                *occupied += (first != NONE) as usize;
            };
        let b = &contact.scan_box;
        let cells = (0..3)
            .map(|k| (b[k + 3] - b[k] + 1).max(0) as usize)
            .product::<usize>();
        let n = self.cells.per_axis;
        if cells <= BOX_GATHER && b[0] >= 0 && b[3] < n as i32 {
            for_box_inside_x(n, b, |slot| visit(slot, &mut firsts, &mut occupied));
        } else if cells <= BOX_GATHER {
            for_box(n, b, |slot| visit(slot, &mut firsts, &mut occupied));
        } else {
            for_box(n, b, |slot| {
                visit(slot, &mut firsts, &mut occupied);
                if occupied == BOX_GATHER {
                    let batch = gathered(&firsts, occupied);
                    self.scan_box_lists(i, t, batch, hull_reach_sq, best, partner);
                    occupied = 0;
                }
            });
        }
        let flagged = latest > t;
        let rest = gathered(&firsts, occupied);
        self.scan_box_lists(i, t, rest, hull_reach_sq, best, partner);
        flagged
    }

    /// [`Self::scan_free_list_for_composite`] of the lists that start at
    /// `firsts` (not [`NONE`]), in order. Out of line, so that the box
    /// walk that gathers them keeps its own registers.
    #[inline(never)]
    fn scan_box_lists(
        &self,
        i: usize,
        t: f64,
        firsts: &[u32],
        hull_reach_sq: f64,
        best: &mut f64,
        partner: &mut u32,
    ) {
        for &first in firsts {
            self.scan_free_list_for_composite(i, t, first, hull_reach_sq, best, partner)
        }
    }

    /// Earliest conflict of first member `i` of a pair in contact, or of
    /// its partner, with the free particles of the fine cell list that
    /// starts at particle `first` (nearest image; docs/geometric-rule.md, conflict
    /// policy); `hull_reach_sq` (m²) is the
    /// squared touch distance of a free sphere with the sphere about the
    /// centre of mass that holds both members' bounding spheres.
    #[inline(always)]
    fn scan_free_list_for_composite(
        &self,
        i: usize,
        t: f64,
        first: u32,
        hull_reach_sq: f64,
        best: &mut f64,
        partner: &mut u32,
    ) {
        let mut k = first;
        let items = &self.particles.items;
        let contact = &self.contacts[i];
        let me = &items[i];
        let vi = me.velocity;
        let l = self.geometry.box_edge;
        let half_box = 0.5 * l;
        let window = contact.release - t;
        while k != NONE {
            let q = &items[k as usize];
            // members (i and its partner among them) are found as composites
            if self.contact_partner[k as usize] == NONE {
                let d = q.position + q.velocity * (t - q.time) - me.position;
                // from the free sphere (nearest image: positions lie within
                // a cell of [0, L), so one fold per axis) to i's sphere,
                // its partner's, and the centre of mass
                let fold = |x: f64| {
                    if x > half_box {
                        x - l
                    } else if x < -half_box {
                        x + l
                    } else {
                        x
                    }
                };
                let d = DVec3::new(fold(d.x), fold(d.y), fold(d.z));
                let g = vi - q.velocity;
                // The hull test, its common rejections first: outside the
                // hull's reach (c > 0) and receding (b ≥ 0), or approaching
                // too slowly to close the gap within the window: |r + g τ|²
                // ≥ r² + 2 b τ, so a touch at τ ≤ window needs c ≤ −2 b
                // window (no root, no division).
                let r = contact.offset - d;
                let b = r.dot(g);
                let c = r.length_squared() - hull_reach_sq;
                if (c > 0.0 && (b >= 0.0 || c > -2.0 * b * window))
                    || composite_time(r, g, hull_reach_sq) >= window
                {
                    k = q.next;
                    continue;
                }
                let own = self.free_member_time(
                    contact.bound - d,
                    contact.offset - d,
                    g,
                    contact,
                    contact.sign,
                    t,
                );
                let other = self.free_member_time(
                    contact.partner_bound - d,
                    contact.offset - d,
                    g,
                    contact,
                    -contact.sign,
                    t,
                );
                let dt = own.min(other);
                if dt < *best {
                    *best = dt;
                    *partner = k;
                }
            }
            k = q.next;
        }
    }

    /// Earliest touch of particle `i` (state at `t`; free, or a member
    /// seen as its bounding sphere) with the bounding spheres of the
    /// members in coarse cell `slot` of `grid` (image shifted by `shift`):
    /// centre distance = the sum of the two radii.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn scan_composites(
        &self,
        grid: &ContactGrid,
        i: usize,
        t: f64,
        slot: usize,
        shift: DVec3,
        best: &mut f64,
        partner: &mut u32,
    ) {
        let mut k = grid.grid.head(slot);
        if k == NONE {
            return;
        }
        let items = &self.particles.items;
        let me = &items[i];
        let mine = &self.contacts[i];
        let my_partner = self.contact_partner[i];
        let me_in = my_partner != NONE;
        let (offset, my_radius) = self.prediction_sphere(i);
        let origin = me.position - shift + offset;
        let vi = me.velocity;
        // the partner's sphere too when this first member scans for both
        let both = me_in && mine.single;
        let origin2 = me.position - shift + mine.partner_bound;
        while k != NONE {
            if k as usize != i && k != my_partner {
                let q = &items[k as usize];
                let theirs = &self.contacts[k as usize];
                let now = q.position + q.velocity * (t - q.time);
                let g = q.velocity - vi;
                if !me_in {
                    // free `i` against member `k` (vectors from `i`)
                    let dt = self.free_member_time(
                        now + theirs.bound - origin,
                        now + theirs.offset - origin,
                        g,
                        theirs,
                        theirs.sign,
                        t,
                    );
                    if dt < *best {
                        *best = dt;
                        *partner = k;
                    }
                    k = grid.next(k);
                    continue;
                }
                let now = now + theirs.bound;
                let reach = my_radius + theirs.bound_radius;
                let mut dt = composite_time(now - origin, g, reach * reach);
                if both {
                    let reach2 = mine.partner_bound_radius + theirs.bound_radius;
                    dt = dt.min(composite_time(now - origin2, g, reach2 * reach2));
                }
                if dt < *best {
                    *best = dt;
                    *partner = k;
                }
            }
            k = grid.next(k);
        }
    }

    /// A delayed-rule event between `i` and `j` at `t`: the release of a
    /// pair in contact, a conflict (a third particle touches a composite),
    /// or the start of a contact.
    pub(super) fn collide_delayed(&mut self, i: usize, j: usize, t: f64) {
        let pi = self.contact_partner[i];
        let pj = self.contact_partner[j];
        if pi == j as u32 {
            self.release(i, t, false);
            for k in [i, j] {
                self.predict(k, t);
                self.requeue(k);
            }
            return;
        }
        if pi != NONE || pj != NONE {
            // Conflict: release the composite(s) at once; the third particle
            // goes on unchanged. When that is `j` (the partner of `i`'s
            // event), its trajectory did not change, so its own prediction
            // still holds (or goes stale, as the released pair moved on):
            // it is not re-predicted; the released members predict
            // against it.
            self.counters.conflicts += 1;
            let mut touched = [
                i,
                if pj == NONE { usize::MAX } else { j },
                usize::MAX,
                usize::MAX,
            ];
            if pi != NONE {
                self.release(i, t, true);
                touched[2] = pi as usize;
            }
            if pj != NONE {
                self.release(j, t, true);
                touched[3] = pj as usize;
            }
            for k in touched {
                if k != usize::MAX {
                    self.particles.items[k].advance(t);
                    self.predict(k, t);
                    self.requeue(k);
                }
            }
            return;
        }
        self.start_contact(i, j, t);
    }

    /// Free particles `i` and `j` touch at `t`: they become a composite
    /// moving with the centre-of-mass velocity until t + τ*.
    fn start_contact(&mut self, i: usize, j: usize, t: f64) {
        let items = &mut self.particles.items;
        items[i].advance(t);
        items[j].advance(t);
        let shift = self.cells.adjacent_shift(items[i].cell, items[j].cell);
        let r = items[j].position + shift - items[i].position;
        let distance = r.length();
        let n0 = r / distance;
        let (vi, vj) = (items[i].velocity, items[j].velocity);
        let g = vj - vi;
        let v = g.length();
        let gt = g - n0 * g.dot(n0);
        let gt_len = gt.length();
        let e = if v > 0.0 {
            (gt_len / v).min(1.0 - f64::EPSILON)
        } else {
            0.0
        };
        let t0 = if gt_len > 0.0 {
            gt / gt_len
        } else {
            n0.any_orthonormal_vector()
        };
        let out = self.rule.contact(e, v);
        let g_out = (n0 * out.velocity[0] + t0 * out.velocity[1]) * v;
        let centre_velocity = 0.5 * (vi + vj);
        let common = Contact {
            sign: 0.0,
            start: t,
            release: t + out.release_time,
            offset: DVec3::ZERO,
            incoming: DVec3::ZERO,
            g_in: g,
            g_out,
            n0,
            t0,
            release_normal: out.release_normal,
            ..NO_CONTACT
        };
        // Release positions: c ∓ (σ/2) n(f) (equal masses, see `release`);
        // n* = n(φ*) from the rule's unit release normal (not through φ*:
        // a sin_cos less per contact).
        let [cos, sin] = out.release_normal;
        let n_star = n0 * cos + t0 * sin;
        let half = 0.5 * self.geometry.diameter;
        let bound = |side: f64| member_bound(n0, n_star, out.release_normal, half, half, side);
        let ((bound_i, radius_i), (bound_j, radius_j)) = (bound(-1.0), bound(1.0));
        let (offset_i, offset_j) = (0.5 * distance * n0, -0.5 * distance * n0);
        let (own_i, own_j) = (offset_i + bound_i, offset_j + bound_j);
        // The first member scans the pair's box for free particles (both
        // spheres), and the coarse cells for other pairs' members for both
        // spheres when another pair's sphere (at most 1.5σ from its member)
        // touching either lies within 3 fine cells (one coarse cell) of
        // it; else each member scans the coarse cells for its own sphere.
        let partner_of_i = distance * n0 + own_j;
        let reach = (own_i.length() + radius_i).max(partner_of_i.length() + radius_j);
        let width = self.cells.width;
        let single = self.contact_grid.is_some() && reach + 3.0 * half <= 3.0 * width;
        // The pair's box (see `Contact::scan_box`): both spheres, dilated by
        // a free sphere's radius, from t0 to the release (moving with the
        // centre of mass), in cells of the first member's image.
        let motion = centre_velocity * out.release_time;
        let mut scan_box = [0i32; 6];
        let n = self.cells.per_axis as i32;
        for axis in 0..3 {
            let p = items[i].position[axis];
            let spheres = [(own_i[axis], radius_i), (partner_of_i[axis], radius_j)];
            let lo = spheres
                .iter()
                .map(|&(c, r)| p + c + motion[axis].min(0.0) - r - half)
                .fold(f64::INFINITY, f64::min);
            let hi = spheres
                .iter()
                .map(|&(c, r)| p + c + motion[axis].max(0.0) + r + half)
                .fold(f64::NEG_INFINITY, f64::max);
            // a rounding margin of 1e-9 cell; at most all cells once (then
            // lo ≥ −n and hi < 2n, as `for_box` needs: the spheres are
            // within 3σ of the member, which lies in [0, L))
            let (lo, hi) = (floor_cell(lo / width - 1e-9), floor_cell(hi / width + 1e-9));
            let (lo, hi) = if hi - lo + 1 >= n {
                (0, n - 1)
            } else {
                (lo, hi)
            };
            scan_box[axis] = lo;
            scan_box[axis + 3] = hi;
        }
        self.contacts[i] = Contact {
            sign: -1.0,
            offset: offset_i,
            bound: own_i,
            bound_radius: radius_i,
            partner_bound: partner_of_i,
            partner_bound_radius: radius_j,
            single,
            scan_box,
            incoming: vi,
            ..common
        };
        self.contacts[j] = Contact {
            sign: 1.0,
            offset: offset_j,
            bound: own_j,
            bound_radius: radius_j,
            partner_bound: -distance * n0 + own_i,
            partner_bound_radius: radius_i,
            single,
            scan_box,
            incoming: vj,
            ..common
        };
        self.contact_partner[i] = j as u32;
        self.contact_partner[j] = i as u32;
        items[i].velocity = centre_velocity;
        items[j].velocity = centre_velocity;
        let (cell_i, cell_j) = (items[i].cell, items[j].cell);
        if let Some(grid) = self.contact_grid.as_mut() {
            // both members, each its own bounding sphere (see predict_with_contact_grid)
            grid.insert(i, cell_i);
            grid.insert(j, cell_j);
            // (the first member's prediction flags the box, see
            // predict_with_contact_grid)
        }
        let counters = &mut self.counters;
        counters.collisions += 1;
        counters.contacts += 1;
        counters.table_misses += out.table_miss as u64;
        let bin = ((e * 20.0) as usize).min(19);
        counters.eccentricity_histogram[bin] += 1;
        if let Some(log) = self.collision_log.as_mut() {
            log.push((t, i as u32, j as u32));
        }
        if let Some(watcher) = self.collision_watcher.as_mut()
            && watcher.offer()
        {
            // The rule's outcome as at a normal release (e < 1, so c > 0):
            // ε_n^HS = g*·n0 / (−g·n0) (Eq. 1), ΔE = m (v² − |g*|²) / 4.
            let [gn, gt] = out.velocity;
            watcher.record(&CollisionEvent {
                time: t,
                eccentricity: e,
                impact_speed: v,
                restitution: gn / (1.0 - e * e).sqrt(),
                tc_elastic: false,
                energy_lost: 0.25 * self.geometry.mass * v * v * (1.0 - gn * gn - gt * gt),
            });
        }
        self.after_pair_event(i, j, t);
    }

    /// Release the pair of member `i` at `t`: at separation σ along n*
    /// (or, after a conflict, along the axis turned by the elapsed fraction
    /// of φ*, with the normal part of g* mirrored if it would approach along
    /// that axis: |g*|, momentum and pair angular momentum unchanged) around
    /// the untouched centre of mass, with g*. Books the energy change.
    /// The caller re-predicts.
    fn release(&mut self, i: usize, t: f64, conflict: bool) {
        let p = self.contact_partner[i] as usize;
        let (first, second) = if self.contacts[i].sign < 0.0 {
            (i, p)
        } else {
            (p, i)
        };
        // (the fields needed, not a copy of the whole record)
        let Contact {
            start,
            release,
            n0,
            t0,
            release_normal: [cos, sin],
            g_in,
            g_out,
            ..
        } = self.contacts[first];
        let n = if conflict {
            let fraction = if release > start {
                ((t - start) / (release - start)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            let (sin, cos) = (self.contacts[first].rotation() * fraction).sin_cos();
            n0 * cos + t0 * sin
        } else {
            n0 * cos + t0 * sin
        };
        let mut g = g_out;
        if conflict {
            let gn = g.dot(n);
            if gn < 0.0 {
                g -= 2.0 * gn * n;
            }
        }
        let half = 0.5 * self.geometry.diameter;
        let box_edge = self.geometry.box_edge;
        // the booked velocities change from the incoming to the outgoing
        let incoming = [
            self.contacts[first].incoming,
            self.contacts[second].incoming,
        ];
        let mut outgoing = [DVec3::ZERO; 2];
        for (side, (k, sign)) in [(first, -1.0), (second, 1.0)].into_iter().enumerate() {
            let offset = self.contacts[k].offset;
            let item = &mut self.particles.items[k];
            item.advance(t);
            let centre_velocity = item.velocity;
            let r = item.position + offset + sign * half * n;
            item.velocity = centre_velocity + sign * 0.5 * g;
            outgoing[side] = item.velocity;
            let old_cell = item.cell;
            if let Some(grid) = self.contact_grid.as_mut() {
                // (the box's reach flags lapse by themselves at the planned
                // release, contact_grid.rs)
                grid.remove(k, old_cell);
            }
            let wrapped = DVec3::new(
                wrap(r.x, box_edge),
                wrap(r.y, box_edge),
                wrap(r.z, box_edge),
            );
            let new_cell = self.cells.cell_of(wrapped);
            item.position = wrapped;
            if new_cell != old_cell {
                // (mostly the same cell: the member moves by ≤ σ/2 |n − n0|)
                lists::remove(&mut self.cells, &mut self.particles, k);
                self.particles.items[k].cell = new_cell;
                lists::insert(&mut self.cells, &mut self.particles, k);
            }
            // every reader of a contact record asks `contact_partner` first
            self.contact_partner[k] = NONE;
            self.predictions[k].collisions = self.predictions[k].collisions.wrapping_add(1);
        }
        self.velocity_sums.replace_pair(incoming, outgoing);
        let mass = self.geometry.mass;
        let counters = &mut self.counters;
        counters.energy_dissipated += 0.25 * mass * (g_in.length_squared() - g.length_squared());
        counters.virial += 0.5 * mass * self.geometry.diameter * n0.dot(g - g_in);
    }

    /// Collision candidates of particle `i` (state at `t`) under a delayed
    /// rule, its release included when it is a member of a pair in
    /// contact; improves (`best`, `partner`) in place.
    #[inline(always)]
    pub(super) fn delayed_candidates(
        &mut self,
        i: usize,
        t: f64,
        best: &mut f64,
        partner: &mut u32,
    ) {
        // (a contact record is CONTACT_BYTES long: read only for members)
        let member = self.contact_partner[i] != NONE;
        if let Some(grid) = self.contact_grid.as_mut() {
            let first = member && self.contacts[i].sign < 0.0;
            let mut flags = if first { grid.take_flags() } else { Vec::new() };
            let alone = self.predict_with_contact_grid(i, t, &mut flags, best, partner);
            if first && let Some(grid) = self.contact_grid.as_mut() {
                grid.put_flags(flags);
                // for both members (the second predicts after the first at
                // the start; a rescan finds the pair's own flags: false)
                let p = self.contact_partner[i] as usize;
                self.contacts[i].alone = alone;
                self.contacts[p].alone = alone;
            }
        } else if !member {
            // (the occupied cells gathered first, in the same order; the
            // free particle's scan of a crossing, members out of line)
            let (mut met, before) = (false, (*best, *partner));
            self.cells
                .for_occupied_neighbourhood(self.particles.items[i].cell, |first, shift| {
                    self.scan_list::<MEMBERS_REPORTED>(i, t, first, shift, best, partner, &mut met)
                });
            if met {
                (*best, *partner) = self.free_with_members(i, t, None, before);
            }
        } else {
            self.cells
                .for_occupied_neighbourhood(self.particles.items[i].cell, |first, shift| {
                    self.scan_list_delayed(i, t, first, shift, best, partner)
                });
        }
        // A member's release is its event unless a conflict comes first.
        if member {
            let release = self.contacts[i].release;
            if release - t <= *best {
                *best = (release - t).max(0.0);
                *partner = self.contact_partner[i];
            }
        }
    }

    /// Member `i` of a pair in contact (pairs in the contact grid) has
    /// moved at `t` from fine cell `old_cell` into `new_cell`: move it in
    /// the contact grid. Its box and the reach flags hold for the whole
    /// contact, so only a new coarse cell (other pairs' members in reach,
    /// see `predict_with_contact_grid`) calls for a new prediction.
    #[inline(never)]
    pub(super) fn cross_member(&mut self, i: usize, old_cell: u32, new_cell: u32, t: f64) {
        let coarse_changed =
            ContactGrid::coarse_cell(old_cell) != ContactGrid::coarse_cell(new_cell);
        let Some(grid) = self.contact_grid.as_mut() else {
            return;
        };
        if coarse_changed {
            grid.remove(i, old_cell);
            grid.insert(i, new_cell);
            self.predict(i, t);
        } else {
            let exits = self.exit_times(i, t);
            self.predictions[i].set_exits(exits);
        }
        self.requeue(i);
    }

    /// The new collision candidates of free particle `i` (state at `t`)
    /// that entered `new_cell` (coordinates `c`, head-array index
    /// `new_slot`) along `axis` in direction `sign` (±1), under a delayed
    /// rule: the 9 newly adjacent cells and, when flagged, the members of
    /// the 27 coarse cells; improves (`best`, `partner`).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn delayed_new_layer(
        &self,
        i: usize,
        t: f64,
        (new_cell, c, new_slot): (u32, [usize; 3], usize),
        axis: usize,
        sign: isize,
        best: &mut f64,
        partner: &mut u32,
    ) {
        if let Some(grid) = self.contact_grid.as_ref() {
            // A free particle: the new fine layer as under the constant
            // rule (free particles only), and the members if in reach.
            self.cells
                .for_new_layer_at(c, new_slot, axis, sign, |slot, shift| {
                    self.scan_cell_free(i, t, slot, shift, best, partner)
                });
            if grid.near(new_slot, t) {
                // A member may have come within reach since the last
                // scan (reach flags, contact_grid.rs): the coarse cells
                // within a free sphere's reach (else all 27).
                if ContactGrid::free_reach_fits(self.cells.width, self.geometry.diameter) {
                    grid.for_free_reach(new_cell, |slot, shift| {
                        self.scan_composites(grid, i, t, slot, shift, best, partner)
                    });
                } else {
                    grid.grid
                        .for_neighbourhood(ContactGrid::coarse_cell(new_cell), |slot, shift| {
                            self.scan_composites(grid, i, t, slot, shift, best, partner)
                        });
                }
            }
        } else if self.contact_partner[i] == NONE {
            // A free particle: the scan inlined, in a loop of its own over
            // the interior's gathered heads (through the closure of
            // `for_occupied_new_layer_at` it is not inlined: BENCHMARKS.md,
            // "Tried and not kept"); members, rare, out of line.
            let (mut met, before) = (false, (*best, *partner));
            if let Some((firsts, occupied)) =
                self.cells.interior_new_layer_heads(c, new_slot, axis, sign)
            {
                for &first in &firsts[..occupied] {
                    self.scan_list::<MEMBERS_REPORTED>(
                        i,
                        t,
                        first,
                        DVec3::ZERO,
                        best,
                        partner,
                        &mut met,
                    );
                }
            } else {
                self.cells
                    .for_occupied_new_layer_at(c, new_slot, axis, sign, |first, shift| {
                        self.scan_list::<MEMBERS_REPORTED>(
                            i, t, first, shift, best, partner, &mut met,
                        )
                    });
            }
            if met {
                (*best, *partner) =
                    self.free_with_members(i, t, Some((c, new_slot, axis, sign)), before);
            }
        } else {
            // A member (its bounding sphere): the scan, too large to
            // inline, is called for occupied cells only.
            self.cells
                .for_occupied_new_layer_at(c, new_slot, axis, sign, |first, shift| {
                    self.scan_list_delayed(i, t, first, shift, best, partner)
                });
        }
    }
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
