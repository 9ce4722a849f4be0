//! edgas: an event-driven simulator of granular gases.
//!
//! The pipeline (see docs/architecture.md and README.md):
//! a material and force law feed the [`contact`] solver, which computes one
//! soft-sphere collision exactly (Müller, Krenkel & Pöschel, PRE 85, 041306,
//! 2012); its outcomes are tabulated into a collision-rule table; the
//! [`engine`] runs hard spheres in a periodic box with a pluggable collision
//! rule; observers write statistics, CSV and plots.
//!
//! Kernels ([`contact`], [`theory`]) take plain numbers; the engine is the
//! only code that mutates particle state; the binary holds no physics.

pub mod contact;
pub mod dsmc;
pub mod engine;
pub mod error;
pub mod format;
pub mod material;
pub mod observe;
pub mod pages;
/// SVG figures of the reports (study plots, tick choice), built from plain data.
pub mod report;
pub mod rule;
pub mod scenario;
pub mod study;
pub mod theory;

pub use error::{Error, Result};
