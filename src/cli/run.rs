//! `edgas run`.

use edgas::Result;

#[derive(clap::Args)]
pub struct RunArgs {}

pub fn run(_args: RunArgs) -> Result<()> {
    Err(edgas::Error::internal("run: not yet implemented"))
}
