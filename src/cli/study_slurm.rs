//! `edgas study FILE --slurm [--dry-run]`, `--merge` and `--slurm-status`
//! (docs/slurm.md).

use edgas::study::{RunSpec, Study, report, runs, slurm};
use edgas::{Error, Result};

use super::study::StudyArgs;

/// `--merge`: the report from the run folders, nothing run. Missing or
/// unreadable runs are listed by array task and give exit status 1; the
/// report is written all the same, with `complete: false`.
pub fn merge(args: &StudyArgs, study: &Study, specs: &[RunSpec]) -> Result<i32> {
    let mut unreadable = Vec::new();
    let records = specs
        .iter()
        .map(|spec| match runs::finished(spec) {
            Ok(r) => r,
            Err(e) => {
                unreadable.push(e.to_string());
                None
            }
        })
        .collect::<Vec<_>>();
    let missing: Vec<usize> = records
        .iter()
        .enumerate()
        .filter(|(_, r)| r.is_none())
        .map(|(k, _)| k)
        .collect();
    let built = report::build(study, specs, records);
    let text = super::study::write_report(study, &built)?;
    if args.json {
        print!("{text}");
    } else if !args.quiet {
        print!("{}", built.table(study));
        println!(
            "merged {} of {} runs, outputs in {}",
            specs.len() - missing.len(),
            specs.len(),
            study.plan.dir.display()
        );
    }
    if missing.is_empty() {
        return Ok(0);
    }
    for why in &unreadable {
        eprintln!("edgas: {why}");
    }
    let mut by_task: Vec<(usize, Vec<String>)> = Vec::new();
    for &k in &missing {
        let t = slurm::task_of(study, k);
        let spec = &specs[k];
        let name = format!(
            "{} replica {}",
            study.prepared[spec.configuration].configuration.folder(),
            spec.replica
        );
        match by_task.last_mut() {
            Some((last, names)) if *last == t => names.push(name),
            _ => by_task.push((t, vec![name])),
        }
    }
    let tasks: Vec<usize> = by_task.iter().map(|(t, _)| *t).collect();
    eprintln!(
        "edgas: merge: {} of {} runs missing or failed, in array tasks {}: {}; study.json is marked partial (complete: false); submit them again with `edgas study {} --slurm`",
        missing.len(),
        specs.len(),
        slurm::array_list(&tasks),
        by_task
            .iter()
            .map(|(t, names)| format!("task {t} ({})", names.join(", ")))
            .collect::<Vec<_>>()
            .join(", "),
        args.file.display()
    );
    Ok(1)
}

/// `--slurm [--dry-run]`: write `<output.dir>/slurm/` and, without
/// `--dry-run`, submit the array (the tasks with unfinished runs only)
/// and the merge after it.
pub fn submit(args: &StudyArgs, study: &Study, specs: &[RunSpec]) -> Result<i32> {
    refuse_while_active(args, study)?;
    let cwd =
        std::env::current_dir().map_err(|e| Error::internal(format!("the current folder: {e}")))?;
    let exe = std::env::current_exe()
        .map_err(|e| Error::internal(format!("the edgas binary's path: {e}")))?;
    let written = slurm::write(study, specs, &cwd, &exe)?;
    let say = !args.quiet;
    if say {
        println!(
            "{} runs in {} array tasks ({} per task), one CPU each",
            specs.len(),
            written.tasks,
            study.plan.slurm.runs_per_task
        );
        println!("time per task: {}", written.time);
        println!("memory per task: {}", written.memory);
        println!(
            "wrote {}/: study.toml (frozen), manifest.json, array.sbatch, merge.sbatch, logs/",
            written.folder.display()
        );
    }
    let todo = slurm::unfinished_tasks(study, specs);
    if args.dry_run {
        if say {
            println!(
                "dry run: nothing submitted; the tasks to submit: {}",
                if todo.is_empty() {
                    "none".into()
                } else {
                    slurm::array_list(&todo)
                }
            );
        }
        return Ok(0);
    }
    if todo.is_empty() {
        if say {
            println!(
                "every run is finished: nothing submitted; `edgas study {} --merge` writes the report",
                written.frozen.display()
            );
        }
        return Ok(0);
    }
    let throttle = study
        .plan
        .slurm
        .max_parallel
        .map_or(String::new(), |t| format!("%{t}"));
    let array = slurm::sbatch(&[
        format!("--array={}{throttle}", slurm::array_list(&todo)),
        written.array.display().to_string(),
    ])?;
    let merge = slurm::sbatch(&[
        format!("--dependency=afterok:{array}"),
        written.merge.display().to_string(),
    ])?;
    slurm::record_jobs(&written.folder, &array, &merge, &todo)?;
    if say {
        println!(
            "submitted array job {array} (tasks {}) and merge job {merge} (after the array succeeds)",
            slurm::array_list(&todo)
        );
        println!(
            "watch: squeue -j {array},{merge}   or   edgas study {} --slurm-status",
            args.file.display()
        );
    } else {
        println!("{array} {merge}");
    }
    Ok(0)
}

