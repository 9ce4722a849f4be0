//! Free flight: collision predictions, cell crossings and collisions
//! (every rule; under the constant rule, all the event loop does).

use glam::DVec3;

use super::{Engine, NO_PARTNER};
use crate::engine::cells::{lists, unpack};
use crate::engine::collision_rule::CollisionRule;
use crate::engine::observer::CollisionEvent;
use crate::engine::prediction::{Candidate, earlier, interval_exit_time, pair_collision_time};
use crate::engine::queue::Scheduler;
use crate::engine::state::NONE;

/// [`Engine::scan_list`]: no members of held pairs (the instantaneous rules).
pub(super) const MEMBERS_NONE: u8 = 0;
/// [`Engine::scan_list`]: members passed over (found through the hold grid).
pub(super) const MEMBERS_SKIPPED: u8 = 1;
/// [`Engine::scan_list`]: members passed over and reported (`members_met`):
/// the caller, a free particle `i` without a hold grid, rescans with
/// the members on their release arcs ([`Engine::free_with_members`]).
pub(super) const MEMBERS_REPORTED: u8 = 2;

/// The 9 cells a particle newly neighbours after a crossing: the entered
/// cell (packed, and its coordinates), its head-array index, the crossed
/// axis and the direction (±1).
pub(super) struct NewLayer {
    pub cell: u32,
    pub coordinates: [usize; 3],
    pub slot: usize,
    pub axis: usize,
    pub sign: isize,
}

impl<R: CollisionRule, Q: Scheduler> Engine<R, Q> {
    #[inline]
    pub(super) fn requeue(&mut self, i: usize) {
        let p = &self.predictions[i];
        self.queue.update(i, earlier(p.pair_time, p.crossing_time));
    }

    /// Absolute times at which particle `i` (updated at `t`) leaves its
    /// cell's slab along each axis; their minimum is the time it leaves
    /// its cell.
    #[inline]
    pub(super) fn exit_times(&self, i: usize, t: f64) -> [f64; 3] {
        let p = &self.particles.items[i];
        let c = unpack(p.cell);
        let (r, v) = (p.position, p.velocity);
        std::array::from_fn(|axis| {
            let (lower, upper) = self.cells.bounds(c[axis]);
            t + interval_exit_time(r[axis], v[axis], lower, upper)
        })
    }

    /// [`Self::scan_list`] of the cell at head-array index `slot`, for a
    /// free particle `i` when held pairs live in the hold grid: members are
    /// skipped (their conflicts with `i` are found through the hold grid,
    /// on their release arcs).
    #[inline(always)]
    pub(super) fn scan_cell_free(
        &self,
        i: usize,
        t: f64,
        slot: usize,
        shift: DVec3,
        found: &mut Candidate,
    ) {
        self.scan_list::<MEMBERS_SKIPPED>(i, t, self.cells.head(slot), shift, found, &mut false)
    }

    /// Earliest collision of particle `i` (updated at `t`) with the
    /// particles of the cell list that starts at particle `first`, whose
    /// image is shifted by `shift`; improves `found`. `MEMBERS` says what a
    /// member of a held pair in the list is: [`MEMBERS_NONE`] (the
    /// instantaneous rules have none), [`MEMBERS_SKIPPED`] (found through
    /// the hold grid, [`Self::scan_cell_free`]) or [`MEMBERS_REPORTED`] (no
    /// hold grid: `i` free, members passed over
    /// and `members_met` set; no call in the loop, which would make it
    /// reload the engine's fields at every cell: BENCHMARKS.md, "Tried and
    /// not kept").
    #[inline(always)]
    pub(super) fn scan_list<const MEMBERS: u8>(
        &self,
        i: usize,
        t: f64,
        first: u32,
        shift: DVec3,
        found: &mut Candidate,
        members_met: &mut bool,
    ) {
        let items = &self.particles.items;
        let me = &items[i];
        // the centre particle seen from the neighbour cell's image
        let (origin, vi) = (me.position - shift, me.velocity);
        let mut k = first;
        while k != NONE {
            // SAFETY: cell lists only hold particle indices < items.len().
            let q = unsafe { items.get_unchecked(k as usize) };
            // Under the constant rule (no members to skip) `i` itself is
            // not excluded: a full prediction runs with `i` updated at `t`,
            // so its own term is r = 0, b = 0, "receding", +∞, which never
            // beats `found` (and the 9-cell layer of a crossing never holds
            // `i`): one coin-flip branch per candidate less, same result.
            let candidate = match MEMBERS {
                MEMBERS_SKIPPED => k as usize != i && self.held_with[k as usize] == NONE,
                MEMBERS_REPORTED => k as usize != i,
                _ => true,
            };
            if candidate {
                let r = q.position + q.velocity * (t - q.time) - origin;
                let g = q.velocity - vi;
                let mut dt = pair_collision_time(r, g, self.sigma_sq);
                if MEMBERS == MEMBERS_REPORTED {
                    let member = self.held_with[k as usize] != NONE;
                    *members_met |= member;
                    dt = if member { f64::INFINITY } else { dt };
                }
                found.offer(dt, k);
            }
            k = q.next;
        }
    }

