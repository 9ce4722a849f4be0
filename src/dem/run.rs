//! `method = "dem"`: run the scenario's gas in LAMMPS (the export's
//! input, in `<output.dir>/lammps/`) and turn its output into the same
//! time series and summary as the other methods.
//!
//! - Collisions are counted, not taken from Enskog: a contact onset is a
//!   pair in contact (distance < 2R) at step n and not at step n − 1. The
//!   contacts come every step through a FIFO (no file of that size is
//!   written) and are counted as they come.
//! - T_mech = 2(KE + U_el)/(3N) at each sample, with KE = Σ m v²/2 from
//!   LAMMPS and U_el the elastic energy of every overlapping pair
//!   (k ξ²/2, Eq. 21; (2/5) ρ_el ξ^{5/2}, Eq. 24–25). The total momentum
//!   is zero, so KE is the peculiar kinetic energy.
//! - A run to a requested C stops there: LAMMPS runs in chunks of one
//!   sample interval and, after each, waits on a second FIFO for edgas's
//!   answer (`variable done equal 0|1`), which edgas gives once it has
//!   counted that chunk's last step; the first sample with C ≥ the
//!   requested C is the last step LAMMPS runs and the last sample kept.
//!   The planned time ([`super::export::plan`]) is the upper bound.

use std::collections::HashSet;
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use super::export::{self, DemPlan};
use crate::observe::summary::{collisions_per_particle, per_second};
use crate::observe::timeseries::Row;
use crate::observe::{Summary, TimeSeries};
use crate::scenario::Scenario;
use crate::{Error, Result};

/// Summary keys a DEM run does not report: no events, cell crossings,
/// stale predictions or TC model; no pressure or Sonine a2 or minimum
/// separation (not measured from LAMMPS's output here); no eccentricity
/// histogram; the engine's memory per particle does not apply.
pub const ABSENT_KEYS: &[&str] = &[
    "min_separation",
    "pressure",
    "events",
    "cell_crossings",
    "stale_events",
    "tc_collisions",
    "a2",
    "eccentricity_histogram",
    "bytes_per_particle",
];

/// The FIFO LAMMPS writes its contacts into.
pub const FIFO_NAME: &str = "contacts.fifo";

/// A DEM run's results.
pub struct DemOutcome {
    pub summary: Summary,
    pub series: TimeSeries,
    pub plan: DemPlan,
    /// LAMMPS's cost (all ranks) plus the contact counting's CPU time.
    pub cpu_seconds: f64,
    /// LAMMPS's wall time, s.
    pub lammps_wall_seconds: f64,
    /// "LAMMPS (29 Sep 2021 - Update 2)", from its log.
    pub lammps_version: Option<String>,
    /// whether `stop` ended LAMMPS early (then nothing is to be kept).
    pub interrupted: bool,
    /// the steps LAMMPS ran (at most `plan.steps`; a run to C stops at
    /// the first chunk's end where the counted C reaches the target).
    pub steps_run: u64,
}

/// What the contact counter saw at each sample step.
#[derive(Clone, Copy, Debug, Default)]
struct Counted {
    step: u64,
    onsets: u64,
    elastic_energy: f64,
}

/// Read the contact stream: every step's pairs in contact; count onsets,
/// and at every `every`-th step the elastic energy of the pairs. `sampled`
/// is called with each sample once its step has been read whole.
fn count_contacts(
    reader: impl BufRead,
    every: u64,
    energy: &dyn Fn(f64) -> f64,
    sampled: &mut dyn FnMut(&Counted) -> std::result::Result<(), String>,
) -> std::result::Result<Vec<Counted>, String> {
    let mut lines = reader.lines();
    let mut next = || -> std::result::Result<Option<String>, String> {
        lines.next().transpose().map_err(|e| e.to_string())
    };
    let mut previous: HashSet<(u32, u32)> = HashSet::new();
    let mut current: HashSet<(u32, u32)> = HashSet::new();
    let mut onsets = 0u64;
    let mut out = Vec::new();
    let mut first = true;
    while let Some(line) = next()? {
        if !line.starts_with("ITEM: TIMESTEP") {
            return Err(format!("expected ITEM: TIMESTEP, found {line}"));
        }
        let step: u64 = next()?
            .ok_or("truncated")?
            .trim()
            .parse()
            .map_err(|e| format!("timestep: {e}"))?;
        let _ = next()?; // ITEM: NUMBER OF ENTRIES
        let count: usize = next()?
            .ok_or("truncated")?
            .trim()
            .parse()
            .map_err(|e| format!("entries: {e}"))?;
        for _ in 0..5 {
            next()?.ok_or("truncated header")?; // box bounds (4 lines), ITEM: ENTRIES
        }
        current.clear();
        let sample = step.is_multiple_of(every);
        let mut u = 0.0;
        for _ in 0..count {
            let line = next()?.ok_or("truncated entries")?;
            let mut words = line.split_whitespace();
            let mut id = || -> std::result::Result<u32, String> {
                let w = words.next().ok_or("short row")?;
                w.parse::<f64>()
                    .map(|x| x as u32)
                    .map_err(|e| format!("{w}: {e}"))
            };
            let (i, j) = (id()?, id()?);
            let pair = (i.min(j), i.max(j));
            if sample {
                let d: f64 = words
                    .next()
                    .ok_or("no distance")?
                    .parse()
                    .map_err(|e| format!("distance: {e}"))?;
                u += energy(d);
            }
            if !first && !previous.contains(&pair) {
                onsets += 1;
            }
            current.insert(pair);
        }
        first = false;
        std::mem::swap(&mut previous, &mut current);
        if sample {
            let counted = Counted {
                step,
                onsets,
                elastic_energy: u,
            };
            sampled(&counted)?;
            out.push(counted);
        }
    }
    Ok(out)
}

