//! [`study_plot`](crate::report::study_plot) draws the two figures of
//! `edgas study` (the estimates with their standard errors, and the mean
//! cooling curves with their bands);
//! [`restitution_plot`](crate::report::restitution_plot) the curves
//! ε_n^HS(e) of `edgas sweep --plot` and `edgas table plot`;
//! [`ticks`](crate::report::ticks) chooses round tick values and labels for
//! any axis, and [`ticked`](crate::report::ticked) makes them a plotters
//! coordinate; [`svg_text`](crate::report::svg_text) reads a figure's text
//! back, for the checks that its axes are labelled. Nothing here reads the
//! simulation's types: callers pass numbers and labels, and get SVG text
//! back.

// The module's summary line is its doc comment in lib.rs; the text above
// follows it in the rendered documentation.

pub mod restitution_plot;
pub mod study_plot;
pub mod svg_text;
pub mod ticked;
pub mod ticks;
