//! The hold grid of a delayed (geometric) rule: a coarse cell grid that
//! holds only the members of held pairs, so that everyone else keeps
//! the fine cells of edge ≥ σ (docs/geometric-rule.md, docs/engine.md).
//!
//! Reach: each member of a held pair is bounded by its own sphere
//! (`event_loop::member_bound`: centre ≤ σ/2 from the member, radius ≤ σ
//! for equal masses); a free sphere touches it at most 2σ from the member,
//! and two members' spheres touch with the members at most 3σ apart. A
//! coarse cell is a block of 3 × 3 × 3 fine cells (edge ≥ 3σ) and both
//! members are in it, so a member within reach of a particle is always in
//! one of the 27 coarse cells around the particle's own, and a particle
//! changes coarse cell only when it crosses a fine cell (where the engine
//! updates the lists, and a member re-predicts).
//!
//! Reach flags: each fine cell keeps the latest release time of the held
//! pairs whose box (the cells where a free sphere can touch either
//! member's bounding sphere during the whole hold,
//! `event_loop::delayed::Hold::scan_box`) contains it (an f64: exact, so the
//! members released at that time do not see their own box flagged; an f32
//! rounded up did, and cost each a needless coarse scan). A
//! free particle in a cell whose time has passed cannot touch a member
//! while there and skips the coarse scan; one that crosses into a flagged
//! cell scans the coarse cells again (a pair may have started since its
//! last scan). The first member of a pair flags its box while it scans it
//! for free particles at the hold's start (a later rescan at a coarse
//! cell change flags the same cells with the same time again). A flag is
//! never cleared: it lapses at the pair's planned release, so after a
//! conflict (an earlier release) it merely costs free particles there a
//! needless coarse scan until then; members re-predict only when they
//! change coarse cell.

use glam::DVec3;

#[cfg(test)]
use super::cells::for_box;
use super::cells::{CellGrid, pack, unpack};
use super::state::NONE;

/// Flag the fine cell at slot `slot` of the reach flags `flags`
/// ([`HoldGrid::take_flags`]) as within reach of a held pair
/// until `until` (its release time, s); returns the flag it had (s).
#[inline(always)]
pub fn flag(flags: &mut [f64], slot: usize, until: f64) -> f64 {
    let cell = flags[slot];
    // (a select and a store, no branch: flags are never NaN)
    flags[slot] = if cell > until { cell } else { until };
    cell
}

/// Fine cells per coarse cell along each axis.
pub const BLOCK: usize = 3;

/// Coarse grid with its own lists of members of held pairs.
pub struct HoldGrid {
    /// the coarse cells (`per_axis` = fine cells per axis / [`BLOCK`]).
    pub grid: CellGrid,
    next: Vec<u32>,
    prev: Vec<u32>,
    /// per fine cell (by slot): the time (s) until which some pair's box
    /// holds the cell (see the module doc); 0 = never. Lent out to the
    /// first member's scan by [`Self::take_flags`].
    near: Vec<f64>,
}

impl HoldGrid {
    /// An empty hold grid over a fine grid of `fine_per_axis` cells per
    /// axis (a multiple of [`BLOCK`], at least 3 blocks) for `n` particles.
    pub fn new(box_edge: f64, fine_per_axis: usize, n: usize) -> Self {
        debug_assert!(Self::fits(fine_per_axis));
        HoldGrid {
            grid: CellGrid::new(box_edge, fine_per_axis / BLOCK),
            next: vec![NONE; n],
            prev: vec![NONE; n],
            near: vec![0.0; fine_per_axis.pow(3)],
        }
    }

    /// Whether the fine cell at slot `slot` lies, at time `t` (s), in the
    /// box of a pair that may still be held (see the module doc).
    #[inline(always)]
    pub fn near(&self, slot: usize, t: f64) -> bool {
        self.near[slot] > t
    }

    /// The reach flags, lent out (to the first member's box scan, which
    /// flags while it scans, see [`flag`]); [`Self::near`] must not be
    /// asked until they are back ([`Self::put_flags`]).
    #[inline(always)]
    pub fn take_flags(&mut self) -> Vec<f64> {
        std::mem::take(&mut self.near)
    }

    /// Return the reach flags lent out by [`Self::take_flags`].
    #[inline(always)]
    pub fn put_flags(&mut self, flags: Vec<f64>) {
        self.near = flags;
    }

