//! Held pairs under a delayed (geometric) rule (docs/geometric-rule.md):
//! two free spheres that touch are held for τ* as a rigid pair moving with
//! their centre of mass, then released on their outgoing lines, or earlier
//! when a third sphere touches one of them (a conflict).
//!
//! - `hold.rs`: the record of a held pair (one copy per member), its
//!   members' bounding spheres and the pair's box of cells;
//! - `scan.rs`: candidate scans with held pairs: members as bounding
//!   spheres, the first member's box scan, the hold grid's coarse cells;
//! - `events.rs`: what happens at a hold's start, a conflict and a release
//!   (the event loop tells which, `Engine::pair_event`), and when a member
//!   crosses a cell.

mod events;
mod hold;
mod scan;

use glam::DVec3;

use super::{Engine, SystemGeometry, check_geometry};
use crate::engine::collision_rule::CollisionRule;
use crate::engine::hold_grid::HoldGrid;
use crate::engine::queue::Scheduler;
use crate::engine::state::NONE;
pub use hold::member_bound;
pub(super) use hold::{Hold, NO_HOLD};

/// Cell edge over σ above which a delayed rule needs no hold grid.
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
/// it, the cells keep edge ≥ σ and held pairs are found through a
/// [`HoldGrid`] (cells per axis a multiple of 3, at least 9).
pub const DELAYED_CELL_EDGE: f64 = 2.5;

/// Cells per axis for a delayed rule: the fine cells of edge ≥ σ (rounded
/// down to a multiple of 3 for the hold grid) when there are at least 9,
/// else cells of edge ≥ [`DELAYED_CELL_EDGE`] σ without a hold grid.
pub(super) fn delayed_cells_per_axis(geometry: &SystemGeometry, n: usize) -> crate::Result<usize> {
    let fine = check_geometry(geometry, n)?;
    let width = geometry.box_edge / fine as f64;
    if width >= DELAYED_CELL_EDGE * geometry.diameter {
        return Ok(fine);
    }
    let split = fine - fine % crate::engine::hold_grid::BLOCK;
    if HoldGrid::fits(split) {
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
    /// Where member `i` of a held pair stands at `t` (its state at
    /// `t`) on its release arc (docs/geometric-rule.md; where a conflict at `t` would
    /// release it), minus its rigidly moved position, m; zero when free.
    pub(super) fn arc_displacement(&self, i: usize, t: f64) -> DVec3 {
        let c = &self.holds[i];
        if self.held_with[i] == NONE || c.release <= c.start {
            return DVec3::ZERO;
        }
        let fraction = ((t - c.start) / (c.release - c.start)).clamp(0.0, 1.0);
        let (sin, cos) = (c.rotation() * fraction).sin_cos();
        let n = c.n0 * cos + c.t0 * sin;
        c.sign * 0.5 * self.geometry.diameter * (n - c.n0)
    }

    /// [`Self::min_separation`] for delayed rules, from `positions` (every
    /// particle's at one time t, m, members of held pairs at their
    /// places on the release arc, [`Self::arc_displacement`]: at most σ
    /// from their rigid positions, so a member's partners within σ are
    /// within 3σ of its rigid position, in the cells around it).
    pub(super) fn min_separation_delayed(&self, positions: &[DVec3]) -> f64 {
        let items = &self.particles.items;
        let held = |k: usize| self.held_with[k] != NONE;
        let sigma = self.geometry.diameter;
        let radius = (3.0 * sigma / self.cells.width).ceil() as usize;
        let whole_box = 2 * radius + 1 > self.cells.per_axis;
        let mut min_sq = f64::INFINITY;
        for (i, p) in items.iter().enumerate() {
            let here = positions[i];
            if !held(i) {
                self.cells.for_neighbourhood(p.cell, |slot, shift| {
                    let mut k = self.cells.head(slot);
                    while k != NONE {
                        if (k as usize) > i && !held(k as usize) {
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
                if k != i && (k > i || !held(k)) {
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
}
