//! The mapping from simulated time to MCAP log time.
//!
//! MCAP log times are unsigned 64-bit integers that viewers read as
//! nanoseconds, and Foxglove's `Timestamp` holds at most 2^32 s. A log stores
//!
//! ```text
//! log_time = round(t · ticks_per_second)        (t: simulated time in s)
//! ```
//!
//! with `ticks_per_second` a power of ten, recorded in the `edgas` metadata
//! record as `log_time_per_simulated_second`. The natural scale is 10^9 (log
//! time = simulated nanoseconds). It changes only when that scale would lose
//! the run:
//!
//! - a short run (say 10^-9 s with 100 frames) would collapse all its frames
//!   into a few nanoseconds: the scale grows by factors of ten until the
//!   spacing of the evenly spaced records is at least [`MIN_RECORD_SPACING`]
//!   ticks, so rounding moves a record by at most 1/2000 of that spacing;
//! - a long run would overflow: the scale shrinks by factors of ten until the
//!   planned duration fits in [`MAX_PLANNED_SPAN`] ticks (10^17, about 3.2
//!   years at the natural scale). That leaves a factor 40 of headroom below
//!   Foxglove's 2^32 s limit for runs that end later than planned (a run
//!   stopped by a collision count knows its end time only approximately).
//!
//! The exact simulated time of every record is also in its payload (the
//! `time` field of `/stats` and `/collisions`), so nothing is lost to rounding.

use crate::{Error, Result};

/// The natural scale: one log tick per simulated nanosecond.
pub const NATURAL_TICKS_PER_SECOND: f64 = 1e9;

/// Smallest spacing, in ticks, of the planned evenly spaced records.
pub const MIN_RECORD_SPACING: f64 = 1e3;

/// Largest planned run span in ticks (10^17).
pub const MAX_PLANNED_SPAN: f64 = 1e17;

/// Largest log time the writer accepts: Foxglove's `Timestamp` has a `u32`
/// second count, so log times must stay below 2^32 · 10^9 ns.
pub const MAX_LOG_TIME: u64 = (u32::MAX as u64) * 1_000_000_000;

/// A power-of-ten scale from simulated seconds to log ticks (see the module
/// documentation for the rule).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeScale {
    exponent: i32,
}

impl TimeScale {
    /// One tick per simulated nanosecond.
    pub const NATURAL: TimeScale = TimeScale { exponent: 9 };

    /// A scale of exactly 10^exponent ticks per simulated second.
    pub fn from_exponent(exponent: i32) -> Result<TimeScale> {
        if !(-30..=60).contains(&exponent) {
            return Err(Error::input(format!(
                "log time scale 1e{exponent} ticks per simulated second is out of range \
                 (allowed 1e-30 to 1e60)"
            )));
        }
        Ok(TimeScale { exponent })
    }