/// `ke.dat` of `fix ave/time`: (step, KE) rows.
fn read_kinetic_energy(path: &Path) -> Result<Vec<(u64, f64)>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::internal(format!("{}: {e}", path.display())))?;
    let mut out = Vec::new();
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        let mut w = line.split_whitespace();
        let (Some(step), Some(ke)) = (w.next(), w.next()) else {
            continue;
        };
        let bad = || Error::internal(format!("{}: bad row {line}", path.display()));
        out.push((
            step.parse().map_err(|_| bad())?,
            ke.parse().map_err(|_| bad())?,
        ));
    }
    Ok(out)
}

fn make_fifo(path: &Path) -> Result<()> {
    let _ = std::fs::remove_file(path);
    let c = std::ffi::CString::new(path.as_os_str().as_encoded_bytes())
        .map_err(|_| Error::internal("FIFO path with a NUL byte"))?;
    // SAFETY: mkfifo reads a NUL-terminated path.
    if unsafe { libc::mkfifo(c.as_ptr(), 0o600) } != 0 {
        return Err(Error::internal(format!(
            "mkfifo {}: {}",
            path.display(),
            std::io::Error::last_os_error()
        )));
    }
    Ok(())
}

/// Write `answer` into the control FIFO once LAMMPS opens it for reading
/// (its `include`). The open does not block, so that a LAMMPS that ended
/// instead (`exited`) does not leave the reader waiting: it is retried
/// every 100 µs until LAMMPS reads or has exited.
fn answer(control: &Path, text: &str, exited: &AtomicBool) -> std::result::Result<(), String> {
    use std::io::Write as _;
    use std::os::unix::fs::OpenOptionsExt;
    loop {
        match std::fs::OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(control)
        {
            Ok(mut file) => {
                return file
                    .write_all(text.as_bytes())
                    .map_err(|e| format!("{}: {e}", control.display()));
            }
            Err(e) if e.raw_os_error() == Some(libc::ENXIO) => {
                if exited.load(Ordering::Relaxed) {
                    return Err(format!("LAMMPS ended before reading {}", control.display()));
                }
                std::thread::sleep(std::time::Duration::from_micros(100));
            }
            Err(e) => return Err(format!("{}: {e}", control.display())),
        }
    }
}

