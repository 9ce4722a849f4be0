//! Collision rules and the collision-rule table (docs/geometric-rule.md, docs/rule-table.md).
//!
//! The table holds, for one pair of smooth spheres under one normal force
//! law, the contact solver's outcomes on a grid of eccentricity and impact
//! speed, in bounded smooth variables ([`rebuild`]) from which the outgoing
//! state of the geometric rule is rebuilt with momentum, pair angular
//! momentum and (elastic laws) energy conserved by construction.
//!
//! - [`grid`]: axes, the grazing-resolving eccentricity variable, stencils.
//! - [`rebuild`]: the outgoing state from the tabulated quantities.
//! - [`limit`]: law scales and the v → 0 limits used below VMIN.
//! - [`table`]: the table type and its lookup.
//! - [`nodes`]: the node values' storage (huge pages where granted).
//! - [`mod@build`]: parallel build with refinement to a target error.
//! - [`check`]: comparison with fresh solver runs, timings.
//! - [`mod@file`]: the versioned JSON file.
//! - [`central`]: ε(v_n) of a central collision (the `central` rule).
//! - [`cache`]: tables built for runs, cached by a hash of their inputs.
//! - [`resolved`]: run-ready rules and the per-collision map shared by the
//!   engine and DSMC.

pub mod build;
pub mod cache;
pub mod central;
pub mod check;
pub mod file;
pub mod grid;
pub mod limit;
pub mod nodes;
pub mod rebuild;
pub mod resolved;
pub mod table;

pub use build::{BuildOptions, build, eccentricity_of};
pub use table::{Collision, Diagnostics, Lookup, RuleTable};
