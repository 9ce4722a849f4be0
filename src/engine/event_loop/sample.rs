//! Samples and frames: snapshots of the state at a time, handed to
//! observers without changing the particle state.

use std::time::Instant;

use glam::DVec3;

use super::Engine;
use crate::engine::collision_rule::CollisionRule;
use crate::engine::observer::{Observer, Snapshot};
use crate::engine::queue::Scheduler;
use crate::engine::state::NONE;
use crate::observe::{VelocitySums, measure};

impl<R: CollisionRule, Q: Scheduler> Engine<R, Q> {
    /// Hand observers a snapshot of the state at `t` (≥ every particle's
    /// own time; nothing to do without observers), without changing the
    /// particle state: positions are computed at `t`, so the number of
    /// samples does not change the run. The sample is full (particle
    /// arrays, `min_separation`, moments from scratch, the running sums
    /// rebuilt) when `edge` (the last sample of a run, or one where it
    /// stops early) or
    /// when an observer wants the particles, else light (O(1): the running
    /// sums' moments, no arrays; see [`Snapshot`]). Returns the wall-clock
    /// seconds it took. The arrays (48 bytes per particle) are kept
    /// between samples and frames.
    #[inline(never)]
    pub(super) fn sample(
        &mut self,
        t: f64,
        observers: &mut [&mut dyn Observer],
        edge: bool,
    ) -> crate::Result<f64> {
        let start = Instant::now();
        self.now = t;
        if observers.is_empty() {
            return Ok(start.elapsed().as_secs_f64());
        }
        let n = self.particles.len();
        let running = self.moments();
        let full = edge || observers.iter().any(|o| o.wants_particles());
        if !full {
            let snapshot = Snapshot {
                time: t,
                full: false,
                particles: n,
                positions: &[],
                velocities: &[],
                moments: running,
                running_moments: running,
                mass: self.geometry.mass,
                diameter: self.geometry.diameter,
                box_edge: self.geometry.box_edge,
                counters: &self.counters,
                min_separation: f64::NAN,
            };
            for observer in observers.iter_mut() {
                observer.observe(&snapshot)?;
            }
            return Ok(start.elapsed().as_secs_f64());
        }
        let (mut positions, mut velocities) = std::mem::take(&mut self.frame_scratch);
        self.positions_into(t, &mut positions);
        self.booked_velocities_into(&mut velocities);
        let moments = measure(&velocities, self.geometry.mass);
        *self.velocity_sums = VelocitySums::from_velocities(&velocities);
        self.sums_state = (t, self.counters.events);
        let min_separation = self.min_separation_at(&positions);
        let snapshot = Snapshot {
            time: t,
            full: true,
            particles: n,
            positions: &positions,
            velocities: &velocities,
            moments,
            running_moments: running,
            mass: self.geometry.mass,
            diameter: self.geometry.diameter,
            box_edge: self.geometry.box_edge,
            counters: &self.counters,
            min_separation,
        };
        let observed = observers.iter_mut().try_for_each(|o| o.observe(&snapshot));
        self.frame_scratch = (positions, velocities);
        observed?;
        Ok(start.elapsed().as_secs_f64())
    }

    /// Positions at `t` (≥ every particle's own time, m; not wrapped) into
    /// `out` (cleared first), computed without changing the particle
    /// state; members of held pairs on their release arcs.
    pub(super) fn positions_into(&self, t: f64, out: &mut Vec<DVec3>) {
        let items = &self.particles.items;
        out.clear();
        if R::DELAYED {
            out.extend(
                items
                    .iter()
                    .enumerate()
                    .map(|(i, p)| p.position_at(t) + self.arc_displacement(i, t)),
            );
        } else {
            out.extend(items.iter().map(|p| p.position_at(t)));
        }
    }

    /// Hand frame observers the positions at `t` (≥ every particle's own
    /// time), computed without changing the particle state. Returns the
    /// wall-clock seconds it took.
    #[inline(never)]
    pub(super) fn frame(
        &mut self,
        t: f64,
        observers: &mut [&mut dyn Observer],
    ) -> crate::Result<f64> {
        let start = Instant::now();
        if observers.is_empty() {
            return Ok(start.elapsed().as_secs_f64());
        }
        let (mut positions, mut velocities) = std::mem::take(&mut self.frame_scratch);
        self.positions_into(t, &mut positions);
        velocities.clear();
        velocities.extend(self.particles.items.iter().map(|p| p.velocity));
        let running = self.moments();
        let snapshot = Snapshot {
            time: t,
            full: true,
            particles: self.particles.len(),
            positions: &positions,
            velocities: &velocities,
            moments: running,
            running_moments: running,
            mass: self.geometry.mass,
            diameter: self.geometry.diameter,
            box_edge: self.geometry.box_edge,
            counters: &self.counters,
            min_separation: f64::NAN,
        };
        let observed = observers.iter_mut().try_for_each(|o| o.observe(&snapshot));
        self.frame_scratch = (positions, velocities);
        observed?;
        Ok(start.elapsed().as_secs_f64())
    }

    /// Smallest pair distance over σ, from `positions` (every particle's
    /// at one time, [`Engine::positions_into`]); +∞ for N < 2.
    fn min_separation_at(&self, positions: &[DVec3]) -> f64 {
        if R::DELAYED {
            self.min_separation_delayed(positions)
        } else {
            self.min_separation(positions)
        }
    }

    /// Smallest pair distance over σ (constant and central rules), from
    /// `positions` (every particle's at one time, m), +∞ for N < 2. The
    /// cell lists hold each particle in the cell it is in at any time
    /// before its next event.
    fn min_separation(&self, positions: &[DVec3]) -> f64 {
        let items = &self.particles.items;
        let mut min_sq = f64::INFINITY;
        for (i, p) in items.iter().enumerate() {
            let here = positions[i];
            self.cells.for_neighbourhood(p.cell, |slot, shift| {
                let mut k = self.cells.head(slot);
                while k != NONE {
                    if (k as usize) > i {
                        min_sq =
                            min_sq.min((positions[k as usize] + shift - here).length_squared());
                    }
                    k = items[k as usize].next;
                }
            });
        }
        min_sq.sqrt() / self.geometry.diameter
    }
}
