//! The events of held pairs: a hold's start, a conflict, a release, and a
//! member's cell crossing.

use glam::DVec3;

use super::hold::{CoarseScan, Hold, NO_HOLD, member_bound, pair_box};
use crate::engine::cells::lists;
use crate::engine::collision_rule::CollisionRule;
use crate::engine::event_loop::{Engine, wrap};
use crate::engine::hold_grid::HoldGrid;
use crate::engine::observer::CollisionEvent;
use crate::engine::queue::Scheduler;
use crate::engine::state::NONE;

/// Why a held pair is released.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Release {
    /// At the end of its hold, t0 + τ*, along n* (the rule's outcome).
    Planned,
    /// Early, when a third sphere touched a member (a conflict).
    Conflict,
}

impl<R: CollisionRule, Q: Scheduler> Engine<R, Q> {
    /// [`PairEvent::Release`](crate::engine::PairEvent::Release): the planned release of the held pair of `i`
    /// and `j` at `t`; both re-predict.
    pub(in crate::engine::event_loop) fn release_pair(&mut self, i: usize, j: usize, t: f64) {
        self.release(i, t, Release::Planned);
        for k in [i, j] {
            self.predict(k, t);
            self.requeue(k);
        }
    }

    /// [`PairEvent::Conflict`](crate::engine::PairEvent::Conflict): `i` and `j` touch at `t` while one or both
    /// are members of held pairs (not of the same one). The held pair(s)
    /// are released at once; a free third particle goes on unchanged.
    /// When that is `j` (the partner of `i`'s event), its trajectory did
    /// not change, so its own prediction still holds (or goes stale, as
    /// the released pair moved on): it is not re-predicted; the released
    /// members predict against it.
    pub(in crate::engine::event_loop) fn conflict(&mut self, i: usize, j: usize, t: f64) {
        let pi = self.held_with[i];
        let pj = self.held_with[j];
        self.counters.conflicts += 1;
        let mut touched = [
            i,
            if pj == NONE { usize::MAX } else { j },
            usize::MAX,
            usize::MAX,
        ];
        if pi != NONE {
            self.release(i, t, Release::Conflict);
            touched[2] = pi as usize;
        }
        if pj != NONE {
            self.release(j, t, Release::Conflict);
            touched[3] = pj as usize;
        }
        for k in touched {
            if k != usize::MAX {
                self.particles.items[k].advance(t);
                self.predict(k, t);
                self.requeue(k);
            }
        }
    }