    /// Call `visit(slot, shift)` (coarse slot, image shift as in
    /// [`CellGrid::for_neighbourhood`]) for the coarse cells that can hold
    /// a member which a free particle in fine cell `fine` touches while it
    /// is in that cell, before the member changes coarse cell: those that
    /// meet the fine cells within 2 of `fine` along each axis (2 or 3
    /// coarse cells per axis, 12.7 of the 27 on average).
    ///
    /// Why 2: a free sphere touching a member's bounding sphere has its
    /// centre at most 2σ from the member (equal masses; 1.707σ unless
    /// |φ*| > π/2, `event_loop::DELAYED_CELL_EDGE`), i.e. at most 2 fine
    /// cells away when the cells have edge > σ (`free_reach_fits`;
    /// else the caller scans all 27). A member that later changes coarse
    /// cell re-predicts its pair against the free particles of its box
    /// (`Engine::cross_member`), and a free particle that
    /// enters another flagged fine cell scans again.
    #[inline(always)]
    pub fn for_free_reach(&self, fine: u32, mut visit: impl FnMut(usize, DVec3)) {
        let c = unpack(fine);
        let axis = |k: usize| {
            let coarse = c[k] / BLOCK;
            // coarse offsets of fine cells c − 2 and c + 2
            let (lo, count) = match c[k] % BLOCK {
                0 => (-1, 2),
                1 => (-1, 3),
                _ => (0, 2),
            };
            let mut out = [(0usize, 0.0f64); 3];
            for (m, o) in out.iter_mut().enumerate().take(count) {
                *o = self.grid.axis_neighbour(coarse, lo + m as isize);
            }
            (out, count)
        };
        let (xs, nx) = axis(0);
        let (ys, ny) = axis(1);
        let (zs, nz) = axis(2);
        let n = self.grid.per_axis;
        for &(z, sz) in &zs[..nz] {
            for &(y, sy) in &ys[..ny] {
                let row = n * (y + n * z);
                for &(x, sx) in &xs[..nx] {
                    visit(row + x, DVec3::new(sx, sy, sz));
                }
            }
        }
    }

    /// Whether [`Self::for_free_reach`] holds for fine cells of edge
    /// `width` and spheres of diameter `diameter` (m): edge > σ, with a
    /// relative margin of 10⁻⁹ for rounding.
    pub fn free_reach_fits(width: f64, diameter: f64) -> bool {
        width > diameter * (1.0 + 1e-9)
    }

    /// Whether a fine grid of `fine_per_axis` cells per axis can carry a
    /// hold grid.
    pub fn fits(fine_per_axis: usize) -> bool {
        fine_per_axis.is_multiple_of(BLOCK) && fine_per_axis >= 3 * BLOCK
    }

    /// Packed coarse cell of a packed fine cell.
    #[inline(always)]
    pub fn coarse_cell(fine: u32) -> u32 {
        let [x, y, z] = unpack(fine);
        pack([x / BLOCK, y / BLOCK, z / BLOCK])
    }

    /// Next member in the same coarse cell, or [`NONE`].
    #[inline(always)]
    pub fn next(&self, k: u32) -> u32 {
        self.next[k as usize]
    }

    /// Put member `i`, which sits in fine cell `fine`, into its coarse list.
    pub fn insert(&mut self, i: usize, fine: u32) {
        let slot = self.grid.slot(Self::coarse_cell(fine));
        let first = self.grid.head(slot);
        self.next[i] = first;
        self.prev[i] = NONE;
        if first != NONE {
            self.prev[first as usize] = i as u32;
        }
        self.grid.set_head(slot, i as u32);
    }

    /// Take member `i`, which sits in fine cell `fine`, out of its list.
    pub fn remove(&mut self, i: usize, fine: u32) {
        let slot = self.grid.slot(Self::coarse_cell(fine));
        let (p, n) = (self.prev[i], self.next[i]);
        if p == NONE {
            self.grid.set_head(slot, n);
        } else {
            self.next[p as usize] = n;
        }
        if n != NONE {
            self.prev[n as usize] = p;
        }
        self.next[i] = NONE;
        self.prev[i] = NONE;
    }

