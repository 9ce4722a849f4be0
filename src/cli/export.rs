//! `edgas export lammps FILE.toml DIR`: the LAMMPS input of a scenario's
//! gas (src/dem/export.rs); `lmp -in in.lammps` inside DIR needs nothing
//! else.

use std::path::PathBuf;

use edgas::Result;
use edgas::dem::export;
use edgas::scenario;

#[derive(clap::Args)]
pub struct ExportArgs {
    #[command(subcommand)]
    pub target: Target,
}

#[derive(clap::Subcommand)]
pub enum Target {
    /// Write DIR/in.lammps and DIR/data.lammps: the scenario's gas as a
    /// soft-sphere DEM in LAMMPS (pair_style granular, smooth spheres,
    /// limit_damping), from the engine's initial state for the seed.
    Lammps(LammpsArgs),
}

#[derive(clap::Args)]
pub struct LammpsArgs {
    /// The scenario file (TOML, version = 1); any scene kind.
    pub file: PathBuf,
    /// The folder to write in.lammps and data.lammps into.
    pub dir: PathBuf,
    /// Override or add a scenario key, as for `edgas run`. Repeatable.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
}

pub fn export(args: ExportArgs) -> Result<()> {
    match args.target {
        Target::Lammps(args) => {
            let scenario = scenario::load(&args.file, &args.set)?;
            let plan = export::write(&scenario, &args.dir)?;
            println!(
                "wrote {} and {} in {}: {}{} steps of {:e} s (τ_c = {:e} s / {}), t_end = {:e} s",
                export::INPUT_NAME,
                export::DATA_NAME,
                args.dir.display(),
                if plan.target_collisions_per_particle.is_some() {
                    "at most "
                } else {
                    ""
                },
                plan.steps,
                plan.timestep,
                plan.contact_time,
                scenario.dem.steps_per_contact,
                plan.steps as f64 * plan.timestep
            );
            println!(
                "run it: cd {} && lmp -in {}",
                args.dir.display(),
                export::INPUT_NAME
            );
            Ok(())
        }
    }
}