    /// Full prediction for particle `i`, whose state is at `t`.
    pub(super) fn predict(&mut self, i: usize, t: f64) {
        debug_assert!(R::DELAYED || self.particles.items[i].time == t);
        let mut found = Candidate::NONE;
        if R::DELAYED {
            self.delayed_candidates(i, t, &mut found);
        } else {
            self.cells
                .for_occupied_neighbourhood(self.particles.items[i].cell, |first, shift| {
                    self.scan_list::<MEMBERS_NONE>(i, t, first, shift, &mut found, &mut false)
                });
        }
        // (without a branch: whether a partner was found is a coin flip)
        let has_partner = found.partner != NO_PARTNER;
        let counter_of = std::hint::select_unpredictable(has_partner, found.partner as usize, i);
        let partner_collisions = std::hint::select_unpredictable(
            has_partner,
            self.predictions[counter_of].collisions,
            0,
        );
        let exits = self.exit_times(i, t);
        let p = &mut self.predictions[i];
        p.pair_time = t + found.time;
        p.partner = found.partner;
        p.partner_collisions = partner_collisions;
        p.set_exits(exits);
    }

    /// Particle `i` leaves its cell at `t`.
    pub(super) fn cross(&mut self, i: usize, t: f64) {
        self.counters.crossings += 1;
        let box_edge = self.geometry.box_edge;
        let p = &mut self.particles.items[i];
        p.advance(t);
        let old_cell = p.cell;
        let mut c = unpack(old_cell);
        // (arrays: indexing a DVec3 by a run-time axis is a three-way
        // branch on the axis, a coin flip)
        let (r, v) = (p.position.to_array(), p.velocity.to_array());
        // The stored exit times (every change of a particle's motion or
        // cell re-predicts them): the crossed axis is the first whose exit
        // time is the crossing time (the event being run).
        let mut exits = self.predictions[i].exits;
        // (the same choice as "x if it is the earliest, else y if not
        // later than z, else z", as arithmetic: which axis is crossed is
        // unpredictable, and so is the direction)
        let not_x = 1 - (exits[0] <= earlier(exits[1], exits[2])) as usize;
        let axis = not_x * (2 - (exits[1] <= exits[2]) as usize);
        let n = self.cells.per_axis;
        let up = v[axis] > 0.0;
        let sign: isize = 2 * up as isize - 1;
        let mut position = r;
        // head-array indices of the old and the new cell, from the
        // coordinates at hand (not unpacked again by the list operations)
        let old_slot = c[0] + n * (c[1] + n * c[2]);
        let stride = [1, n, n * n][axis];
        let moved = c[axis] as isize + sign;
        // wrapping through a face is rare: these branches are predictable
        let new_slot;
        if moved == n as isize {
            c[axis] = 0;
            position[axis] -= box_edge;
            new_slot = old_slot - (n - 1) * stride;
        } else if moved < 0 {
            c[axis] = n - 1;
            position[axis] += box_edge;
            new_slot = old_slot + (n - 1) * stride;
        } else {
            c[axis] = moved as usize;
            new_slot = (old_slot as isize + sign * stride as isize) as usize;
        }
        lists::remove_at(&mut self.cells, &mut self.particles, i, old_slot);
        let p = &mut self.particles.items[i];
        p.position = DVec3::from_array(position);
        p.cell = crate::engine::cells::pack(c);
        let new_cell = p.cell;
        lists::insert_at(&mut self.cells, &mut self.particles, i, new_slot);
        if R::DELAYED && self.held_with[i] != NONE && self.hold_grid.is_some() {
            self.cross_member(i, old_cell, new_cell, t);
            return;
        }

        let old = self.predictions[i];
        // The old prediction holds if it had no partner (nothing within
        // reach) or its partner has not collided since.
        let candidate_valid = old.partner == NO_PARTNER
            || self.predictions[old.partner as usize].collisions == old.partner_collisions;
        if candidate_valid {
            // The old candidate still holds; only the newly adjacent layer
            // of 9 cells can offer an earlier collision.
            let mut found = Candidate::NONE;
            if R::DELAYED {
                let layer = NewLayer {
                    cell: new_cell,
                    coordinates: c,
                    slot: new_slot,
                    axis,
                    sign,
                };
                self.delayed_new_layer(i, t, &layer, &mut found);
            } else {
                self.cells
                    .for_new_layer_at(c, new_slot, axis, sign, |slot, shift| {
                        self.scan_list::<MEMBERS_NONE>(
                            i,
                            t,
                            self.cells.head(slot),
                            shift,
                            &mut found,
                            &mut false,
                        )
                    });
            }
            if t + found.time < old.pair_time {
                self.predictions[i].pair_time = t + found.time;
                self.predictions[i].partner = found.partner;
                self.predictions[i].partner_collisions =
                    self.predictions[found.partner as usize].collisions;
            }
            // Only the crossed axis has new bounds; the other two exit
            // times are unchanged (same velocity and bounds; absolute).
            let (lower, upper) = self.cells.bounds(c[axis]);
            exits[axis] = t + interval_exit_time(position[axis], v[axis], lower, upper);
            self.predictions[i].set_exits(exits);
        } else {
            self.predict(i, t);
        }
        self.requeue(i);
    }

