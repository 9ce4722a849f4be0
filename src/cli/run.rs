//! `edgas run`: run a scenario file (event-driven engine or DSMC).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use edgas::engine::StopReason;
use edgas::run::{self, engine::write_outputs, logging::RunLogging};
use edgas::scenario;
use edgas::{Error, Result};
use signal_hook::consts::{SIGINT, SIGTERM};

/// Exit status of a run that a physical outcome stopped early (an event
/// storm: inelastic collapse without the TC model). Outputs up to the storm
/// are written. Distinct from 1 (internal failure) and 2 (bad input).
pub const EXIT_EVENT_STORM: i32 = 3;

/// Exit status of a run stopped by SIGINT or SIGTERM after writing its
/// outputs and closing its log: 128 + the signal number (130, 143), as a
/// shell reports a process killed by that signal.
pub fn exit_interrupted(signal: i32) -> i32 {
    128 + signal
}

/// SIGINT and SIGTERM raise `stop` (the engine's stop flag) and record the
/// signal in `which`; a second one while `stop` is raised ends the process
/// at once with 128 + the signal.
pub fn catch_signals(stop: &Arc<AtomicBool>, which: &Arc<AtomicUsize>) -> Result<()> {
    for signal in [SIGINT, SIGTERM] {
        let fail = |e: std::io::Error| Error::internal(format!("installing a signal handler: {e}"));
        signal_hook::flag::register_conditional_shutdown(
            signal,
            exit_interrupted(signal),
            Arc::clone(stop),
        )
        .map_err(fail)?;
        signal_hook::flag::register_usize(signal, Arc::clone(which), signal as usize)
            .map_err(fail)?;
        signal_hook::flag::register(signal, Arc::clone(stop)).map_err(fail)?;
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct RunArgs {
    /// The scenario file (TOML, version = 1).
    pub file: PathBuf,
    /// Override or add a scenario key with a TOML value, e.g.
    /// `--set scene.particles=4000 --set 'output.dir="out/x"'`. Repeatable.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
    /// Print summary.json to stdout, and nothing else.
    #[arg(long)]
    pub json: bool,
    /// No progress bar and no human-readable report.
    #[arg(long)]
    pub quiet: bool,
}

/// Returns the exit status: 0, 3 after an event storm, 128 + signal after
/// SIGINT or SIGTERM (outputs written up to then in every case).
pub fn run(args: RunArgs) -> Result<i32> {
    let scenario = scenario::load(&args.file, &args.set)?;
    if scenario.method == scenario::Method::Dem {
        return run_dem(&scenario, &args);
    }
    // Tables and curves before the output folder: a table that does not
    // match is bad input, reported before anything is written.
    let spinner = super::progress::table_build_spinner(!args.quiet);
    let rule = run::resolve_rule(&scenario, Some(&spinner))?;
    run::check_output(&scenario)?;
    // A rule that reads a table attaches the table's provenance to the log.
    let provenance = match &rule {
        edgas::rule::resolved::ResolvedRule::Geometric { table, .. }
        | edgas::rule::resolved::ResolvedRule::NormalOnly { table, .. } => Some(
            serde_json::to_string_pretty(&table.provenance)
                .map_err(|e| edgas::Error::internal(format!("rule table provenance: {e}")))?,
        ),
        _ => None,
    };
    let logging = RunLogging::open(&scenario, provenance.as_deref())?;
    let stop = Arc::new(AtomicBool::new(false));
    let which = Arc::new(AtomicUsize::new(0));
    catch_signals(&stop, &which)?;

    // Progress in collisions (or in milliseconds of simulated time).
    let (total, unit) = match scenario.target_collisions() {
        Some(total) => (total, "collisions"),
        None => (
            (scenario.run_time().unwrap_or(0.0) * 1e3).ceil() as u64,
            "ms simulated",
        ),
    };
    let bar = (!args.quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(total.max(1));
        let template = format!("{{spinner}} [{{elapsed_precise}}] {{wide_bar}} {{human_pos}}/{{human_len}} {unit} ({{per_sec}}, ETA {{eta}})");
        bar.set_style(indicatif::ProgressStyle::with_template(&template).expect("valid template"));
        bar
    });
    let mut progress = |fraction: f64| {
        if let Some(bar) = &bar {
            bar.set_position((fraction.clamp(0.0, 1.0) * total as f64) as u64);
        }
    };
    if scenario.method == scenario::Method::Dsmc {
        return run_dsmc(&scenario, &rule, &args, &mut progress, bar.as_ref());
    }
    let (outcome, collisions) = run::engine::simulate_logged(
        &scenario,
        &rule,
        logging.as_ref(),
        Some(&stop),
        &mut progress,
    )?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let interrupted = outcome.stop == StopReason::Interrupted;
    if let Some(logging) = logging {
        logging.finish(collisions, interrupted)?;
    }
    write_outputs(&scenario, &outcome)?;

    let s = &outcome.summary;
    if args.json {
        print!("{}", s.to_json());
    } else if !args.quiet {
        println!(
            "{} collisions (C = {:.3}) in {:.4} s simulated, {:.3} s wall, {:.3e} collisions/s",
            s.collisions,
            s.collisions_per_particle,
            s.simulated_time,
            s.wall_seconds,
            s.collisions_per_second
        );
        println!(
            "T: {:.6e} J -> {:.6e} J; energy dissipated {:.6e} J; a2 = {:.4}; pressure {:.6e} Pa",
            s.temperature_initial, s.temperature_final, s.energy_dissipated, s.a2, s.pressure
        );
        println!("outputs in {}", scenario.output_dir.display());
    }
    if interrupted {
        let signal = which.load(Ordering::Relaxed) as i32;
        eprintln!(
            "edgas: interrupted by signal {signal} at t = {:e} s; outputs (and the log) written up to then",
            outcome.summary.simulated_time
        );
        return Ok(exit_interrupted(signal));
    }
    if let StopReason::EventStorm {
        particle,
        time,
        collisions_in_window,
    } = outcome.stop
    {
        eprintln!(
            "edgas: event storm (inelastic collapse): particle {particle} collided {collisions_in_window} times within one initial mean free time ({:.3e} s) at t = {time:.6e} s; the run stopped there (outputs written). Use the TC model: rule.tc > 0.",
            outcome.mean_free_time
        );
        return Ok(EXIT_EVENT_STORM);
    }
    Ok(0)
}

/// `edgas run` of a DSMC scene: same outputs, summary without the keys a
/// homogeneous sampler cannot measure.
fn run_dsmc(
    scenario: &scenario::Scenario,
    rule: &edgas::rule::resolved::ResolvedRule,
    args: &RunArgs,
    progress: &mut dyn FnMut(f64),
    bar: Option<&indicatif::ProgressBar>,
) -> Result<i32> {
    let outcome = run::dsmc::simulate_dsmc_with_rule(scenario, rule, progress)?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    run::dsmc::write_dsmc_outputs(scenario, &outcome)?;
    let s = &outcome.summary;
    if args.json {
        print!("{}", outcome.summary_json());
    } else if !args.quiet {
        println!(
            "DSMC: {} collisions (C = {:.3}) in {:.4} s simulated, {:.3} s wall, {:.3e} collisions/s",
            s.collisions,
            s.collisions_per_particle,
            s.simulated_time,
            s.wall_seconds,
            s.collisions_per_second
        );
        println!(
            "T: {:.6e} J -> {:.6e} J; energy dissipated {:.6e} J; a2 = {:.4}",
            s.temperature_initial, s.temperature_final, s.energy_dissipated, s.a2
        );
        println!("outputs in {}", scenario.output_dir.display());
    }
    Ok(0)
}

/// `edgas run` of a DEM scene: LAMMPS runs the gas (its input and log in
/// `<output.dir>/lammps/`); the same outputs as the other methods.
fn run_dem(scenario: &scenario::Scenario, args: &RunArgs) -> Result<i32> {
    // Bad input (no LAMMPS) before anything is written.
    edgas::dem::check_command(&scenario.dem)?;
    run::check_output(scenario)?;
    let stop = Arc::new(AtomicBool::new(false));
    let which = Arc::new(AtomicUsize::new(0));
    catch_signals(&stop, &which)?;
    if !args.quiet && !args.json {
        eprintln!(
            "edgas: running LAMMPS (`{}`) in {}",
            scenario.dem.command.join(" "),
            scenario.output_dir.join("lammps").display()
        );
    }
    let outcome = edgas::dem::run::simulate_dem(scenario, Some(&stop))?;
    if outcome.interrupted {
        let signal = which.load(Ordering::Relaxed) as i32;
        eprintln!("edgas: interrupted by signal {signal}; LAMMPS stopped, no outputs written");
        return Ok(exit_interrupted(signal));
    }
    edgas::dem::run::write_dem_outputs(scenario, &outcome)?;
    let s = &outcome.summary;
    if args.json {
        print!("{}", outcome.summary_json(scenario));
    } else if !args.quiet {
        println!(
            "DEM: {} contact onsets (C = {:.3}) in {:.4} s simulated ({} steps of {:.3e} s), {:.3} CPU s, {:.3e} collisions per CPU s",
            s.collisions,
            s.collisions_per_particle,
            s.simulated_time,
            outcome.steps_run,
            outcome.plan.timestep,
            outcome.cpu_seconds,
            s.collisions_per_second
        );
        println!(
            "T_mech: {:.6e} J -> {:.6e} J",
            s.temperature_initial, s.temperature_final
        );
        if let Some(target) = outcome.plan.target_collisions_per_particle
            && s.collisions_per_particle < target
        {
            eprintln!(
                "edgas: warning: LAMMPS reached C = {:.3} of the requested {target} in its planned run; use run.time for a longer run",
                s.collisions_per_particle
            );
        }
        println!("outputs in {}", scenario.output_dir.display());
    }
    Ok(0)
}
