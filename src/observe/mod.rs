//! Observers and outputs: moments of the velocity distribution, the CSV
//! time series, the run summary, state files, and MCAP trajectory logs.
//! Nothing here depends on the event engine's internals, so a DSMC sampler
//! can reuse all of it: the engine's [`crate::engine::Observer`] adapter is
//! [`TimeSeries`].

pub mod files;
pub mod mcap_inspect;
pub mod mcap_log;
pub mod mcap_options;
pub mod mcap_read;
pub mod mcap_records;
pub mod mcap_run;
pub mod mcap_sampling;
pub mod mcap_scene;
pub mod mcap_time;
pub mod mcap_wire;
mod mcap_worker;
pub mod moments;
pub mod summary;
pub mod timeseries;
pub mod velocity_sums;

pub use files::{read_state_csv, write_atomically, write_state_csv};
pub use moments::{Moments, measure};
pub use summary::Summary;
pub use timeseries::{Row, TimeSeries};
pub use velocity_sums::VelocitySums;