    /// [`PairEvent::Hold`](crate::engine::PairEvent::Hold): free particles `i` and `j` touch at `t` and are
    /// held, a rigid pair moving with their centre-of-mass velocity, until
    /// t + τ* (the rule's outcome, [`CollisionRule::delayed_outcome`]).
    pub(in crate::engine::event_loop) fn start_hold(&mut self, i: usize, j: usize, t: f64) {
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
        let out = self.rule.delayed_outcome(e, v);
        let g_out = (n0 * out.velocity[0] + t0 * out.velocity[1]) * v;
        let centre_velocity = 0.5 * (vi + vj);
        let common = Hold {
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
            ..NO_HOLD
        };
        // Release positions: c ∓ (σ/2) n(f) (equal masses, see `release`);
        // n* = n(φ*) from the rule's unit release normal (not through φ*:
        // a sin_cos less per hold).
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
        let coarse_scan = if self.hold_grid.is_some() && reach + 3.0 * half <= 3.0 * width {
            CoarseScan::FirstForBoth
        } else {
            CoarseScan::EachMember
        };
        // The pair's box (see `Hold::scan_box`), in cells of the first
        // member's image.
        let scan_box = pair_box(
            items[i].position,
            [(own_i, radius_i), (partner_of_i, radius_j)],
            centre_velocity * out.release_time,
            half,
            &self.cells,
        );
        self.holds[i] = Hold {
            sign: -1.0,
            offset: offset_i,
            bound: own_i,
            bound_radius: radius_i,
            partner_bound: partner_of_i,
            partner_bound_radius: radius_j,
            coarse_scan,
            scan_box,
            incoming: vi,
            ..common
        };
        self.holds[j] = Hold {
            sign: 1.0,
            offset: offset_j,
            bound: own_j,
            bound_radius: radius_j,
            partner_bound: -distance * n0 + own_i,
            partner_bound_radius: radius_i,
            coarse_scan,
            scan_box,
            incoming: vj,
            ..common
        };
        self.held_with[i] = j as u32;
        self.held_with[j] = i as u32;
        items[i].velocity = centre_velocity;
        items[j].velocity = centre_velocity;
        let (cell_i, cell_j) = (items[i].cell, items[j].cell);
        if let Some(grid) = self.hold_grid.as_mut() {
            // both members, each its own bounding sphere (see predict_with_hold_grid)
            grid.insert(i, cell_i);
            grid.insert(j, cell_j);
            // (the first member's prediction flags the box, see
            // predict_with_hold_grid)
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

    /// Release the held pair of member `i` at `t`, around the untouched
    /// centre of mass, with g*, at separation σ along n* ([`Release::Planned`])
    /// or, after a conflict, along the axis turned by the elapsed fraction
    /// of φ*, with the normal part of g* mirrored if it would approach along
    /// that axis (|g*|, momentum and pair angular momentum unchanged).
    /// Books the energy change. The caller re-predicts.
    fn release(&mut self, i: usize, t: f64, cause: Release) {
        let p = self.held_with[i] as usize;
        let (first, second) = if self.holds[i].sign < 0.0 {
            (i, p)
        } else {
            (p, i)
        };
        // (the fields needed, not a copy of the whole record)
        let Hold {
            start,
            release,
            n0,
            t0,
            release_normal: [cos, sin],
            g_in,
            g_out,
            ..
        } = self.holds[first];
        // the release axis n and the outgoing relative velocity g
        let (n, g) = match cause {
            Release::Planned => (n0 * cos + t0 * sin, g_out),
            Release::Conflict => {
                let fraction = if release > start {
                    ((t - start) / (release - start)).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                let (sin, cos) = (self.holds[first].rotation() * fraction).sin_cos();
                let n = n0 * cos + t0 * sin;
                let gn = g_out.dot(n);
                (
                    n,
                    if gn < 0.0 {
                        g_out - 2.0 * gn * n
                    } else {
                        g_out
                    },
                )
            }
        };
        let half = 0.5 * self.geometry.diameter;
        let box_edge = self.geometry.box_edge;
        // the booked velocities change from the incoming to the outgoing
        let incoming = [self.holds[first].incoming, self.holds[second].incoming];
        let mut outgoing = [DVec3::ZERO; 2];
        for (side, (k, sign)) in [(first, -1.0), (second, 1.0)].into_iter().enumerate() {
            let offset = self.holds[k].offset;
            let item = &mut self.particles.items[k];
            item.advance(t);
            let centre_velocity = item.velocity;
            let r = item.position + offset + sign * half * n;
            item.velocity = centre_velocity + sign * 0.5 * g;
            outgoing[side] = item.velocity;
            let old_cell = item.cell;
            if let Some(grid) = self.hold_grid.as_mut() {
                // (the box's reach flags lapse by themselves at the planned
                // release, hold_grid.rs)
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
            // every reader of a hold record asks `held_with` first
            self.held_with[k] = NONE;
            self.predictions[k].collisions = self.predictions[k].collisions.wrapping_add(1);
        }
        self.velocity_sums.replace_pair(incoming, outgoing);
        let mass = self.geometry.mass;
        let counters = &mut self.counters;
        counters.energy_dissipated += 0.25 * mass * (g_in.length_squared() - g.length_squared());
        counters.virial += 0.5 * mass * self.geometry.diameter * n0.dot(g - g_in);
    }

    /// Member `i` of a held pair (pairs in the hold grid) has
    /// moved at `t` from fine cell `old_cell` into `new_cell`: move it in
    /// the hold grid. Its box and the reach flags hold for the whole
    /// hold, so only a new coarse cell (other pairs' members in reach,
    /// see `predict_with_hold_grid`) calls for a new prediction.
    #[inline(never)]
    pub(in crate::engine::event_loop) fn cross_member(
        &mut self,
        i: usize,
        old_cell: u32,
        new_cell: u32,
        t: f64,
    ) {
        let coarse_changed = HoldGrid::coarse_cell(old_cell) != HoldGrid::coarse_cell(new_cell);
        let Some(grid) = self.hold_grid.as_mut() else {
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
}
