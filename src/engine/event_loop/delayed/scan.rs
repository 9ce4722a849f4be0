//! Candidate scans under a delayed rule: a member of a held pair is its
//! bounding sphere ([`member_bound`]); the first member scans the pair's box
//! for free particles; members are found through the hold grid's coarse
//! cells when the fine cells are too small for member spheres.

use std::mem::MaybeUninit;

use glam::DVec3;

use super::hold::{CoarseScan, Hold};
use crate::engine::cells::{for_box, for_box_inside_x};
use crate::engine::collision_rule::CollisionRule;
use crate::engine::conflict::{MemberArc, member_touch_time};
use crate::engine::event_loop::Engine;
use crate::engine::event_loop::flight::{MEMBERS_REPORTED, MEMBERS_SKIPPED, NewLayer};
use crate::engine::hold_grid::{HoldGrid, flag};
use crate::engine::prediction::{Candidate, pair_collision_time};
use crate::engine::queue::Scheduler;
use crate::engine::state::NONE;

/// Time until centre distance `d` (`d_sq` = d²) with a bounding sphere (of
/// a member of a held pair): already inside = now, else
/// [`pair_collision_time`].
#[inline]
pub(super) fn composite_time(r: DVec3, g: DVec3, d_sq: f64) -> f64 {
    if r.length_squared() <= d_sq {
        0.0
    } else {
        pair_collision_time(r, g, d_sq)
    }
}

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

impl<R: CollisionRule, Q: Scheduler> Engine<R, Q> {
    /// The sphere that stands for particle `i` in delayed-rule predictions:
    /// its own when free, its member bounding sphere ([`member_bound`],
    /// docs/geometric-rule.md) when held. (Offset of the centre from the
    /// particle's position, m; radius, m.)
    #[inline(always)]
    fn prediction_sphere(&self, i: usize) -> (DVec3, f64) {
        if self.held_with[i] != NONE {
            let c = &self.holds[i];
            (c.bound, c.bound_radius)
        } else {
            (DVec3::ZERO, 0.5 * self.geometry.diameter)
        }
    }

    /// Earliest conflict (s from `t`) of a free sphere with the member on
    /// `side` of the held pair whose record (either member's) is
    /// `hold` (docs/geometric-rule.md, conflict policy): vectors from the free
    /// sphere's centre at `t` to the member's bounding-sphere centre
    /// (`ball`, m; radius from `hold` by side) and to the pair's centre
    /// of mass (`centre`, m); `g` = pair velocity − free velocity, m/s. The
    /// bounding-sphere time ([`member_bound`]), refined within the hold
    /// by [`member_touch_time`] (the member moving on its release arc).
    #[inline(always)]
    fn free_member_time(
        &self,
        ball: DVec3,
        centre: DVec3,
        g: DVec3,
        hold: &Hold,
        side: f64,
        t: f64,
    ) -> f64 {
        let half = 0.5 * self.geometry.diameter;
        let ball_radius = if side == hold.sign {
            hold.bound_radius
        } else {
            hold.partner_bound_radius
        };
        let reach = ball_radius + half;
        let from = composite_time(ball, g, reach * reach);
        let window = hold.release - t;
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
        let duration = hold.release - hold.start;
        let rate = hold.rotation() / duration;
        let arc = MemberArc {
            n0: hold.n0,
            t0: hold.t0,
            side,
            radius: half,
            angle: rate * (t - hold.start),
            rate,
        };
        member_touch_time(-centre, -g, &arc, self.geometry.diameter, from, window)
    }

