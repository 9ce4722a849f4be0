//! Event-driven engine for equal smooth hard spheres in a periodic cube
//! (docs/engine.md).
//!
//! - [`state`]: one 64-byte record per particle, with lazy positions;
//! - [`cells`]: the cell grid (edge ≥ σ) with per-cell lists;
//! - [`contact_grid`]: the coarse grid of pairs in contact (delayed rules);
//! - [`conflict`]: when a third sphere touches a member of a pair in contact;
//! - [`queue`], [`calendar`]: one entry per particle, in a calendar
//!   queue (the default), a heap over blocks of 16 particles or an indexed
//!   4-ary heap (measured: BENCHMARKS.md);
//! - [`prediction`]: the pure kernels (stable collision root, cell exit);
//! - [`rule`]: collision rules, generic (constant ε with the TC model);
//! - [`observer`]: the snapshot observers see at each sample;
//! - [`event_loop`]: the loop itself.

pub mod calendar;
pub mod cells;
pub mod conflict;
pub mod contact_grid;
pub mod event_loop;
pub mod observer;
pub mod prediction;
pub mod queue;
pub mod rule;
pub mod state;

pub use event_loop::{
    DefaultQueue, Engine, RunPlan, RunReport, StopAt, StopReason, StormCriterion, SystemGeometry,
    check_geometry,
};
pub use observer::{CollisionEvent, CollisionWatcher, Counters, Observer, Snapshot};
pub use rule::{CentralRule, CollisionRule, ConstantRestitution, GeometricRule};
pub use state::Particles;