    /// Bytes of this grid (heads, links and reach flags).
    pub fn bytes(&self) -> usize {
        self.grid.bytes()
            + 4 * (self.next.capacity() + self.prev.capacity())
            + 8 * self.near.capacity()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_follow_inserts_and_removals() {
        // Reference: the members put in minus those taken out, per cell.
        let mut g = HoldGrid::new(9.0, 9, 6);
        let a = pack([0, 0, 0]);
        let b = pack([2, 1, 0]); // same coarse cell (0, 0, 0)
        let c = pack([3, 0, 8]); // coarse cell (1, 0, 2)
        g.insert(0, a);
        g.insert(1, b);
        g.insert(2, c);
        g.insert(3, a);
        g.remove(1, b);
        let collect = |g: &HoldGrid, fine: u32| {
            let mut k = g.grid.head(g.grid.slot(HoldGrid::coarse_cell(fine)));
            let mut seen = Vec::new();
            while k != NONE {
                seen.push(k);
                k = g.next(k);
            }
            seen.sort();
            seen
        };
        assert_eq!(collect(&g, a), vec![0, 3]);
        assert_eq!(collect(&g, c), vec![2]);
        g.remove(0, a);
        g.remove(3, a);
        assert!(collect(&g, a).is_empty());
    }

    #[test]
    fn free_reach_visits_the_coarse_cells_of_the_fine_cells_within_two() {
        // Reference: by direct enumeration, the coarse cells of the fine
        // cells f + (dx, dy, dz), |d| ≤ 2 (periodic, 12 fine = 4 coarse
        // cells per axis), each once, with the image shift of the offset
        // (−L below 0, +L at or above L along that axis).
        let g = HoldGrid::new(12.0, 12, 1);
        for x in 0..12 {
            for y in 0..12 {
                for z in [0usize, 1, 2, 5, 11] {
                    let f = [x, y, z];
                    let mut expected = std::collections::BTreeMap::new();
                    for dx in -2i32..=2 {
                        for dy in -2i32..=2 {
                            for dz in -2i32..=2 {
                                let d = [dx, dy, dz];
                                let mut coarse = [0usize; 3];
                                let mut shift = [0i64; 3];
                                for k in 0..3 {
                                    let m = f[k] as i32 + d[k];
                                    coarse[k] = (m.rem_euclid(12) / 3) as usize;
                                    shift[k] = if m < 0 {
                                        -12
                                    } else if m >= 12 {
                                        12
                                    } else {
                                        0
                                    };
                                }
                                expected.insert(g.grid.slot(pack(coarse)), shift);
                            }
                        }
                    }
                    let mut seen = std::collections::BTreeMap::new();
                    g.for_free_reach(pack(f), |slot, shift| {
                        let s = [shift.x as i64, shift.y as i64, shift.z as i64];
                        assert!(seen.insert(slot, s).is_none(), "{f:?}: slot {slot} twice");
                    });
                    assert_eq!(seen, expected, "{f:?}");
                }
            }
        }
    }

    #[test]
    fn reach_flags_cover_each_box_until_its_release() {
        // Reference: at time t a cell is flagged iff it lies in a box
        // (periodic, 9 cells per axis, by direct test of the wrapped
        // coordinates) flagged with a release time after t.
        let cells = CellGrid::new(9.0, 9);
        let mut g = HoldGrid::new(9.0, 9, 4);
        let mut flags = g.take_flags();
        // a: wraps below 0 on x and y, released at 2 s; b: wraps above 8
        // on z, flagged twice (a rescan), released at 1 s
        let a = [-1, -2, 3, 1, 0, 4];
        let b = [4, 4, 7, 6, 5, 9];
        let (until_a, until_b) = (2.0, 1.0);
        for_box(9, &a, |slot| {
            flag(&mut flags, slot, until_a);
        });
        for_box(9, &b, |slot| {
            flag(&mut flags, slot, until_b);
        });
        for_box(9, &b, |slot| {
            flag(&mut flags, slot, until_b);
        });
        g.put_flags(flags);
        let inside = |c: [usize; 3], bx: &[i32; 6]| {
            (0..3).all(|k| (bx[k]..=bx[k + 3]).any(|u| u.rem_euclid(9) as usize == c[k]))
        };
        for t in [0.0, 0.999, 1.0, 1.5, 1.999] {
            for x in 0..9 {
                for y in 0..9 {
                    for z in 0..9 {
                        let c = [x, y, z];
                        let expected = inside(c, &a) || (t < 1.0 && inside(c, &b));
                        assert_eq!(g.near(cells.slot(pack(c)), t), expected, "{c:?} at {t}");
                    }
                }
            }
        }
        assert!((0..729).all(|s| !g.near(s, 2.0)));
    }
}
