//! Subcommands of the binary, one module each.

pub mod contact;
pub mod inspect;
pub mod run;
