//! The `edgas` command line: parse, call the library, print. No physics here.

mod cli;

use clap::{Parser, Subcommand};

/// edgas: event-driven simulation of granular gases with geometry-corrected
/// collision rules.
#[derive(Parser)]
#[command(name = "edgas", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Solve one soft-sphere collision exactly and print its outcome.
    Collide(cli::contact::CollideArgs),
    /// Solve many collisions over eccentricity (and speed) in parallel.
    Sweep(cli::contact::SweepArgs),
    /// Build, check and inspect collision-rule tables.
    Table(cli::table::TableArgs),
    /// Run a scenario file: the event-driven engine or DSMC, as its [scene] kind says.
    Run(cli::run::RunArgs),
    /// Run a study: every grid point, rule, method and replica of its [study]
    /// section, in parallel, with error bars (`compare` is an alias).
    #[command(visible_alias = "compare")]
    Study(cli::study::StudyArgs),
    /// Export a scenario's gas to another code: `export lammps FILE DIR`.
    Export(cli::export::ExportArgs),
    /// Summarise an MCAP log: topics, schemas, counts, time range, metadata.
    Inspect(cli::inspect::InspectArgs),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    // Every command returns its exit status; only here does the process exit.
    let result = match cli.command {
        Command::Collide(args) => cli::contact::collide(args).map(|()| 0),
        Command::Sweep(args) => cli::contact::sweep(args).map(|()| 0),
        Command::Table(args) => cli::table::table(args).map(|()| 0),
        Command::Run(args) => cli::run::run(args),
        Command::Inspect(args) => cli::inspect::inspect(args).map(|()| 0),
        Command::Export(args) => cli::export::export(args).map(|()| 0),
        Command::Study(args) => cli::study::study(args),
    };
    let code = match result {
        Ok(code) => code,
        Err(error) => {
            eprintln!("edgas: {error}");
            error.exit_code()
        }
    };
    std::process::ExitCode::from(u8::try_from(code).unwrap_or(1))
}
