//! The cell grid of the periodic cube: cells of edge ≥ σ, so that a
//! particle can only touch particles in its own and the 26 adjacent cells.
//! Cells are named by packed coordinates `x | y << 10 | z << 20`; the grid
//! holds the head of each cell's particle list (the links live in the
//! particle records).

use glam::DVec3;

use super::state::NONE;
use crate::pages::PageVec;

/// Most cells per axis (10 bits per packed coordinate).
pub const MAX_CELLS_PER_AXIS: usize = 1024;

/// Cell grid over the periodic cube `[0, L)³`.
pub struct CellGrid {
    /// cells per axis (≥ 3, so that the 27 neighbours are distinct).
    pub per_axis: usize,
    /// cube edge L, m.
    pub box_edge: f64,
    /// cell edge L / per_axis, m.
    pub width: f64,
    /// first particle of each cell (huge-page-advised memory where possible).
    head: PageVec<u32>,
    /// slot offsets of the 27 neighbours of a cell away from the faces of
    /// the box, in the order of [`CellGrid::for_neighbourhood`].
    interior_offsets: [isize; 27],
    /// slot offsets of the middle cells of the 9 rows (3 cells along x,
    /// consecutive slots) of the 27 neighbours of a cell away from the
    /// faces of the box, in the order of [`CellGrid::for_neighbourhood`].
    interior_rows: [isize; 9],
    /// slot offsets of the 9 new neighbours after entering a cell away from
    /// the faces along axis `a` in direction ±1 (index `2a` for −1, `2a + 1`
    /// for +1), in the order of [`CellGrid::for_new_layer`].
    interior_layers: [[isize; 9]; 6],
    /// slot offsets of the 125 cells within 2 of a cell at least 2 cells
    /// away from the faces, in the order of [`CellGrid::for_block`].
    interior_block: [isize; 125],
}

impl CellGrid {
    /// Cells per axis for a cube of edge `box_edge` holding `particles`
    /// spheres of diameter `sigma`: as many as fit with edge ≥ σ, but at
    /// most about `cells_per_particle` cells per particle (more cells only
    /// cost memory and empty scans in dilute gases). `None` if fewer than 3
    /// cells of edge ≥ σ fit.
    pub fn cells_per_axis(box_edge: f64, sigma: f64, particles: usize) -> Option<usize> {
        Self::cells_per_axis_with(box_edge, sigma, particles, DEFAULT_CELLS_PER_PARTICLE)
    }

    /// [`CellGrid::cells_per_axis`] with an explicit cap on cells per particle.
    pub fn cells_per_axis_with(
        box_edge: f64,
        sigma: f64,
        particles: usize,
        cells_per_particle: f64,
    ) -> Option<usize> {
        let fit = (box_edge / sigma).floor();
        if fit.is_nan() || fit < 3.0 {
            return None;
        }
        let cap = ((cells_per_particle * particles as f64).cbrt().floor()).max(3.0);
        Some(fit.min(cap).min(MAX_CELLS_PER_AXIS as f64) as usize)
    }