    /// [`PairEvent::Collision`](crate::engine::PairEvent::Collision): particles `i` and `j` collide at `t`
    /// under an instantaneous rule.
    pub(super) fn collide(&mut self, i: usize, j: usize, t: f64) {
        let items = &mut self.particles.items;
        items[i].advance(t);
        items[j].advance(t);
        let shift = self.cells.adjacent_shift(items[i].cell, items[j].cell);
        let r = items[j].position + shift - items[i].position;
        let distance = r.length();
        let normal = r / distance;
        let (vi, vj) = (items[i].velocity, items[j].velocity);
        let g = vj - vi;
        let normal_speed = -g.dot(normal);
        let (restitution, tc_elastic) = self.rule.restitution(i, j, t, normal_speed);
        // g' = g − (1 + ε)(g·n) n; equal masses share the change equally.
        let dv: DVec3 = normal * (0.5 * (1.0 + restitution) * normal_speed);
        let (vi_out, vj_out) = (vi - dv, vj + dv);
        items[i].velocity = vi_out;
        items[j].velocity = vj_out;
        self.velocity_sums.replace_pair([vi, vj], [vi_out, vj_out]);
        let mass = self.geometry.mass;
        let counters = &mut self.counters;
        counters.collisions += 1;
        let energy_lost =
            0.25 * mass * (1.0 - restitution * restitution) * normal_speed * normal_speed;
        counters.energy_dissipated += energy_lost;
        counters.virial += mass * distance * 0.5 * (1.0 + restitution) * normal_speed;
        counters.tc_collisions += tc_elastic as u64;
        let g_sq = g.length_squared();
        let e_sq = if g_sq > 0.0 {
            (1.0 - normal_speed * normal_speed / g_sq).max(0.0)
        } else {
            0.0
        };
        let bin = ((e_sq.sqrt() * 20.0) as usize).min(19);
        counters.eccentricity_histogram[bin] += 1;
        if let Some(log) = self.collision_log.as_mut() {
            log.push((t, i as u32, j as u32));
        }
        if let Some(watcher) = self.collision_watcher.as_mut()
            && watcher.offer()
        {
            watcher.record(&CollisionEvent {
                time: t,
                eccentricity: e_sq.sqrt(),
                impact_speed: g_sq.sqrt(),
                restitution,
                tc_elastic,
                energy_lost,
            });
        }
        self.after_pair_event(i, j, t);
    }

    /// After a collision or a hold's start of `i` and `j` at `t`: their
    /// collision counters move on (so queued events of theirs go stale), the
    /// event-storm window counts them, and both are re-predicted and queued.
    #[inline(always)]
    pub(super) fn after_pair_event(&mut self, i: usize, j: usize, t: f64) {
        for k in [i, j] {
            self.predictions[k].collisions = self.predictions[k].collisions.wrapping_add(1);
        }
        self.watch_storm(i, t);
        self.watch_storm(j, t);
        self.predict(i, t);
        self.predict(j, t);
        self.requeue(i);
        self.requeue(j);
    }
}
