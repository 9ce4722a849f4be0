//! `edgas study`: run a study file's every (grid point, rule, method,
//! replica), in parallel, resuming finished runs; write study.json,
//! study.csv, curves.csv, study.svg and curves.svg; print the table.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use edgas::observe;
use edgas::study::{self, execute, report};
use edgas::{Error, Result};

#[derive(clap::Args)]
pub struct StudyArgs {
    /// The study file: a scenario with a [study] section.
    pub file: PathBuf,
    /// Override a key, e.g. `--set study.replicas=4` or `--set scene.particles=4000`
    /// (applied to every run). Repeatable.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
    /// Worker threads (default: every core). Each run is single-threaded;
    /// the results do not depend on this number.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Print study.json on stdout, and nothing else.
    #[arg(long)]
    pub json: bool,
    /// No progress bar and no table.
    #[arg(long)]
    pub quiet: bool,
    /// Redo every run, finished ones included.
    #[arg(long)]
    pub force: bool,
}

pub fn study(args: StudyArgs) -> Result<i32> {
    let jobs = match args.jobs {
        Some(0) => {
            return Err(Error::input("--jobs 0: allowed 1 or more worker threads"));
        }
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let chatty = !args.quiet && !args.json;
    let study = study::prepare(&args.file, &args.set, chatty)?;
    let specs = study.runs()?;
    let stop = Arc::new(AtomicBool::new(false));
    let which = Arc::new(AtomicUsize::new(0));
    super::run::catch_signals(&stop, &which)?;
    let bar = (chatty && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(specs.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} runs (ETA {eta})",
            )
            .expect("valid template"),
        );
        bar
    });
    let progress = |done: usize, _total: usize| {
        if let Some(bar) = &bar {
            bar.set_position(done as u64);
        }
    };
    let options = execute::Options {
        jobs,
        force: args.force,
    };
    let records = execute::execute_all(&study, &specs, options, &stop, &progress)?;
    if let Some(bar) = &bar {
        bar.finish_and_clear();
    }
    let reused = records.iter().flatten().filter(|r| r.reused).count();
    let built = report::build(&study, &specs, records);
    let json = built.to_json(&study);
    let text = serde_json::to_string_pretty(&json).expect("JSON") + "\n";
    let dir = &study.plan.dir;
    observe::write_atomically(&dir.join("study.json"), text.as_bytes())?;
    observe::write_atomically(&dir.join("study.csv"), built.runs_csv(&study).as_bytes())?;
    observe::write_atomically(&dir.join("curves.csv"), built.curves_csv(&study).as_bytes())?;
    super::study_plot::write_plots(&study, &built, dir)?;
    if args.json {
        print!("{text}");
    } else if !args.quiet {
        print!("{}", built.table(&study));
        println!(
            "{} runs ({} reused from earlier), outputs in {}",
            specs.len() - built.missing.len(),
            reused,
            dir.display()
        );
    }
    if stop.load(Ordering::Relaxed) {
        let signal = which.load(Ordering::Relaxed) as i32;
        eprintln!(
            "edgas: interrupted by signal {signal}: {} of {} runs finished and kept; run the same command again to complete the rest",
            specs.len() - built.missing.len(),
            specs.len()
        );
        return Ok(super::run::exit_interrupted(signal));
    }
    let storms = built
        .runs
        .iter()
        .filter(|r| r.record.summary["stop_reason"] == "event_storm")
        .count();
    if storms > 0 {
        eprintln!(
            "edgas: {storms} runs stopped at an event storm (inelastic collapse) and were fitted up to it; see study.json runs[].stop_reason, and use the TC model (rule.tc > 0)"
        );
        return Ok(super::run::EXIT_EVENT_STORM);
    }
    if !built.missing.is_empty() {
        return Err(Error::internal(format!(
            "{} runs did not finish",
            built.missing.len()
        )));
    }
    Ok(0)
}
