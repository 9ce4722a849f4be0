//! Subcommands of the binary, one module each.

pub mod contact;
pub mod export;
pub mod inspect;
pub mod model_args;
pub mod progress;
pub mod run;
pub mod study;
pub mod study_plot;
pub mod study_slurm;
pub mod table;