/// Release a reader blocked in opening `fifo` (LAMMPS never opened it):
/// a non-blocking open for writing succeeds only if a reader waits.
fn release_reader(fifo: &Path) {
    use std::os::unix::fs::OpenOptionsExt;
    let _ = std::fs::OpenOptions::new()
        .write(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(fifo);
}

/// Run the DEM of a validated scenario (any scene kind that DEM can do,
/// [`super::check_supported`]), in `<output.dir>/lammps/`. Without
/// LAMMPS: bad input, before anything is written. `stop` ends LAMMPS
/// (SIGTERM) and the run then reports `interrupted`.
pub fn simulate_dem(scenario: &Scenario, stop: Option<&AtomicBool>) -> Result<DemOutcome> {
    super::check_command(&scenario.dem)?;
    let plan = export::plan(scenario)?;
    let dir: PathBuf = scenario.output_dir.join("lammps");
    let wall = std::time::Instant::now();
    export::write(scenario, &dir)?;
    let fifo = dir.join(FIFO_NAME);
    make_fifo(&fifo)?;
    let control = dir.join(export::CONTROL_NAME);
    let target = plan.target_collisions_per_particle;
    if target.is_some() {
        make_fifo(&control)?;
    }
    let model = scenario.material.clone().expect("checked by plan");
    let sigma = scenario.diameter();
    let r_eff = model.pair.r_eff;
    let energy = move |d: f64| export::elastic_energy(&model.law, r_eff, sigma - d);
    let n = scenario.particles;
    let pid = AtomicU32::new(0);
    let done = AtomicBool::new(false);
    // The reader failed: LAMMPS is ended (it may wait for an answer).
    let failed = AtomicBool::new(false);
    let (lammps, counted) = std::thread::scope(|scope| {
        let reader = scope.spawn(|| {
            let cpu = crate::run::thread_cpu_seconds();
            let mut reached = false;
            // After each chunk (a sample past step 0) LAMMPS waits for
            // the answer: whether the counted C has reached the target.
            let mut sampled = |c: &Counted| -> std::result::Result<(), String> {
                let Some(target) = target else {
                    return Ok(());
                };
                if c.step == 0 || reached {
                    return Ok(());
                }
                reached = collisions_per_particle(c.onsets, n) >= target;
                answer(
                    &control,
                    &format!("variable done equal {}\n", u8::from(reached)),
                    &done,
                )
            };
            let counted = std::fs::File::open(&fifo)
                .map_err(|e| e.to_string())
                .and_then(|file| {
                    count_contacts(
                        std::io::BufReader::with_capacity(1 << 20, file),
                        plan.sample_every,
                        &energy,
                        &mut sampled,
                    )
                });
            if counted.is_err() {
                failed.store(true, Ordering::Relaxed);
            }
            counted.map(|c| (c, crate::run::thread_cpu_seconds() - cpu))
        });
        let watcher = scope.spawn(|| {
            while !done.load(Ordering::Relaxed) {
                if failed.load(Ordering::Relaxed) {
                    let p = pid.load(Ordering::Relaxed);
                    if p != 0 {
                        // SAFETY: signalling our own child process.
                        unsafe { libc::kill(p as libc::pid_t, libc::SIGTERM) };
                    }
                    return false;
                }
                if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                    let p = pid.load(Ordering::Relaxed);
                    if p != 0 {
                        // SAFETY: signalling our own child process.
                        unsafe { libc::kill(p as libc::pid_t, libc::SIGTERM) };
                    }
                    return true;
                }
                std::thread::sleep(std::time::Duration::from_millis(50));
            }
            false
        });
        let mut extra = vec!["-var".to_string(), "contacts".into(), FIFO_NAME.into()];
        if target.is_some() {
            extra.extend(["-var".to_string(), "handshake".into(), "1".into()]);
        }
        let lammps =
            super::lammps::run(&scenario.dem, &dir, export::INPUT_NAME, &extra, &mut |p| {
                pid.store(p, Ordering::Relaxed)
            });
        done.store(true, Ordering::Relaxed);
        release_reader(&fifo);
        let counted = reader.join().expect("the contact reader does not panic");
        let interrupted = watcher.join().expect("the watcher does not panic");
        (lammps.map(|c| (c, interrupted)), counted)
    });
    let _ = std::fs::remove_file(&fifo);
    let _ = std::fs::remove_file(&control);
    let (cost, interrupted) = match lammps {
        Err(_) if stop.is_some_and(|s| s.load(Ordering::Relaxed)) => {
            return Ok(interrupted_outcome(plan));
        }
        // Ended by the watcher because the reader failed: its error.
        Err(e) => {
            if let Err(reading) = &counted
                && failed.load(Ordering::Relaxed)
            {
                return Err(Error::internal(format!(
                    "{}: reading LAMMPS's contacts: {reading}",
                    fifo.display()
                )));
            }
            return Err(e);
        }
        Ok(x) => x,
    };
    if interrupted {
        return Ok(interrupted_outcome(plan));
    }
    let (counted, reader_cpu) = counted.map_err(|e| {
        Error::internal(format!(
            "{}: reading LAMMPS's contacts: {e}",
            fifo.display()
        ))
    })?;
    let ke = read_kinetic_energy(&dir.join(export::KE_NAME))?;
    let mut series = TimeSeries::default();
    let mut counts = counted.iter().peekable();
    for (step, kinetic) in ke {
        while counts.peek().is_some_and(|c| c.step < step) {
            counts.next();
        }
        let Some(c) = counts.peek().filter(|c| c.step == step) else {
            return Err(Error::internal(format!(
                "{}: no contacts at sample step {step}",
                dir.display()
            )));
        };
        let c_now = collisions_per_particle(c.onsets, n);
        series.rows.push(Row {
            time: step as f64 * plan.timestep,
            temperature: 2.0 * (kinetic + c.elastic_energy) / (3.0 * n as f64),
            kinetic_energy: kinetic,
            collisions: c.onsets,
            collisions_per_particle: c_now,
            momentum_error: f64::NAN,
            a2: f64::NAN,
            min_separation: f64::NAN,
        });
        if plan
            .target_collisions_per_particle
            .is_some_and(|target| c_now >= target)
        {
            break;
        }
    }
    let (Some(first), Some(last)) = (series.rows.first().copied(), series.rows.last().copied())
    else {
        return Err(Error::internal(format!(
            "{}: LAMMPS wrote no samples",
            dir.display()
        )));
    };
    let cpu_seconds = cost.cpu_seconds + reader_cpu;
    // Per CPU second over the whole run (the samples kept are a part of it).
    let total_onsets = counted.last().map_or(0, |c| c.onsets);
    let summary = Summary {
        collisions: last.collisions,
        collisions_per_particle: last.collisions_per_particle,
        simulated_time: last.time,
        wall_seconds: wall.elapsed().as_secs_f64(),
        collisions_per_second: per_second(total_onsets, cpu_seconds),
        temperature_initial: first.temperature,
        temperature_final: last.temperature,
        kinetic_energy_initial: first.kinetic_energy,
        kinetic_energy_final: last.kinetic_energy,
        energy_dissipated: 1.5 * n as f64 * (first.temperature - last.temperature),
        material: Some(crate::rule::resolved::material_echo(
            scenario.material.as_ref().expect("checked"),
        )),
        ..Summary::of_scene(
            n,
            scenario.box_edge,
            scenario.packing_fraction,
            scenario.seed,
        )
    };
    Ok(DemOutcome {
        summary,
        series,
        plan,
        cpu_seconds,
        lammps_wall_seconds: cost.wall_seconds,
        lammps_version: super::lammps::version(&dir),
        interrupted: false,
        steps_run: counted.last().map_or(0, |c| c.step),
    })
}