    /// [`Self::scan_list`] for delayed rules, of the cell list that starts
    /// at particle `first` (not [`NONE`]): a member of a held pair is
    /// its bounding sphere ([`member_bound`], docs/geometric-rule.md).
    #[inline(always)]
    fn scan_list_delayed(&self, i: usize, t: f64, first: u32, shift: DVec3, found: &mut Candidate) {
        let mut k = first;
        let items = &self.particles.items;
        let me = &items[i];
        // (a hold record is HOLD_BYTES long: its fields are read for
        // members only)
        let mine = &self.holds[i];
        let me_in = self.held_with[i] != NONE;
        let (offset, my_radius) = self.prediction_sphere(i);
        let origin = me.position - shift + offset;
        let vi = me.velocity;
        while k != NONE {
            let q = &items[k as usize];
            if k as usize != i && !(me_in && k == self.held_with[i]) {
                // (the record itself only for a member)
                let theirs = &self.holds[k as usize];
                let q_in = self.held_with[k as usize] != NONE;
                let r = q.position + q.velocity * (t - q.time) - origin;
                let dt = if me_in && q_in {
                    // two held pairs: their bounding spheres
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
                found.offer(dt, k);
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
        let theirs = &self.holds[k];
        self.free_member_time(
            r + theirs.bound,
            r + theirs.offset,
            g,
            theirs,
            theirs.sign,
            t,
        )
    }

    /// The earliest collision or conflict of free particle `i` (state at
    /// `t`; no hold grid) with the particles of its 27 cells, or (`layer`)
    /// of the 9 it met on a crossing; members on their release arcs,
    /// improving `before` (the candidate the caller had before that scan:
    /// the result is the one-pass scan's, ties included). The rescan of a
    /// [`MEMBERS_REPORTED`] scan that met a member; rare, out of line.
    #[cold]
    #[inline(never)]
    pub(in crate::engine::event_loop) fn free_with_members(
        &self,
        i: usize,
        t: f64,
        layer: Option<&NewLayer>,
        before: Candidate,
    ) -> Candidate {
        let mut found = before;
        let mut scan = |first, shift| self.scan_list_delayed(i, t, first, shift, &mut found);
        match layer {
            Some(layer) => self.cells.for_occupied_new_layer_at(
                layer.coordinates,
                layer.slot,
                layer.axis,
                layer.sign,
                &mut scan,
            ),
            None => self
                .cells
                .for_occupied_neighbourhood(self.particles.items[i].cell, &mut scan),
        }
        found
    }

    /// Pair-event candidates of particle `i` (state at `t`) when held pairs
    /// live in the hold grid; improves `found`. A
    /// free particle scans the free particles of its 27 fine cells as under
    /// the constant rule and, when its cell is flagged as within reach of
    /// a member (hold_grid.rs), the members of the 27 coarse cells
    /// around it; the first member of a pair scans the free particles of
    /// the pair's box (`Hold::scan_box`) for both members' spheres
    /// (exact conflict times, [`member_touch_time`]), and a member scans
    /// the other members of the 27 coarse cells for its own bounding
    /// sphere ([`member_bound`]; the first for both under
    /// [`CoarseScan::FirstForBoth`]). Both members are in the hold grid: a
    /// free sphere
    /// touching a member's sphere is at most 2σ from that member, two
    /// touching member spheres have their members at most 3σ apart, and
    /// coarse cells have edge ≥ 3σ.
    ///
    /// `flags`: the hold grid's reach flags, lent out when `i` is a
    /// first member ([`HoldGrid::take_flags`]; empty otherwise), which
    /// this scan flags for the pair's box.
    ///
    /// Returns, for a first member, whether a cell of the box was flagged
    /// (by another pair, with a release after `t`) before this scan flagged
    /// it (`Hold::box_shared`; true otherwise). When not, both members
    /// skip the coarse scan. Why that suffices: if a member's bounding
    /// sphere touches another pair's member sphere at some time during both
    /// holds, the
    /// touch point lies in both swept spheres, so its cell lies in both
    /// boxes; if the other pair started first, its flag there exceeds `t`;
    /// if it starts later, its own first scan finds this pair's flag and
    /// scans the coarse cells itself (one side predicting a conflict is
    /// enough, as for free particles against members). A rescan (at a
    /// coarse-cell change, or after a stale event) meets the pair's own
    /// flags and scans in full.
    #[inline(always)]
    fn predict_with_hold_grid(
        &self,
        i: usize,
        t: f64,
        flags: &mut [f64],
        found: &mut Candidate,
    ) -> bool {
        let Some(grid) = self.hold_grid.as_ref() else {
            return true;
        };
        let cell = self.particles.items[i].cell;
        if self.held_with[i] != NONE {
            let hold = &self.holds[i];
            if hold.sign < 0.0 {
                let box_shared = self.scan_box_first_member(i, t, flags, found);
                if !box_shared {
                    // no other pair within reach (see above)
                    return false;
                }
            } else if hold.coarse_scan == CoarseScan::FirstForBoth || !hold.box_shared {
                // The first member also scans the coarse cells for both
                // spheres (or no other pair is within reach); this one
                // keeps only the release.
                return true;
            }
        } else {
            // (the occupied cells gathered first, in the same order, as in
            // the constant rule's prediction: no branch per empty cell)
            self.cells.for_occupied_neighbourhood(cell, |first, shift| {
                self.scan_list::<MEMBERS_SKIPPED>(i, t, first, shift, found, &mut false)
            });
            if !grid.near(self.cells.slot(cell), t) {
                // no member within reach (reach flags, hold_grid.rs)
                return true;
            }
            if HoldGrid::free_reach_fits(self.cells.width, self.geometry.diameter) {
                // only the coarse cells within a free sphere's reach
                grid.for_free_reach(cell, |slot, shift| {
                    self.scan_composites(grid, i, t, slot, shift, found)
                });
                return true;
            }
        }
        grid.grid
            .for_neighbourhood(HoldGrid::coarse_cell(cell), |slot, shift| {
                self.scan_composites(grid, i, t, slot, shift, found)
            });
        true
    }

    /// The first member's box scan of [`Self::predict_with_hold_grid`]
    /// (`i` a first member, state at `t`): flags the box (`flags`) and
    /// improves `found`; returns whether a cell of the box was flagged (by
    /// another pair, with a release after `t`) before. Kept out
    /// of line: inlined into `predict` it costs every prediction registers
    /// (BENCHMARKS.md, "Tried and not kept").
    #[inline(never)]
    fn scan_box_first_member(
        &self,
        i: usize,
        t: f64,
        flags: &mut [f64],
        found: &mut Candidate,
    ) -> bool {
        let hold = &self.holds[i];
        // The first member scans the pair's box for free particles,
        // for both members' spheres.
        // Both bounding spheres lie in the sphere of radius `hull`
        // about the centre of mass (mirror images of each other): a
        // free sphere that does not reach it before the release
        // meets neither.
        let hull = (hold.bound - hold.offset).length() + hold.bound_radius;
        let hull_reach = hull + 0.5 * self.geometry.diameter;
        let hull_reach_sq = hull_reach * hull_reach;
        // The same pass flags the box for free particles until the
        // release (reach flags, hold_grid.rs; again at a rescan).
        let until = hold.release;
        // the latest flag met (flags are never NaN: `>` selects `maxsd`)
        let mut latest = 0.0f64;
        // The occupied cells' first particles are gathered (no
        // branch per empty cell) and scanned in the box's order, a
        // batch of up to BOX_GATHER at a time; a box of at most
        // BOX_GATHER cells (boxes hold ~40; with cells of edge ≥ σ a
        // box spans ≤ 3.71σ + |V| τ* per axis, so ≤ 5 cells unless the
        // pair drifts by > 0.29σ during τ*) in one batch, without a test
        // per cell.
        // (not initialised: a 512-byte memset per hold, ~50 Ir)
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
        let b = &hold.scan_box;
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
                    self.scan_box_lists(i, t, batch, hull_reach_sq, found);
                    occupied = 0;
                }
            });
        }
        let flagged = latest > t;
        let rest = gathered(&firsts, occupied);
        self.scan_box_lists(i, t, rest, hull_reach_sq, found);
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
        found: &mut Candidate,
    ) {
        for &first in firsts {
            self.scan_free_list_for_composite(i, t, first, hull_reach_sq, found)
        }
    }

    /// Earliest conflict of first member `i` of a held pair, or of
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
        found: &mut Candidate,
    ) {
        let mut k = first;
        let items = &self.particles.items;
        let hold = &self.holds[i];
        let me = &items[i];
        let vi = me.velocity;
        let l = self.geometry.box_edge;
        let half_box = 0.5 * l;
        let window = hold.release - t;
        while k != NONE {
            let q = &items[k as usize];
            // members (i and its partner among them) are found as composites
            if self.held_with[k as usize] == NONE {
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
                let r = hold.offset - d;
                let b = r.dot(g);
                let c = r.length_squared() - hull_reach_sq;
                if (c > 0.0 && (b >= 0.0 || c > -2.0 * b * window))
                    || composite_time(r, g, hull_reach_sq) >= window
                {
                    k = q.next;
                    continue;
                }
                let own =
                    self.free_member_time(hold.bound - d, hold.offset - d, g, hold, hold.sign, t);
                let other = self.free_member_time(
                    hold.partner_bound - d,
                    hold.offset - d,
                    g,
                    hold,
                    -hold.sign,
                    t,
                );
                let dt = own.min(other);
                found.offer(dt, k);
            }
            k = q.next;
        }
    }

    /// Earliest touch of particle `i` (state at `t`; free, or a member
    /// seen as its bounding sphere) with the bounding spheres of the
    /// members in coarse cell `slot` of `grid` (image shifted by `shift`):
    /// centre distance = the sum of the two radii.
    #[inline(always)]
    fn scan_composites(
        &self,
        grid: &HoldGrid,
        i: usize,
        t: f64,
        slot: usize,
        shift: DVec3,
        found: &mut Candidate,
    ) {
        let mut k = grid.grid.head(slot);
        if k == NONE {
            return;
        }
        let items = &self.particles.items;
        let me = &items[i];
        let mine = &self.holds[i];
        let my_partner = self.held_with[i];
        let me_in = my_partner != NONE;
        let (offset, my_radius) = self.prediction_sphere(i);
        let origin = me.position - shift + offset;
        let vi = me.velocity;
        // the partner's sphere too when this first member scans for both
        let both = me_in && mine.coarse_scan == CoarseScan::FirstForBoth;
        let origin2 = me.position - shift + mine.partner_bound;
        while k != NONE {
            if k as usize != i && k != my_partner {
                let q = &items[k as usize];
                let theirs = &self.holds[k as usize];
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
                    found.offer(dt, k);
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
                found.offer(dt, k);
            }
            k = grid.next(k);
        }
    }

    /// Pair-event candidates of particle `i` (state at `t`) under a delayed
    /// rule, its release included when it is a member of a held pair;
    /// improves `found`.
    #[inline(always)]
    pub(in crate::engine::event_loop) fn delayed_candidates(
        &mut self,
        i: usize,
        t: f64,
        found: &mut Candidate,
    ) {
        // (a hold record is HOLD_BYTES long: read only for members)
        let member = self.held_with[i] != NONE;
        if let Some(grid) = self.hold_grid.as_mut() {
            let first = member && self.holds[i].sign < 0.0;
            let mut flags = if first { grid.take_flags() } else { Vec::new() };
            let box_shared = self.predict_with_hold_grid(i, t, &mut flags, found);
            if first && let Some(grid) = self.hold_grid.as_mut() {
                grid.put_flags(flags);
                // for both members (the second predicts after the first at
                // the start; a rescan finds the pair's own flags: shared)
                let p = self.held_with[i] as usize;
                self.holds[i].box_shared = box_shared;
                self.holds[p].box_shared = box_shared;
            }
        } else if !member {
            // (the occupied cells gathered first, in the same order; the
            // free particle's scan of a crossing, members out of line)
            let (mut met, before) = (false, *found);
            self.cells
                .for_occupied_neighbourhood(self.particles.items[i].cell, |first, shift| {
                    self.scan_list::<MEMBERS_REPORTED>(i, t, first, shift, found, &mut met)
                });
            if met {
                *found = self.free_with_members(i, t, None, before);
            }
        } else {
            self.cells
                .for_occupied_neighbourhood(self.particles.items[i].cell, |first, shift| {
                    self.scan_list_delayed(i, t, first, shift, found)
                });
        }
        // A member's release is its event unless a conflict comes first.
        if member {
            let release = self.holds[i].release;
            // (ties go to the release: `<=`, not `offer`)
            if release - t <= found.time {
                found.time = (release - t).max(0.0);
                found.partner = self.held_with[i];
            }
        }
    }

    /// The new pair-event candidates of particle `i` (state at `t`; free,
    /// or a member without a hold grid) that met the cells of `layer` on a
    /// crossing, under a delayed rule: the 9 newly adjacent cells and,
    /// when flagged, the members of the 27 coarse cells; improves `found`.
    #[inline(always)]
    pub(in crate::engine::event_loop) fn delayed_new_layer(
        &self,
        i: usize,
        t: f64,
        layer: &NewLayer,
        found: &mut Candidate,
    ) {
        let &NewLayer {
            cell: new_cell,
            coordinates: c,
            slot: new_slot,
            axis,
            sign,
        } = layer;
        if let Some(grid) = self.hold_grid.as_ref() {
            // A free particle: the new fine layer as under the constant
            // rule (free particles only), and the members if in reach.
            self.cells
                .for_new_layer_at(c, new_slot, axis, sign, |slot, shift| {
                    self.scan_cell_free(i, t, slot, shift, found)
                });
            if grid.near(new_slot, t) {
                // A member may have come within reach since the last
                // scan (reach flags, hold_grid.rs): the coarse cells
                // within a free sphere's reach (else all 27).
                if HoldGrid::free_reach_fits(self.cells.width, self.geometry.diameter) {
                    grid.for_free_reach(new_cell, |slot, shift| {
                        self.scan_composites(grid, i, t, slot, shift, found)
                    });
                } else {
                    grid.grid
                        .for_neighbourhood(HoldGrid::coarse_cell(new_cell), |slot, shift| {
                            self.scan_composites(grid, i, t, slot, shift, found)
                        });
                }
            }
        } else if self.held_with[i] == NONE {
            // A free particle: the scan inlined, in a loop of its own over
            // the interior's gathered heads (through the closure of
            // `for_occupied_new_layer_at` it is not inlined: BENCHMARKS.md,
            // "Tried and not kept"); members, rare, out of line.
            let (mut met, before) = (false, *found);
            if let Some((firsts, occupied)) =
                self.cells.interior_new_layer_heads(c, new_slot, axis, sign)
            {
                for &first in &firsts[..occupied] {
                    self.scan_list::<MEMBERS_REPORTED>(i, t, first, DVec3::ZERO, found, &mut met);
                }
            } else {
                self.cells
                    .for_occupied_new_layer_at(c, new_slot, axis, sign, |first, shift| {
                        self.scan_list::<MEMBERS_REPORTED>(i, t, first, shift, found, &mut met)
                    });
            }
            if met {
                // (a fresh copy of the layer here: a reference to the
                // caller's would keep it in memory on every crossing)
                let layer = NewLayer {
                    cell: new_cell,
                    coordinates: c,
                    slot: new_slot,
                    axis,
                    sign,
                };
                *found = self.free_with_members(i, t, Some(&layer), before);
            }
        } else {
            // A member (its bounding sphere): the scan, too large to
            // inline, is called for occupied cells only.
            self.cells
                .for_occupied_new_layer_at(c, new_slot, axis, sign, |first, shift| {
                    self.scan_list_delayed(i, t, first, shift, found)
                });
        }
    }
}
