//! (to be written)

pub mod mcap_inspect;
pub mod mcap_log;
pub mod mcap_options;
pub mod mcap_read;
pub mod mcap_records;
pub mod mcap_sampling;
pub mod mcap_scene;
pub mod mcap_time;
pub mod mcap_wire;
mod mcap_worker;