    /// An empty grid with `per_axis`³ cells.
    pub fn new(box_edge: f64, per_axis: usize) -> Self {
        let n = per_axis as isize;
        let mut interior_offsets = [0isize; 27];
        let mut k = 0;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    interior_offsets[k] = dx + n * (dy + n * dz);
                    k += 1;
                }
            }
        }
        let mut interior_rows = [0isize; 9];
        for (k, row) in interior_rows.iter_mut().enumerate() {
            let (dy, dz) = (k as isize % 3 - 1, k as isize / 3 - 1);
            *row = n * (dy + n * dz);
        }
        let stride = [1, n, n * n];
        let mut interior_layers = [[0isize; 9]; 6];
        for axis in 0..3 {
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            for (s, sign) in [-1isize, 1].into_iter().enumerate() {
                let mut k = 0;
                for da in -1..=1 {
                    for db in -1..=1 {
                        interior_layers[2 * axis + s][k] =
                            sign * stride[axis] + da * stride[a] + db * stride[b];
                        k += 1;
                    }
                }
            }
        }
        let mut interior_block = [0isize; 125];
        let mut k = 0;
        for dz in -2..=2 {
            for dy in -2..=2 {
                for dx in -2..=2 {
                    interior_block[k] = dx + n * (dy + n * dz);
                    k += 1;
                }
            }
        }
        CellGrid {
            per_axis,
            box_edge,
            width: box_edge / per_axis as f64,
            head: PageVec::filled(per_axis * per_axis * per_axis, NONE),
            interior_offsets,
            interior_rows,
            interior_layers,
            interior_block,
        }
    }

    /// Bytes of the cell heads.
    pub fn bytes(&self) -> usize {
        4 * self.head.len()
    }

    /// Cell coordinate along one axis of a coordinate in `[0, L)` (clamped
    /// into range against rounding). The float-to-integer conversion
    /// truncates, which is the floor for x ≥ 0, and saturates below 0 (and
    /// maps NaN) to 0: no libm `floor` call (without SSE4.1 it is one).
    #[inline]
    pub fn coordinate(&self, x: f64) -> usize {
        ((x / self.width) as usize).min(self.per_axis - 1)
    }

    /// Packed cell of a position in the box.
    #[inline]
    pub fn cell_of(&self, r: DVec3) -> u32 {
        pack([
            self.coordinate(r.x),
            self.coordinate(r.y),
            self.coordinate(r.z),
        ])
    }

    /// Index into the head array of a packed cell.
    #[inline(always)]
    pub fn slot(&self, cell: u32) -> usize {
        let [x, y, z] = unpack(cell);
        x + self.per_axis * (y + self.per_axis * z)
    }

    /// Lower and upper bounds of cell coordinate `c` along an axis; the last
    /// cell ends exactly at L.
    #[inline(always)]
    pub fn bounds(&self, c: usize) -> (f64, f64) {
        let lower = c as f64 * self.width;
        let upper = if c + 1 == self.per_axis {
            self.box_edge
        } else {
            (c + 1) as f64 * self.width
        };
        (lower, upper)
    }

    /// First particle of the cell at head-array index `slot`, or [`NONE`].
    #[inline(always)]
    pub fn head(&self, slot: usize) -> u32 {
        debug_assert!(slot < self.head.len());
        // SAFETY: slots come from `slot()` or the neighbourhood iterators,
        // which only form indices of coordinates < per_axis.
        unsafe { *self.head.get_unchecked(slot) }
    }

    /// Set the first particle of a cell.
    #[inline(always)]
    pub fn set_head(&mut self, slot: usize, particle: u32) {
        self.head[slot] = particle;
    }

    /// Neighbour along one axis for an offset of magnitude < per_axis (−1,
    /// 0, +1 for the 27-neighbourhood): coordinate and image shift (add to
    /// the neighbour's positions to get the adjacent image).
    #[inline(always)]
    pub fn axis_neighbour(&self, c: usize, offset: isize) -> (usize, f64) {
        let n = self.per_axis as isize;
        let m = c as isize + offset;
        if m < 0 {
            ((m + n) as usize, -self.box_edge)
        } else if m >= n {
            ((m - n) as usize, self.box_edge)
        } else {
            (m as usize, 0.0)
        }
    }

    /// The three neighbours (−1, 0, +1) along one axis.
    #[inline(always)]
    pub fn axis_neighbours(&self, c: usize) -> [(usize, f64); 3] {
        [
            self.axis_neighbour(c, -1),
            (c, 0.0),
            self.axis_neighbour(c, 1),
        ]
    }

    /// Call `visit(slot, shift)` for the 27 cells around (and including)
    /// `cell`, with the image shift of each.
    #[inline(always)]
    pub fn for_neighbourhood(&self, cell: u32, mut visit: impl FnMut(usize, DVec3)) {
        let [cx, cy, cz] = unpack(cell);
        let n = self.per_axis;
        // Away from the faces (most cells) no neighbour wraps: fixed slot
        // offsets, no image shift, same order as the general path below.
        let inner = |c: usize| c.wrapping_sub(1) < n - 2;
        if inner(cx) && inner(cy) && inner(cz) {
            let centre = (cx + n * (cy + n * cz)) as isize;
            for &offset in &self.interior_offsets {
                visit((centre + offset) as usize, DVec3::ZERO);
            }
            return;
        }
        let xs = self.axis_neighbours(cx);
        let ys = self.axis_neighbours(cy);
        let zs = self.axis_neighbours(cz);
        for &(z, sz) in &zs {
            for &(y, sy) in &ys {
                let row = n * (y + n * z);
                for &(x, sx) in &xs {
                    visit(row + x, DVec3::new(sx, sy, sz));
                }
            }
        }
    }

    /// Call `visit(first, shift)` for the occupied cells among the 27 of
    /// [`CellGrid::for_neighbourhood`], in its order, with the first
    /// particle of each (not [`NONE`]) and its image shift. Away from the
    /// faces the heads are read a row of three consecutive cells at a time
    /// and the occupied ones gathered without a branch per cell.
    #[inline(always)]
    pub fn for_occupied_neighbourhood(&self, cell: u32, mut visit: impl FnMut(u32, DVec3)) {
        let [cx, cy, cz] = unpack(cell);
        let n = self.per_axis;
        let inner = |c: usize| c.wrapping_sub(1) < n - 2;
        if inner(cx) && inner(cy) && inner(cz) {
            let centre = (cx + n * (cy + n * cz)) as isize;
            // Gather the occupied heads without a branch per cell (whether
            // a cell is empty is a coin flip the branch predictor loses
            // about one time in four), then scan them.
            let mut firsts = [NONE; 27];
            let mut occupied = 0;
            for &row in &self.interior_rows {
                let middle = (centre + row) as usize;
                for slot in [middle - 1, middle, middle + 1] {
                    let first = self.head(slot);
                    firsts[occupied] = first;
                    occupied += (first != NONE) as usize;
                }
            }
            for &first in &firsts[..occupied] {
                visit(first, DVec3::ZERO);
            }
            return;
        }
        self.for_neighbourhood(cell, |slot, shift| {
            let first = self.head(slot);
            if first != NONE {
                visit(first, shift);
            }
        });
    }

    /// Call `visit(slot, shift)` for the 9 cells that became adjacent when a
    /// particle entered `cell` moving along `axis` in direction `sign` (±1).
    #[inline(always)]
    pub fn for_new_layer(
        &self,
        cell: u32,
        axis: usize,
        sign: isize,
        visit: impl FnMut(usize, DVec3),
    ) {
        self.for_new_layer_at(unpack(cell), self.slot(cell), axis, sign, visit)
    }

    /// [`CellGrid::for_new_layer`] of the cell with coordinates `c` and
    /// head-array index `centre` (= `slot(pack(c))`; a crossing has both at
    /// hand, so they are not unpacked and recomputed).
    #[inline(always)]
    pub fn for_new_layer_at(
        &self,
        c: [usize; 3],
        centre: usize,
        axis: usize,
        sign: isize,
        mut visit: impl FnMut(usize, DVec3),
    ) {
        debug_assert_eq!(centre, self.slot(pack(c)));
        let n = self.per_axis;
        let inner = |c: usize| c.wrapping_sub(1) < n - 2;
        if inner(c[0]) && inner(c[1]) && inner(c[2]) {
            let centre = centre as isize;
            let layer = &self.interior_layers[2 * axis + (sign > 0) as usize];
            for &offset in layer {
                visit((centre + offset) as usize, DVec3::ZERO);
            }
            return;
        }
        let stride = [1, n, n * n];
        let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
        let (front, s_front) = self.axis_neighbour(c[axis], sign);
        let front_slot = front * stride[axis];
        let front_shift = DVec3::AXES[axis] * s_front;
        let side = |k: usize| {
            self.axis_neighbours(c[k])
                .map(|(ck, sk)| (ck * stride[k], DVec3::AXES[k] * sk))
        };
        let (side_a, side_b) = (side(a), side(b));
        for &(slot_a, shift_a) in &side_a {
            for &(slot_b, shift_b) in &side_b {
                visit(
                    front_slot + slot_a + slot_b,
                    front_shift + shift_a + shift_b,
                );
            }
        }
    }

    /// For a cell away from the faces (else `None`): the first particles of
    /// the occupied cells among the 9 of [`CellGrid::for_new_layer_at`], in
    /// its order (image shifts zero), gathered without a branch per cell
    /// (whether a cell is empty is a coin flip the branch predictor loses),
    /// and their number. A caller that loops over them itself has its scan
    /// inlined, which a closure called from two sites (interior and face)
    /// may not be.
    #[inline(always)]
    pub fn interior_new_layer_heads(
        &self,
        c: [usize; 3],
        centre: usize,
        axis: usize,
        sign: isize,
    ) -> Option<([u32; 9], usize)> {
        debug_assert_eq!(centre, self.slot(pack(c)));
        let n = self.per_axis;
        let inner = |c: usize| c.wrapping_sub(1) < n - 2;
        if !(inner(c[0]) && inner(c[1]) && inner(c[2])) {
            return None;
        }
        let centre = centre as isize;
        let layer = &self.interior_layers[2 * axis + (sign > 0) as usize];
        let mut firsts = [NONE; 9];
        let mut occupied = 0;
        for &offset in layer {
            let first = self.head((centre + offset) as usize);
            firsts[occupied] = first;
            occupied += (first != NONE) as usize;
        }
        Some((firsts, occupied))
    }

    /// Call `visit(first, shift)` for the occupied cells among the 9 of
    /// [`CellGrid::for_new_layer_at`], in its order, with the first particle
    /// of each (not [`NONE`]) and its image shift. Away from the faces the
    /// heads are gathered ([`CellGrid::interior_new_layer_heads`]).
    #[inline(always)]
    pub fn for_occupied_new_layer_at(
        &self,
        c: [usize; 3],
        centre: usize,
        axis: usize,
        sign: isize,
        mut visit: impl FnMut(u32, DVec3),
    ) {
        if let Some((firsts, occupied)) = self.interior_new_layer_heads(c, centre, axis, sign) {
            for &first in &firsts[..occupied] {
                visit(first, DVec3::ZERO);
            }
            return;
        }
        self.for_new_layer_at(c, centre, axis, sign, |slot, shift| {
            let first = self.head(slot);
            if first != NONE {
                visit(first, shift);
            }
        });
    }

    /// Call `visit(slot, shift)` for the (2r + 1)³ cells within `radius` = r
    /// cells of `cell` along every axis (r = 2 for the 125 cells a member
    /// of a held pair scans), with the image shift of each. Needs
    /// `per_axis ≥ 2r + 1` (distinct cells).
    #[inline(always)]
    pub fn for_block(&self, cell: u32, radius: usize, mut visit: impl FnMut(usize, DVec3)) {
        debug_assert!(self.per_axis > 2 * radius);
        let c = unpack(cell);
        let n = self.per_axis;
        // Away from the faces no cell wraps: fixed offsets, same order.
        let inner = |c: usize| c.wrapping_sub(2) < n.saturating_sub(4);
        if radius == 2 && inner(c[0]) && inner(c[1]) && inner(c[2]) {
            let centre = (c[0] + n * (c[1] + n * c[2])) as isize;
            for &offset in &self.interior_block {
                visit((centre + offset) as usize, DVec3::ZERO);
            }
            return;
        }
        let r = radius as isize;
        let along = |k: usize| (-r..=r).map(move |offset| self.axis_neighbour(c[k], offset));
        for (z, sz) in along(2) {
            for (y, sy) in along(1) {
                let row = n * (y + n * z);
                for (x, sx) in along(0) {
                    visit(row + x, DVec3::new(sx, sy, sz));
                }
            }
        }
    }

    /// Image shift that brings a particle in cell `other` next to one in
    /// `cell` (the two must be adjacent or equal).
    #[inline]
    pub fn adjacent_shift(&self, cell: u32, other: u32) -> DVec3 {
        let (a, b) = (unpack(cell), unpack(other));
        let n = self.per_axis as isize;
        let mut shift = [0.0; 3];
        for k in 0..3 {
            let d = b[k] as isize - a[k] as isize;
            if d == n - 1 {
                shift[k] = -self.box_edge;
            } else if d == -(n - 1) {
                shift[k] = self.box_edge;
            }
        }
        DVec3::from_array(shift)
    }
}

