//! The cell grid of the periodic cube: cells of edge ≥ σ, so that a
//! particle can only touch particles in its own and the 26 adjacent cells;
//! per-cell doubly linked lists of particle ids.

use glam::DVec3;

const NONE: u32 = u32::MAX;

/// Cell grid over the periodic cube `[0, L)³`.
pub struct CellGrid {
    /// cells per axis (≥ 3, so that the 27 neighbours are distinct).
    pub per_axis: usize,
    /// cube edge L, m.
    pub box_edge: f64,
    /// cell edge L / per_axis, m.
    pub width: f64,
    head: Vec<u32>,
    next: Vec<u32>,
    prev: Vec<u32>,
}

/// One neighbour cell of a scan: its index and the shift to add to the
/// positions of its particles to get the image adjacent to the centre cell.
#[derive(Clone, Copy)]
pub struct Neighbour {
    pub cell: u32,
    pub shift: DVec3,
}

impl CellGrid {
    /// Cells per axis for a cube of edge `box_edge` holding `particles`
    /// spheres of diameter `sigma`: as many as fit with edge ≥ σ, but at most
    /// about two cells per particle (more cells only cost memory and empty
    /// scans in dilute gases). `None` if fewer than 3 cells of edge ≥ σ fit.
    pub fn cells_per_axis(box_edge: f64, sigma: f64, particles: usize) -> Option<usize> {
        let fit = (box_edge / sigma).floor();
        if !(fit >= 3.0) {
            return None;
        }
        let cap = ((2.0 * particles as f64).cbrt().floor()).max(3.0);
        Some(fit.min(cap).min(1024.0) as usize)
    }

    /// An empty grid with `per_axis`³ cells for `particles` particles.
    pub fn new(box_edge: f64, per_axis: usize, particles: usize) -> Self {
        CellGrid {
            per_axis,
            box_edge,
            width: box_edge / per_axis as f64,
            head: vec![NONE; per_axis * per_axis * per_axis],
            next: vec![NONE; particles],
            prev: vec![NONE; particles],
        }
    }

    /// Bytes of memory per particle for `particles` particles.
    pub fn bytes_per_particle(&self) -> f64 {
        let n = self.next.len().max(1) as f64;
        (4.0 * (self.head.len() + self.next.len() + self.prev.len()) as f64) / n
    }

    /// Cell coordinate along one axis of a coordinate in `[0, L)` (clamped
    /// into range against rounding).
    #[inline]
    pub fn coordinate(&self, x: f64) -> usize {
        let c = (x / self.width).floor();
        if c < 0.0 {
            0
        } else {
            (c as usize).min(self.per_axis - 1)
        }
    }

    /// Cell index of a position in the box.
    #[inline]
    pub fn cell_of(&self, r: DVec3) -> u32 {
        self.index([
            self.coordinate(r.x),
            self.coordinate(r.y),
            self.coordinate(r.z),
        ])
    }

    /// Linear index of cell coordinates.
    #[inline(always)]
    pub fn index(&self, c: [usize; 3]) -> u32 {
        (c[0] + self.per_axis * (c[1] + self.per_axis * c[2])) as u32
    }

    /// Cell coordinates of a linear index.
    #[inline(always)]
    pub fn coordinates(&self, cell: u32) -> [usize; 3] {
        let n = self.per_axis;
        let c = cell as usize;
        [c % n, (c / n) % n, c / (n * n)]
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

    /// Insert `particle` into `cell`.
    #[inline]
    pub fn insert(&mut self, particle: usize, cell: u32) {
        let first = self.head[cell as usize];
        self.next[particle] = first;
        self.prev[particle] = NONE;
        if first != NONE {
            self.prev[first as usize] = particle as u32;
        }
        self.head[cell as usize] = particle as u32;
    }

    /// Remove `particle` from `cell`.
    #[inline]
    pub fn remove(&mut self, particle: usize, cell: u32) {
        let (p, n) = (self.prev[particle], self.next[particle]);
        if p == NONE {
            self.head[cell as usize] = n;
        } else {
            self.next[p as usize] = n;
        }
        if n != NONE {
            self.prev[n as usize] = p;
        }
    }

    /// First particle of `cell`, then [`CellGrid::after`] for the rest.
    #[inline(always)]
    pub fn first(&self, cell: u32) -> Option<usize> {
        let h = self.head[cell as usize];
        (h != NONE).then_some(h as usize)
    }

    /// The particle after `particle` in its cell.
    #[inline(always)]
    pub fn after(&self, particle: usize) -> Option<usize> {
        let n = self.next[particle];
        (n != NONE).then_some(n as usize)
    }

    /// Neighbour along one axis: coordinate and image shift for offset −1, 0, +1.
    #[inline(always)]
    fn axis_neighbour(&self, c: usize, offset: isize) -> (usize, f64) {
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

    /// The 27 cells around (and including) `cell`, with image shifts.
    #[inline]
    pub fn neighbourhood(&self, cell: u32) -> [Neighbour; 27] {
        let c = self.coordinates(cell);
        let mut out = [Neighbour {
            cell: 0,
            shift: DVec3::ZERO,
        }; 27];
        let mut k = 0;
        for dz in -1..=1 {
            let (z, sz) = self.axis_neighbour(c[2], dz);
            for dy in -1..=1 {
                let (y, sy) = self.axis_neighbour(c[1], dy);
                for dx in -1..=1 {
                    let (x, sx) = self.axis_neighbour(c[0], dx);
                    out[k] = Neighbour {
                        cell: self.index([x, y, z]),
                        shift: DVec3::new(sx, sy, sz),
                    };
                    k += 1;
                }
            }
        }
        out
    }

    /// The 9 cells that became adjacent when a particle entered `cell` moving
    /// along `axis` in direction `sign` (±1): the far layer ahead of it.
    #[inline]
    pub fn new_layer(&self, cell: u32, axis: usize, sign: isize) -> [Neighbour; 9] {
        let c = self.coordinates(cell);
        let mut out = [Neighbour {
            cell: 0,
            shift: DVec3::ZERO,
        }; 9];
        let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
        let (front, s_front) = self.axis_neighbour(c[axis], sign);
        let mut k = 0;
        for da in -1..=1 {
            let (ca, sa) = self.axis_neighbour(c[a], da);
            for db in -1..=1 {
                let (cb, sb) = self.axis_neighbour(c[b], db);
                let mut coords = [0usize; 3];
                let mut shift = [0.0f64; 3];
                coords[axis] = front;
                shift[axis] = s_front;
                coords[a] = ca;
                shift[a] = sa;
                coords[b] = cb;
                shift[b] = sb;
                out[k] = Neighbour {
                    cell: self.index(coords),
                    shift: DVec3::from_array(shift),
                };
                k += 1;
            }
        }
        out
    }

    /// Image shift that brings a particle in cell `other` next to one in
    /// `cell` (the two must be adjacent or equal).
    #[inline]
    pub fn adjacent_shift(&self, cell: u32, other: u32) -> DVec3 {
        let (a, b) = (self.coordinates(cell), self.coordinates(other));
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
