//! Particle state as struct-of-arrays.

use glam::DVec3;

/// Positions, velocities and per-particle bookkeeping of N equal spheres.
///
/// Positions are advanced lazily: `position[i]` is where particle i was at
/// `time[i]` (s); its position at t is `position[i] + velocity[i]·(t − time[i])`.
#[derive(Clone, Debug)]
pub struct Particles {
    /// m, inside the box (up to rounding), at `time[i]`.
    pub position: Vec<DVec3>,
    /// m/s.
    pub velocity: Vec<DVec3>,
    /// s, time of the last update of each particle.
    pub time: Vec<f64>,
    /// collisions of each particle so far (stale-event detection).
    pub collisions: Vec<u32>,
    /// cell index of each particle.
    pub cell: Vec<u32>,
}

impl Particles {
    /// Particles at `positions` with `velocities`, all at time 0.
    pub fn new(positions: Vec<DVec3>, velocities: Vec<DVec3>) -> Self {
        let n = positions.len();
        Particles {
            position: positions,
            velocity: velocities,
            time: vec![0.0; n],
            collisions: vec![0; n],
            cell: vec![0; n],
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Position of particle `i` at time `t`.
    #[inline(always)]
    pub fn position_at(&self, i: usize, t: f64) -> DVec3 {
        self.position[i] + self.velocity[i] * (t - self.time[i])
    }

    /// Move particle `i` to time `t`.
    #[inline(always)]
    pub fn advance(&mut self, i: usize, t: f64) {
        self.position[i] = self.position_at(i, t);
        self.time[i] = t;
    }

    /// Bytes per particle of these arrays.
    pub const BYTES_PER_PARTICLE: usize = 2 * 24 + 8 + 4 + 4;
}
