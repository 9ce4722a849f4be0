//! Subcommands of the binary, one module each.

pub mod compare;
pub mod compare_plot;
pub mod contact;
pub mod contact_plot;
pub mod inspect;
pub mod model_args;
pub mod run;
pub mod table;
