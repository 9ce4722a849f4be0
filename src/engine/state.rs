//! Particle state: one 64-byte record (one cache line) per particle holding
//! what a collision scan reads — position, update time, velocity, the next
//! particle in its cell, its cell — plus, where cells hold many particles,
//! the cell-list back links.
//!
//! Why records and not separate position/velocity/time arrays: a scan over
//! a neighbour touches position, time and velocity of each candidate, and
//! the next link; as separate arrays that is four cache lines per
//! candidate, as a record one. Measured: BENCHMARKS.md ("Event engine", "Measured choices").

use glam::DVec3;

use crate::pages::PageVec;

/// "No particle" in links.
pub const NONE: u32 = u32::MAX;

/// The hot state of one particle. Positions are advanced lazily:
/// `position` is where the particle was at `time` (s); at t it is at
/// `position + velocity·(t − time)`.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub struct Particle {
    /// m, inside the box up to rounding, at `time`.
    pub position: DVec3,
    /// s, time of the last update.
    pub time: f64,
    /// m/s.
    pub velocity: DVec3,
    /// next particle in the same cell, or [`NONE`].
    pub next: u32,
    /// packed cell coordinates (see `CellGrid::pack`).
    pub cell: u32,
}

impl Particle {
    /// Position at time `t`, m.
    #[inline(always)]
    pub fn position_at(&self, t: f64) -> DVec3 {
        self.position + self.velocity * (t - self.time)
    }

    /// Move to time `t`.
    #[inline(always)]
    pub fn advance(&mut self, t: f64) {
        self.position = self.position_at(t);
        self.time = t;
    }
}

/// All particles: hot records plus cold arrays.
#[derive(Clone, Debug)]
pub struct Particles {
    /// the records, on huge-page-advised memory where possible.
    pub items: PageVec<Particle>,
    /// previous particle in the same cell, or [`NONE`] (cell-list removal);
    /// empty when removal walks the list from the cell's head instead (see
    /// [`Particles::without_back_links`]).
    pub prev: PageVec<u32>,
}

impl Particles {
    /// Particles at `positions` with `velocities`, at time 0, in no cell.
    pub fn new(positions: &[DVec3], velocities: &[DVec3]) -> Self {
        Self::with_links(positions, velocities, true)
    }

    /// [`Particles::new`] without back links: removing a particle from its
    /// cell list then walks the list from the head. With cells of edge σ a
    /// cell holds < 1 particle on average (0.19 at φ = 0.1), so the walk is
    /// short, and the back link read by every removal is a cache miss of
    /// its own at large N (BENCHMARKS.md, "Measured choices": no back links).
    pub fn without_back_links(positions: &[DVec3], velocities: &[DVec3]) -> Self {
        Self::with_links(positions, velocities, false)
    }

    /// The records, and back links (all [`NONE`]) if `back_links`.
    fn with_links(positions: &[DVec3], velocities: &[DVec3], back_links: bool) -> Self {
        let n = positions.len().min(velocities.len());
        Particles {
            items: PageVec::from_fn(n, |i| Particle {
                position: positions[i],
                time: 0.0,
                velocity: velocities[i],
                next: NONE,
                cell: 0,
            }),
            prev: PageVec::filled(if back_links { n } else { 0 }, NONE),
        }
    }

    /// Bytes per particle of these arrays.
    pub fn bytes_per_particle(&self) -> usize {
        std::mem::size_of::<Particle>() + if self.prev.is_empty() { 0 } else { 4 }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
}
