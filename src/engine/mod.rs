//! Event-driven engine for equal smooth hard spheres in a periodic cube
//! (docs/engine.md).
//!
//! Vocabulary: a *pair event* is what happens when two spheres touch
//! ([`PairEvent`]): a collision under an instantaneous rule; under a
//! delayed rule (the geometric rule) a *hold* starts: the pair is *held*
//! for τ*, moving rigidly, then *released*, or released early by a
//! *conflict* with a third sphere. (Held pairs are the hard-sphere
//! engine's bookkeeping; the soft-sphere contact itself is
//! [`crate::contact`].)
//!
//! - [`state`]: one 64-byte record per particle, with lazy positions;
//! - [`cells`]: the cell grid (edge ≥ σ) with per-cell lists, and the walk
//!   over a held pair's box of cells;
//! - [`hold_grid`]: the coarse grid of held pairs' members (delayed rules);
//! - [`conflict`]: when a third sphere touches a member of a held pair;
//! - [`queue`], [`calendar`]: one entry per particle, in a calendar
//!   queue (the default), a heap over blocks of 16 particles or an indexed
//!   4-ary heap (measured: BENCHMARKS.md);
//! - [`prediction`]: the pure kernels (stable collision root, cell exit)
//!   and the [`prediction::Candidate`] scans improve;
//! - [`collision_rule`]: collision rules, generic (constant ε with the TC
//!   model, central, geometric); the rule tables behind them are
//!   [`crate::rule`];
//! - [`observer`]: the snapshot observers see at each sample;
//! - [`event_loop`]: the engine and its run loop (samples and frames on a
//!   [`event_loop::Schedule`]), free flight, and held pairs
//!   (`event_loop/delayed/`).

pub mod calendar;
pub mod cells;
pub mod collision_rule;
pub mod conflict;
pub mod event_loop;
pub mod hold_grid;
pub mod observer;
pub mod prediction;
pub mod queue;
pub mod state;

pub use collision_rule::{CentralRule, CollisionRule, ConstantRestitution, GeometricRule};
pub use event_loop::{
    DefaultQueue, Engine, PairEvent, RunPlan, RunReport, StopAt, StopReason, StormCriterion,
    SystemGeometry, check_geometry,
};
pub use observer::{CollisionEvent, CollisionWatcher, Counters, Observer, Snapshot};
pub use state::Particles;