/// Call `visit(slot)` for every cell of a box of cells (x, y, z from–to,
/// unwrapped: from ≥ −n, to < 2n) in a grid of `per_axis` = n cells per
/// axis (x fastest): a held pair's box (`event_loop::delayed::Hold::scan_box`).
#[inline(always)]
pub fn for_box(per_axis: usize, scan_box: &[i32; 6], visit: impl FnMut(usize)) {
    for_box_rows::<true>(per_axis, scan_box, visit)
}

/// [`for_box`] for a box that does not wrap along x (`scan_box[0]` ≥ 0,
/// `scan_box[3]` < `per_axis`): each row's slots counted up without the
/// wrap test (3 instructions per cell less).
#[inline(always)]
pub fn for_box_inside_x(per_axis: usize, scan_box: &[i32; 6], visit: impl FnMut(usize)) {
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

/// Default cap on cells per particle (see [`CellGrid::cells_per_axis`]);
/// chosen by measurement, BENCHMARKS.md ("Event engine", "Measured choices").
pub const DEFAULT_CELLS_PER_PARTICLE: f64 = 8.0;

/// Pack cell coordinates (each < 1024) into one u32.
#[inline(always)]
pub fn pack(c: [usize; 3]) -> u32 {
    (c[0] | (c[1] << 10) | (c[2] << 20)) as u32
}

/// Unpack cell coordinates.
#[inline(always)]
pub fn unpack(cell: u32) -> [usize; 3] {
    let c = cell as usize;
    [c & 1023, (c >> 10) & 1023, c >> 20]
}

/// Insert-into and remove-from cell lists whose links live in the records.
pub mod lists {
    use super::super::state::{NONE, Particles};
    use super::CellGrid;

    /// Insert particle `i` at the head of its cell's list.
    #[inline]
    pub fn insert(grid: &mut CellGrid, particles: &mut Particles, i: usize) {
        let slot = grid.slot(particles.items[i].cell);
        insert_at(grid, particles, i, slot)
    }

    /// [`insert`] where the head-array index `slot` of the particle's cell
    /// is known.
    #[inline(always)]
    pub fn insert_at(grid: &mut CellGrid, particles: &mut Particles, i: usize, slot: usize) {
        debug_assert_eq!(slot, grid.slot(particles.items[i].cell));
        let first = grid.head(slot);
        particles.items[i].next = first;
        if !particles.prev.is_empty() {
            particles.prev[i] = NONE;
            if first != NONE {
                particles.prev[first as usize] = i as u32;
            }
        }
        grid.set_head(slot, i as u32);
    }

    /// Remove particle `i` from its cell's list (through the back links if
    /// there are any, else by walking the list from the cell's head; the
    /// list order is the same either way).
    #[inline]
    pub fn remove(grid: &mut CellGrid, particles: &mut Particles, i: usize) {
        let slot = grid.slot(particles.items[i].cell);
        remove_at(grid, particles, i, slot)
    }

    /// [`remove`] where the head-array index `slot` of the particle's cell
    /// is known.
    #[inline(always)]
    pub fn remove_at(grid: &mut CellGrid, particles: &mut Particles, i: usize, slot: usize) {
        debug_assert_eq!(slot, grid.slot(particles.items[i].cell));
        let n = particles.items[i].next;
        if particles.prev.is_empty() {
            let mut k = grid.head(slot);
            if k == i as u32 {
                grid.set_head(slot, n);
                return;
            }
            // i is in this list: the walk ends at its predecessor
            while particles.items[k as usize].next != i as u32 {
                k = particles.items[k as usize].next;
            }
            particles.items[k as usize].next = n;
            return;
        }
        let p = particles.prev[i];
        if p == NONE {
            grid.set_head(slot, n);
        } else {
            particles.items[p as usize].next = n;
        }
        if n != NONE {
            particles.prev[n as usize] = p;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cell_coordinates_are_the_clamped_floor() {
        // Reference: floor(x / w) clamped into [0, n − 1] (NaN to 0), the
        // definition, at the edges rounding can reach: below 0, on cell
        // faces, just below L, at and past L.
        let grid = CellGrid::new(7.3, 5);
        let w = grid.width;
        let reference = |x: f64| {
            let c = (x / w).floor();
            if c.is_nan() || c < 0.0 {
                0
            } else {
                (c as usize).min(4)
            }
        };
        let faces = (0..=5).map(|k| k as f64 * w);
        let probes = [
            -1e300,
            -1.0,
            -0.5 * w,
            -1e-300,
            -0.0,
            0.0,
            1e-300,
            7.3,
            7.3 + 1e-15,
            1e300,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for x in faces
            .flat_map(|f| [f.next_down(), f, f.next_up()])
            .chain(probes)
        {
            assert_eq!(grid.coordinate(x), reference(x), "x = {x:e}");
        }
    }

    /// The cells within `radius` of cell `c` of an n³ grid of edge `l`, in
    /// z-y-x order, by direct modular arithmetic (independent of the grid
    /// code): neighbour d of c is ((c + d) mod n) with image shift −l where
    /// c + d wrapped below 0 and +l where it wrapped past n − 1.
    fn modular_block(n: usize, l: f64, c: [usize; 3], radius: isize) -> Vec<(usize, DVec3)> {
        let mut expected = Vec::new();
        for dz in -radius..=radius {
            for dy in -radius..=radius {
                for dx in -radius..=radius {
                    let mut slot = [0usize; 3];
                    let mut shift = [0.0; 3];
                    for (k, d) in [dx, dy, dz].into_iter().enumerate() {
                        let m = c[k] as isize + d;
                        slot[k] = m.rem_euclid(n as isize) as usize;
                        shift[k] = if m < 0 {
                            -l
                        } else if m >= n as isize {
                            l
                        } else {
                            0.0
                        };
                    }
                    expected.push((
                        slot[0] + n * (slot[1] + n * slot[2]),
                        DVec3::from_array(shift),
                    ));
                }
            }
        }
        expected
    }

    /// The 27 neighbours of every cell, in order, against [`modular_block`].
    #[test]
    fn neighbourhood_matches_modular_construction() {
        for n in [3usize, 4, 5, 7] {
            let l = 2.0 * n as f64;
            let grid = CellGrid::new(l, n);
            for cz in 0..n {
                for cy in 0..n {
                    for cx in 0..n {
                        let mut seen = Vec::new();
                        grid.for_neighbourhood(pack([cx, cy, cz]), |slot, shift| {
                            seen.push((slot, shift))
                        });
                        let expected = modular_block(n, l, [cx, cy, cz], 1);
                        assert_eq!(seen, expected, "n = {n}, cell ({cx}, {cy}, {cz})");
                    }
                }
            }
        }
    }

    /// `grid` with a fixed pseudo-random third of its cells holding a
    /// particle (cell `slot` heads particle 1000 + `slot`), from a linear
    /// congruential sequence (Knuth's MMIX constants) started at `seed`.
    fn third_occupied(mut grid: CellGrid, seed: u64) -> CellGrid {
        let mut state = seed;
        let n = grid.per_axis;
        for slot in 0..n * n * n {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            if (state >> 33).is_multiple_of(3) {
                grid.set_head(slot, 1000 + slot as u32);
            }
        }
        grid
    }

    /// The occupied cells among the 27 neighbours of every cell, in order,
    /// with their first particles: the [`modular_block`] construction
    /// restricted to the cells whose head is set (independent of the grid
    /// code), on a grid where a fixed pseudo-random third of the cells hold
    /// a particle.
    #[test]
    fn occupied_cells_match_modular_construction() {
        for n in [3usize, 4, 5, 7] {
            let l = 2.0 * n as f64;
            let grid = third_occupied(CellGrid::new(l, n), 99);
            for cz in 0..n {
                for cy in 0..n {
                    for cx in 0..n {
                        let cell = pack([cx, cy, cz]);
                        let all = modular_block(n, l, [cx, cy, cz], 1);
                        let occupied = |cells: &[(usize, DVec3)]| -> Vec<(u32, DVec3)> {
                            cells
                                .iter()
                                .filter(|(slot, _)| grid.head(*slot) != NONE)
                                .map(|&(slot, shift)| (1000 + slot as u32, shift))
                                .collect()
                        };
                        let mut seen = Vec::new();
                        grid.for_occupied_neighbourhood(cell, |first, shift| {
                            seen.push((first, shift))
                        });
                        assert_eq!(seen, occupied(&all), "n = {n}, cell ({cx}, {cy}, {cz})");
                    }
                }
            }
        }
    }

    /// The occupied cells among the 9 new neighbours after every crossing,
    /// in order, with their first particles: [`CellGrid::for_new_layer`]
    /// (itself checked against the 27-neighbourhood above) restricted to
    /// the cells whose head is set, on a grid where a fixed pseudo-random
    /// third of the cells hold a particle.
    #[test]
    fn occupied_new_layer_is_the_occupied_part_of_the_new_layer() {
        for n in [3usize, 4, 6] {
            let grid = third_occupied(CellGrid::new(1.5 * n as f64, n), 7);
            for cz in 0..n {
                for cy in 0..n {
                    for cx in 0..n {
                        let c = [cx, cy, cz];
                        let cell = pack(c);
                        for axis in 0..3 {
                            for sign in [-1isize, 1] {
                                let mut expected = Vec::new();
                                grid.for_new_layer(cell, axis, sign, |slot, shift| {
                                    if grid.head(slot) != NONE {
                                        expected.push((1000 + slot as u32, shift));
                                    }
                                });
                                let slot = grid.slot(cell);
                                let mut seen = Vec::new();
                                grid.for_occupied_new_layer_at(
                                    c,
                                    slot,
                                    axis,
                                    sign,
                                    |first, shift| seen.push((first, shift)),
                                );
                                assert_eq!(
                                    seen, expected,
                                    "n = {n}, cell {c:?}, axis {axis}, sign {sign}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    /// The 125 cells within 2 of every cell, in order, against
    /// [`modular_block`].
    #[test]
    fn block_of_radius_two_matches_modular_construction() {
        for n in [5usize, 6, 9] {
            let l = 1.5 * n as f64;
            let grid = CellGrid::new(l, n);
            for cz in 0..n {
                for cy in 0..n {
                    for cx in 0..n {
                        let mut seen = Vec::new();
                        grid.for_block(pack([cx, cy, cz]), 2, |slot, shift| {
                            seen.push((slot, shift))
                        });
                        let expected = modular_block(n, l, [cx, cy, cz], 2);
                        assert_eq!(seen, expected, "n = {n}, cell ({cx}, {cy}, {cz})");
                    }
                }
            }
        }
    }

    /// Cell lists under random inserts and removals, with and without back
    /// links, against a reference model (independent: one `Vec` per cell,
    /// insertion at the front, removal keeps the order of the others).
    #[test]
    fn cell_lists_match_a_vector_model_with_and_without_back_links() {
        use super::super::state::Particles;
        let n = 200;
        let grid_cells = 4usize; // 64 cells: ~3 particles per cell
        let positions = vec![DVec3::ZERO; n];
        let velocities = vec![DVec3::ZERO; n];
        for with_links in [true, false] {
            let mut grid = CellGrid::new(4.0, grid_cells);
            let mut particles = if with_links {
                Particles::new(&positions, &velocities)
            } else {
                Particles::without_back_links(&positions, &velocities)
            };
            assert_eq!(particles.prev.is_empty(), !with_links);
            let cells = grid_cells.pow(3);
            let mut model: Vec<Vec<u32>> = vec![Vec::new(); cells];
            // a fixed linear congruential sequence (Knuth's MMIX constants)
            let mut state: u64 = 12345;
            let mut draw = |m: usize| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((state >> 33) as usize) % m
            };
            let cell_of = |c: usize| pack([c % 4, (c / 4) % 4, c / 16]);
            for i in 0..n {
                let c = draw(cells);
                particles.items[i].cell = cell_of(c);
                lists::insert(&mut grid, &mut particles, i);
                model[grid.slot(cell_of(c))].insert(0, i as u32);
            }
            for _ in 0..5000 {
                let i = draw(n);
                let old = grid.slot(particles.items[i].cell);
                lists::remove(&mut grid, &mut particles, i);
                model[old].retain(|&k| k != i as u32);
                let c = draw(cells);
                particles.items[i].cell = cell_of(c);
                lists::insert(&mut grid, &mut particles, i);
                model[grid.slot(cell_of(c))].insert(0, i as u32);
            }
            for (slot, expected) in model.iter().enumerate() {
                let mut seen = Vec::new();
                let mut k = grid.head(slot);
                while k != NONE {
                    seen.push(k);
                    k = particles.items[k as usize].next;
                }
                assert_eq!(&seen, expected, "cell {slot}, back links {with_links}");
            }
        }
    }

    /// The 9 new neighbours after a crossing, against the 27-neighbourhood
    /// difference (independent construction): entering cell c along `axis`
    /// in direction `sign`, the new neighbours are those of c whose offset
    /// along `axis` equals `sign`, in neighbourhood order.
    #[test]
    fn new_layer_is_the_front_face_of_the_neighbourhood() {
        for n in [3usize, 4, 6] {
            let grid = CellGrid::new(1.5 * n as f64, n);
            for cz in 0..n {
                for cy in 0..n {
                    for cx in 0..n {
                        let cell = pack([cx, cy, cz]);
                        let mut all = Vec::new();
                        grid.for_neighbourhood(cell, |slot, shift| all.push((slot, shift)));
                        for axis in 0..3 {
                            for sign in [-1isize, 1] {
                                // neighbourhood index k = (dx+1) + 3(dy+1) + 9(dz+1)
                                let mut expected: Vec<(usize, DVec3)> = (0..27)
                                    .filter(|k| {
                                        let d = [k % 3, (k / 3) % 3, k / 9];
                                        d[axis] as isize - 1 == sign
                                    })
                                    .map(|k| all[k])
                                    .collect();
                                let mut seen = Vec::new();
                                grid.for_new_layer(cell, axis, sign, |slot, shift| {
                                    seen.push((slot, shift))
                                });
                                let key =
                                    |e: &(usize, DVec3)| (e.0, e.1.to_array().map(f64::to_bits));
                                expected.sort_by_key(key);
                                let mut sorted = seen.clone();
                                sorted.sort_by_key(key);
                                assert_eq!(sorted, expected, "n = {n}, axis {axis}, sign {sign}");
                                assert_eq!(seen.len(), 9);
                            }
                        }
                    }
                }
            }
        }
    }
}