    /// Choose the scale for a run planned to last `duration_s` simulated
    /// seconds (> 0, finite) with `records` evenly spaced records (≥ 1: the
    /// larger of the frame count and the statistics sample count).
    pub fn for_run(duration_s: f64, records: u64) -> Result<TimeScale> {
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(Error::input(format!(
                "planned run duration for the MCAP log is {duration_s} s; \
                 it must be finite and > 0"
            )));
        }
        if records == 0 {
            return Err(Error::input(
                "number of records for the MCAP log is 0; it must be at least 1",
            ));
        }
        let mut exponent = 9;
        let spacing_s = duration_s / records as f64;
        // The slack of 1e-12 keeps exact powers of ten (1e-11 s · 1e14) from
        // tipping over on a rounding error of the product.
        while spacing_s * 10f64.powi(exponent) < MIN_RECORD_SPACING * (1.0 - 1e-12) {
            exponent += 1;
        }
        while duration_s * 10f64.powi(exponent) > MAX_PLANNED_SPAN * (1.0 + 1e-12) {
            exponent -= 1;
        }
        TimeScale::from_exponent(exponent)
    }

    /// The power of ten: `ticks_per_second = 10^exponent`.
    pub fn exponent(&self) -> i32 {
        self.exponent
    }

    /// Log ticks per simulated second.
    pub fn ticks_per_second(&self) -> f64 {
        10f64.powi(self.exponent)
    }

    /// The log time of simulated time `t_s` (s): `round(t_s · 10^exponent)`.
    /// A negative, non-finite or too late time is an internal error (the
    /// engine never produces one from valid input).
    pub fn log_time(&self, t_s: f64) -> Result<u64> {
        if !(t_s.is_finite() && t_s >= 0.0) {
            return Err(Error::internal(format!(
                "MCAP log: simulated time {t_s} s is not a finite non-negative number"
            )));
        }
        let ticks = (t_s * self.ticks_per_second()).round();
        if ticks > MAX_LOG_TIME as f64 {
            return Err(Error::internal(format!(
                "MCAP log: simulated time {t_s} s is beyond the log's time range \
                 ({} ticks per second, at most {MAX_LOG_TIME} ticks); the run lasted \
                 far longer than planned",
                self.ticks_per_second()
            )));
        }
        Ok(ticks as u64)
    }

    /// The simulated time (s) of a log time.
    pub fn seconds(&self, log_time: u64) -> f64 {
        log_time as f64 / self.ticks_per_second()
    }

    /// The text stored in the metadata, e.g. `1e9`.
    pub fn to_metadata(&self) -> String {
        format!("1e{}", self.exponent)
    }

    /// Parse the metadata text written by [`TimeScale::to_metadata`].
    pub fn from_metadata(text: &str) -> Option<TimeScale> {
        let exponent = text.strip_prefix("1e")?.parse().ok()?;
        TimeScale::from_exponent(exponent).ok()
    }
}

impl Default for TimeScale {
    fn default() -> Self {
        TimeScale::NATURAL
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Expected exponents follow from the rule by hand: spacing·10^k ≥ 1e3 and
    // duration·10^k ≤ 1e17.
    #[test]
    fn a_typical_run_keeps_nanoseconds() {
        // 10 s, 100 frames: spacing 0.1 s = 1e8 ns ≥ 1e3; 1e10 ns ≤ 1e17.
        assert_eq!(TimeScale::for_run(10.0, 100).unwrap().exponent(), 9);
    }

    #[test]
    fn a_nanosecond_run_is_stretched() {
        // 1e-9 s, 100 frames: spacing 1e-11 s needs 10^k ≥ 1e14.
        assert_eq!(TimeScale::for_run(1e-9, 100).unwrap().exponent(), 14);
    }

    #[test]
    fn a_century_run_is_compressed() {
        // 3.156e9 s (100 years): 10^k ≤ 1e17 / 3.156e9 = 3.2e7, so k = 7.
        assert_eq!(TimeScale::for_run(3.156e9, 100).unwrap().exponent(), 7);
    }

    #[test]
    fn log_time_rounds_to_nearest_tick() {
        let scale = TimeScale::NATURAL;
        assert_eq!(scale.log_time(0.0).unwrap(), 0);
        assert_eq!(scale.log_time(1.5e-9).unwrap(), 2);
        assert_eq!(scale.log_time(2.0).unwrap(), 2_000_000_000);
        assert!(scale.log_time(-1.0).is_err());
        assert!(scale.log_time(f64::NAN).is_err());
        // 2^32 s is past Foxglove's Timestamp range.
        assert!(scale.log_time(4.3e9).is_err());
    }

    #[test]
    fn bad_plans_are_input_errors() {
        assert!(matches!(TimeScale::for_run(0.0, 10), Err(Error::Input(_))));
        assert!(matches!(
            TimeScale::for_run(f64::INFINITY, 10),
            Err(Error::Input(_))
        ));
        assert!(matches!(TimeScale::for_run(1.0, 0), Err(Error::Input(_))));
    }

    #[test]
    fn metadata_text_round_trips() {
        let scale = TimeScale::from_exponent(14).unwrap();
        assert_eq!(scale.to_metadata(), "1e14");
        assert_eq!(TimeScale::from_metadata("1e14"), Some(scale));
        assert_eq!(TimeScale::from_metadata("1000"), None);
    }
}
