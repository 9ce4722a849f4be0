//! `edgas study`: run a study file's every (grid point, rule, method,
//! replica), in parallel, resuming finished runs; write study.json,
//! study.csv, curves.csv, study.svg and curves.svg; print the table.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use edgas::observe;
use edgas::study::{self, execute, report, slurm};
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
    /// Run only the runs of array task K (docs/slurm.md) and write only
    /// their folders: no report.
    #[arg(long, value_name = "K", conflicts_with_all = ["merge", "slurm", "slurm_status"])]
    pub only: Option<usize>,
    /// Run nothing: write the report from the run folders. Missing or
    /// failed runs are listed by task index (exit status 1), and the
    /// report is still written, marked partial (`complete: false`).
    #[arg(long, conflicts_with_all = ["slurm", "slurm_status", "force"])]
    pub merge: bool,
    /// Write <output.dir>/slurm/ (frozen study, manifest.json, array.sbatch,
    /// merge.sbatch) and submit the tasks of unfinished runs with sbatch.
    #[arg(long, conflicts_with = "slurm_status")]
    pub slurm: bool,
    /// With --slurm: write the files, submit nothing.
    #[arg(long, requires = "slurm")]
    pub dry_run: bool,
    /// Done, running and failed runs from the run folders and Slurm.
    #[arg(long)]
    pub slurm_status: bool,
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
    let spinner = super::progress::table_build_spinner(chatty);
    let study = study::prepare(&args.file, &args.set, Some(&spinner))?;
    let mut specs = study.runs()?;
    if args.slurm {
        return super::study_slurm::submit(&args, &study, &specs);
    }
    if args.slurm_status {
        return super::study_slurm::status(&args, &study, &specs);
    }
    if args.merge {
        return super::study_slurm::merge(&args, &study, &specs);
    }
    if let Some(k) = args.only {
        let tasks = slurm::tasks(&study, &specs);
        let Some(mine) = tasks.get(k) else {
            return Err(Error::input(format!(
                "--only {k}: {} has {} array tasks (0 … {}) of {} runs per task",
                args.file.display(),
                tasks.len(),
                tasks.len().saturating_sub(1),
                study.plan.slurm.runs_per_task
            )));
        };
        specs = mine.iter().map(|&i| specs[i].clone()).collect();
    }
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
    if let Some(k) = args.only {
        let missing = records.iter().filter(|r| r.is_none()).count();
        if !args.quiet {
            println!(
                "task {k}: {} of {} runs finished ({reused} reused from earlier)",
                specs.len() - missing,
                specs.len()
            );
        }
        if stop.load(Ordering::Relaxed) {
            return Ok(super::run::exit_interrupted(
                which.load(Ordering::Relaxed) as i32
            ));
        }
        if missing > 0 {
            return Err(Error::internal(format!(
                "task {k}: {missing} runs did not finish"
            )));
        }
        return Ok(0);
    }
    let built = report::build(&study, &specs, records);
    let text = write_report(&study, &built)?;
    let dir = &study.plan.dir;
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

/// Write study.json, study.csv, curves.csv and the plots; study.json's text.
pub fn write_report(study: &study::Study, built: &report::StudyReport) -> Result<String> {
    let json = built.to_json(study);
    let text = serde_json::to_string_pretty(&json).expect("JSON") + "\n";
    let dir = &study.plan.dir;
    observe::write_atomically(&dir.join("study.json"), text.as_bytes())?;
    observe::write_atomically(&dir.join("study.csv"), built.runs_csv(study).as_bytes())?;
    observe::write_atomically(&dir.join("curves.csv"), built.curves_csv(study).as_bytes())?;
    super::study_plot::write_plots(study, built, dir)?;
    Ok(text)
}
