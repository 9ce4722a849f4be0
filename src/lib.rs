//! edgas: an event-driven simulator of granular gases whose collision rule
//! can be the classic constant coefficient of restitution or the exact map
//! of an isolated soft-sphere collision.
//!
//! The physics is that of the seed paper, P. Müller, D. Krenkel and
//! T. Pöschel, "Negative coefficient of normal restitution", Phys. Rev. E
//! 85, 041306 (2012); its equation numbers are used throughout. Units are
//! SI everywhere (m, kg, s, m/s, N/m, kg/s, Pa; temperature T = m⟨v²⟩/3 in
//! J). The conventions, the module layers and the geometric rule's contract
//! are in docs/architecture.md.
//!
//! # The pipeline
//!
//! ```text
//! contact ──► rule ──► engine (event-driven) ─┐
//!                  └─► dsmc (homogeneous) ────┴─► observe ──► study
//! ```
//!
//! 1. [`contact`]: one binary collision of two soft spheres (linear dashpot
//!    or viscoelastic Hertz, optionally with friction) integrated to
//!    about 1e-10 ([`contact::solve`], Eqs. 6 and 28 of the seed paper).
//! 2. [`rule`]: the solver's outcomes tabulated on an (e, v) grid
//!    ([`rule::build()`], [`rule::RuleTable`]) and the run-ready rules
//!    (constant ε, central ε(v_n), geometric, normal-only) of
//!    [`rule::resolved`].
//! 3. [`engine`]: equal smooth hard spheres in a periodic cube, events in a
//!    calendar queue, the geometric rule's delayed releases and conflicts
//!    ([`engine::Engine`], [`engine::CollisionRule`]).
//! 4. [`dsmc`]: the same scene as a homogeneous gas of velocities only
//!    ([`dsmc::Dsmc`]), the fast way to the kinetic-theory answer.
//! 5. [`observe`]: velocity moments, the time series, the run summary,
//!    state files and MCAP trajectory logs ([`observe::mcap_read::read_log`]).
//! 6. [`study`]: many independent runs of a study file, a cooling fit per
//!    run and means with standard errors per configuration
//!    ([`study::prepare`]).
//!
//! Around them: [`scenario`] reads a scenario file and runs it
//! ([`scenario::load`], [`run::simulate()`]); [`theory`] holds the closed
//! forms (the seed paper's Eqs. 16–27, Haff's law, Enskog's collision
//! frequency); [`material`] the seed's Table I presets; [`report`] the SVG
//! figures, every axis with round labelled ticks (a study's estimates and
//! cooling curves, [`report::study_plot`]; ε_n^HS(e) of a sweep or a table,
//! [`report::restitution_plot`]); [`format`](mod@format) numbers for
//! messages; [`pages`] arrays on huge pages; [`error`] the one error type,
//! [`Error`].
//!
//! Kernels ([`contact`], [`theory`]) take plain numbers; the engine is the
//! only code that mutates particle state; the binary holds no physics.

pub mod contact;
pub mod dem;
pub mod dsmc;
pub mod engine;
pub mod error;
pub mod format;
pub mod material;
pub mod observe;
pub mod pages;
/// SVG figures (study plots, restitution curves, tick choice), built from plain data.
pub mod report;
pub mod rule;
pub mod run;
pub mod scenario;
pub mod study;
pub mod theory;

pub use error::{Error, Result};