fn interrupted_outcome(plan: DemPlan) -> DemOutcome {
    DemOutcome {
        summary: empty_summary(),
        series: TimeSeries::default(),
        plan,
        cpu_seconds: 0.0,
        lammps_wall_seconds: 0.0,
        lammps_version: None,
        interrupted: true,
        steps_run: 0,
    }
}

fn empty_summary() -> Summary {
    Summary {
        stop_reason: "interrupted".into(),
        ..Summary::of_scene(0, 0.0, 0.0, 0)
    }
}

impl DemOutcome {
    /// `summary.json` text: [`Summary`] without [`ABSENT_KEYS`], plus
    /// `method` = "dem", `cpu_seconds` (LAMMPS, all ranks, and the
    /// contact counting), `lammps_wall_seconds`, `lammps_version`,
    /// `timestep` (s), `steps_per_contact`, `contact_time` (s), `steps`
    /// (run) and `steps_limit` (the planned upper bound).
    /// `collisions_per_second` is contact onsets per CPU second.
    pub fn summary_json(&self, scenario: &Scenario) -> String {
        let mut value = serde_json::to_value(&self.summary).expect("a summary serialises");
        let object = value.as_object_mut().expect("a summary is an object");
        for key in ABSENT_KEYS {
            object.remove(*key);
        }
        object.remove("momentum_error");
        object.remove("rule");
        object.insert("method".into(), "dem".into());
        object.insert("cpu_seconds".into(), self.cpu_seconds.into());
        object.insert(
            "lammps_wall_seconds".into(),
            self.lammps_wall_seconds.into(),
        );
        object.insert(
            "lammps_version".into(),
            self.lammps_version
                .clone()
                .map_or(serde_json::Value::Null, Into::into),
        );
        object.insert("timestep".into(), self.plan.timestep.into());
        object.insert(
            "steps_per_contact".into(),
            scenario.dem.steps_per_contact.into(),
        );
        object.insert("contact_time".into(), self.plan.contact_time.into());
        object.insert("steps".into(), self.steps_run.into());
        object.insert("steps_limit".into(), self.plan.steps.into());
        serde_json::to_string_pretty(&value).expect("JSON value serialises") + "\n"
    }
}

/// Write `timeseries.csv` and `summary.json`, each atomically.
pub fn write_dem_outputs(scenario: &Scenario, outcome: &DemOutcome) -> Result<()> {
    let dir = &scenario.output_dir;
    crate::observe::write_atomically(
        &dir.join("timeseries.csv"),
        outcome.series.to_csv().as_bytes(),
    )?;
    crate::observe::write_atomically(
        &dir.join("summary.json"),
        outcome.summary_json(scenario).as_bytes(),
    )
}