/// `--slurm` while an earlier submission still has tasks (or its merge)
/// pending or running is refused: it would rewrite the frozen study under
/// them, and a second merge could run before they end.
fn refuse_while_active(args: &StudyArgs, study: &Study) -> Result<()> {
    let active = slurm::active_jobs(&study.plan.dir.join("slurm"));
    if active.is_empty() {
        return Ok(());
    }
    let ids: Vec<&str> = active.iter().map(|j| j.id.as_str()).collect();
    let what: Vec<String> = active
        .iter()
        .map(|j| {
            if j.merge {
                format!("merge job {}", j.id)
            } else {
                format!("array job {} (tasks {})", j.id, slurm::array_list(&j.tasks))
            }
        })
        .collect();
    Err(Error::input(format!(
        "{}: --slurm: an earlier submission is not finished: {} still pending or running; submitting again would rewrite {}/slurm/ under it. Wait for it (`squeue -j {}`) or cancel it (`scancel {}`), then run --slurm again",
        args.file.display(),
        what.join(", "),
        study.plan.dir.display(),
        ids.join(","),
        ids.join(" ")
    )))
}

/// `--slurm-status`: done, running, pending and failed runs.
pub fn status(args: &StudyArgs, study: &Study, specs: &[RunSpec]) -> Result<i32> {
    let tasks = slurm::tasks(study, specs);
    let done: Vec<bool> = specs
        .iter()
        .map(|s| matches!(runs::finished(s), Ok(Some(_))))
        .collect();
    let folder = study.plan.dir.join("slurm");
    let jobs = slurm::recorded_jobs(&folder);
    // The newest submission's state of each task.
    let mut state: Vec<Option<String>> = vec![None; tasks.len()];
    let mut merge_state = None;
    for (array, merge) in &jobs {
        for (t, s) in slurm::job_states(array) {
            if let Some(t) = t.filter(|&t| t < tasks.len()) {
                state[t] = Some(s);
            }
        }
        merge_state = slurm::job_states(merge).into_iter().next().map(|(_, s)| s);
    }
    let (mut n_done, mut running, mut pending, mut failed, mut unsubmitted) =
        (0, Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (t, runs) in tasks.iter().enumerate() {
        let finished = runs.iter().filter(|&&k| done[k]).count();
        n_done += finished;
        if finished == runs.len() {
            continue;
        }
        match state[t].as_deref() {
            Some("RUNNING" | "COMPLETING" | "CONFIGURING") => running.push(t),
            Some("PENDING" | "REQUEUED" | "SUSPENDED") => pending.push(t),
            Some(_) => failed.push(t),
            None if jobs.is_empty() => unsubmitted.push(t),
            None => failed.push(t),
        }
    }
    // unfinished runs of the tasks in `list`
    let count = |list: &[usize]| {
        list.iter()
            .map(|&t| tasks[t].iter().filter(|&&k| !done[k]).count())
            .sum::<usize>()
    };
    let show = |list: &[usize]| {
        if list.is_empty() {
            String::new()
        } else {
            format!(" (tasks {})", slurm::array_list(list))
        }
    };
    println!(
        "{}: {} runs in {} array tasks",
        args.file.display(),
        specs.len(),
        tasks.len()
    );
    println!("done: {n_done}");
    println!("running: {}{}", count(&running), show(&running));
    println!("pending: {}{}", count(&pending), show(&pending));
    println!(
        "failed: {}{}{}",
        count(&failed),
        show(&failed),
        if failed.is_empty() {
            String::new()
        } else {
            format!(
                ": logs in {}; submit again with `edgas study {} --slurm`",
                folder.join("logs").display(),
                args.file.display()
            )
        }
    );
    if !unsubmitted.is_empty() {
        println!(
            "not submitted: {}{}",
            count(&unsubmitted),
            show(&unsubmitted)
        );
    }
    if let Some((array, merge)) = jobs.last() {
        println!(
            "latest submission: array job {array}, merge job {merge} ({})",
            merge_state.unwrap_or_else(|| "unknown to Slurm".into())
        );
    }
    Ok(0)
}
