//! The statistics time series: one row per sample, written as CSV.

use crate::engine::{Observer, Snapshot};

use super::moments::Moments;

/// One statistics sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// s.
    pub time: f64,
    /// J.
    pub temperature: f64,
    /// J.
    pub kinetic_energy: f64,
    /// pair collisions so far.
    pub collisions: u64,
    /// C = 2 × collisions / N.
    pub collisions_per_particle: f64,
    /// |Σ m v| / (N m v_rms).
    pub momentum_error: f64,
    /// Sonine a2 from ⟨c⁴⟩.
    pub a2: f64,
    /// smallest pair distance over σ; NaN where the sample did not take
    /// it (a light sample, see [`TimeSeries`]). Not in the CSV.
    pub min_separation: f64,
}

/// Collects a [`Row`] at every sample, from the snapshot's moments.
///
/// [`TimeSeries::default`] wants the particle arrays at every sample
/// (every sample full: moments from scratch and `min_separation` in every
/// row, O(N) per sample); [`TimeSeries::light`] does not (samples before
/// the last are light when no other observer wants the arrays: O(1), moments from the engine's running sums, `min_separation`
/// NaN).
#[derive(Default)]
pub struct TimeSeries {
    pub rows: Vec<Row>,
    /// whether the series does without the particle arrays.
    light: bool,
}

impl TimeSeries {
    /// An empty series that needs no particle arrays (see [`TimeSeries`]).
    pub fn light() -> Self {
        TimeSeries {
            rows: Vec::new(),
            light: true,
        }
    }

    /// Add a sample from plain numbers (used by any sampler).
    pub fn push(
        &mut self,
        time: f64,
        moments: Moments,
        collisions: u64,
        particles: usize,
        min_separation: f64,
    ) {
        self.rows.push(Row {
            time,
            temperature: moments.temperature,
            kinetic_energy: moments.kinetic_energy,
            collisions,
            collisions_per_particle: super::summary::collisions_per_particle(collisions, particles),
            momentum_error: moments.momentum_error,
            a2: moments.a2,
            min_separation,
        });
    }

    /// CSV text: header `time,temperature,kinetic_energy,collisions,collisions_per_particle`,
    /// every float with all digits of its shortest exact representation.
    pub fn to_csv(&self) -> String {
        let mut out =
            String::from("time,temperature,kinetic_energy,collisions,collisions_per_particle\n");
        for r in &self.rows {
            out.push_str(&format!(
                "{},{},{},{},{}\n",
                r.time, r.temperature, r.kinetic_energy, r.collisions, r.collisions_per_particle
            ));
        }
        out
    }
}

impl Observer for TimeSeries {
    fn observe(&mut self, s: &Snapshot) -> crate::Result<()> {
        self.push(
            s.time,
            s.moments,
            s.counters.collisions,
            s.particles,
            s.min_separation,
        );
        Ok(())
    }

    fn wants_particles(&self) -> bool {
        !self.light
    }
}
