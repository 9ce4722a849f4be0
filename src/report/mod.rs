//! [`study_plot`](crate::report::study_plot) draws the two figures of
//! `edgas study` (the estimates with their standard errors, and the mean
//! cooling curves with their bands); [`ticks`](crate::report::ticks)
//! chooses round tick values and labels for any axis, and
//! [`ticked`](crate::report::ticked) makes them a plotters coordinate. Nothing here reads
//! the simulation's types: callers pass numbers and labels, and get SVG
//! text back.

// The module's summary line is its doc comment in lib.rs; the text above
// follows it in the rendered documentation.

pub mod study_plot;
pub mod ticked;
pub mod ticks;
