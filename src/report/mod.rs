//! [`ticks`](crate::report::ticks) chooses round tick values and labels
//! for any axis. Nothing here reads the simulation's types: callers pass
//! numbers and labels.

// The module's summary line is its doc comment in lib.rs; the text above
// follows it in the rendered documentation.

pub mod ticks;
