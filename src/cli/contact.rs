//! `edgas collide` and `edgas sweep`.

use edgas::Result;

#[derive(clap::Args)]
pub struct CollideArgs {}

#[derive(clap::Args)]
pub struct SweepArgs {}

pub fn collide(_args: CollideArgs) -> Result<()> {
    Err(edgas::Error::internal("collide: not yet implemented"))
}

pub fn sweep(_args: SweepArgs) -> Result<()> {
    Err(edgas::Error::internal("sweep: not yet implemented"))
}
