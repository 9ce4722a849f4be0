//! MCAP logs written by `edgas run` (docs/mcap.md): round trip of topics, counts,
//! schemas, positions and statistics; frames that do not change the run;
//! SIGTERM in the middle of a run; an unwritable log path.
//!
//! Reference values come from outside the log: the run's own CSV outputs
//! (`timeseries.csv`, `output.final_state`, written by other code paths from
//! the engine state), a run of the same scenario without a log, the frame
//! schedule's definition (k/(F−1) of the run) and closed forms.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use edgas::observe::mcap_inspect::LogSummary;
use edgas::observe::mcap_read::read_log;
use edgas::observe::read_state_csv;

use support::edgas;
use support::scenario::Scenario;

fn scratch(name: &str) -> PathBuf {
    support::scratch("mcap_run", name)
}

/// A scenario of `particles` spheres (R = 0.1 m, ρ = 1140 kg/m³, φ = 0.1,
/// T0 = 60 J, ε = 0.9) with the given [run] and extra [output] lines.
fn scenario(dir: &Path, particles: usize, run: &str, output: &str) -> PathBuf {
    Scenario::new(particles, 0.1)
        .seed(4)
        .run(run)
        .output(output)
        .write(dir)
}

fn run_ok(file: &Path, extra: &[&str]) {
    let mut args = vec!["run", file.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(extra);
    let output = edgas(&args);
    support::ok(&output);
}

/// timeseries.csv as rows of (time, temperature, kinetic_energy, collisions).
fn csv_rows(path: &Path) -> Vec<(f64, f64, f64, u64)> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            (
                f[0].parse().unwrap(),
                f[1].parse().unwrap(),
                f[2].parse().unwrap(),
                f[3].parse().unwrap(),
            )
        })
        .collect()
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap()).unwrap()
}

#[test]
fn a_collision_run_logs_frames_stats_and_collisions_that_match_its_outputs() {
    let dir = scratch("collision_run");
    let file = scenario(
        &dir,
        1000,
        "collisions_per_particle = 5.0\nsamples = 11",
        "mcap = \"run.mcap\"\nframes = 7\ncollisions_sampled = 5\nfinal_state = \"final.csv\"",
    );
    run_ok(&file, &[]);
    let out = dir.join("out");
    let log = read_log(&out.join("run.mcap")).unwrap();
    assert!(log.complete);
    // Counts: output.frames frames, one /stats record per statistics sample
    // (run.samples, t = 0 and the end included), collisions_sampled records.
    assert_eq!(log.frames.len(), 7);
    assert_eq!(log.stats.len(), 11);
    assert_eq!(log.collisions.len(), 5);

    // /stats equal to timeseries.csv (shortest round-trip digits: exact).
    let rows = csv_rows(&out.join("timeseries.csv"));
    assert_eq!(rows.len(), log.stats.len());
    for (row, record) in rows.iter().zip(&log.stats) {
        assert_eq!(
            (row.0, row.1, row.2, row.3),
            (
                record.time,
                record.temperature,
                record.kinetic_energy,
                record.collisions
            )
        );
        assert_eq!(record.tc_collisions, None, "no TC model: no counter");
    }

    // The last frame is the final state (written from the engine by
    // another path), bit for bit; every sphere has diameter 2R = 0.2 m.
    let (final_positions, _) =
        read_state_csv(&std::fs::read_to_string(out.join("final.csv")).unwrap()).unwrap();
    let last = log.frames.last().unwrap();
    assert_eq!(last.positions, final_positions);
    assert!(log.frames.iter().all(|f| f.positions.len() == 1000));
    assert!(last.diameters.iter().all(|&d| d == 0.2));

    // Frame schedule: frame k at collision count ⌈2500 k / 6⌉, samples at
    // ⌈2500 k / 10⌉ (C = 5, N = 1000: 2500 collisions). Frames 0, 3, 6 fall on
    // samples 0, 5, 10 (1250 = 2500·3/6 = 2500·5/10): same log time (ns).
    for (frame, sample) in [(0, 0), (3, 5), (6, 10)] {
        let ns = (log.stats[sample].time * 1e9).round() as u64;
        assert_eq!(log.frames[frame].log_time, ns, "frame {frame}");
    }
    assert!(log.frames.windows(2).all(|w| w[0].log_time < w[1].log_time));

    // Sampled collisions: time order, and each record obeys the closed form
    // of the energy lost, ΔE = m (1 − ε²) v_n² / 4 with v_n² = v² (1 − e²),
    // m = 1140 · 4/3 π 0.1³ kg (to rounding of the products).
    let mass = 1140.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.001;
    assert!(log.collisions.windows(2).all(|w| w[0].time <= w[1].time));
    for c in &log.collisions {
        assert_eq!(c.rule, "constant");
        assert_eq!(c.eps_n_hs, 0.9);
        assert!((0.0..=1.0).contains(&c.eccentricity));
        let vn2 = c.impact_speed.powi(2) * (1.0 - c.eccentricity.powi(2));
        let expected = 0.25 * mass * (1.0 - 0.81) * vn2;
        assert!(
            (c.energy_lost - expected).abs() <= 1e-9 * expected.max(1e-300),
            "{} vs {expected}",
            c.energy_lost
        );
    }

    // Schemas, topics and metadata from the file's summary.
    let s = LogSummary::read(&out.join("run.mcap")).unwrap();
    assert_eq!(
        s.topic("/spheres").unwrap().schema_name,
        "foxglove.SceneUpdate"
    );
    assert_eq!(s.topic("/box").unwrap().schema_name, "foxglove.SceneUpdate");
    assert_eq!(s.topic("/box").unwrap().message_count, 1);
    assert_eq!(s.topic("/stats").unwrap().schema_name, "edgas.Stats");
    assert_eq!(
        s.topic("/collisions").unwrap().schema_name,
        "edgas.Collision"
    );
    let meta = s.metadata("edgas").unwrap();
    assert_eq!(meta["seed"], "4");
    assert_eq!(meta["program_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(meta["rule"], "constant eps=0.9 tc=0.0");
    assert_eq!(s.metadata("edgas.end").unwrap()["interrupted"], "false");
    assert_eq!(s.attachments.len(), 1);
    assert_eq!(s.attachments[0].name, "scenario.toml");
    assert_eq!(summary(&dir)["interrupted"], false);
}

#[test]
fn frames_do_not_change_the_run() {
    // The same scenario with and without a log: identical CSV, bit for bit
    // (frames read positions without touching the particle state).
    let with = scratch("frames_with");
    let without = scratch("frames_without");
    let run = "collisions_per_particle = 4.0\nsamples = 9";
    run_ok(
        &scenario(&with, 800, run, "mcap = \"run.mcap\"\nframes = 13"),
        &[],
    );
    run_ok(&scenario(&without, 800, run, ""), &[]);
    let a = std::fs::read_to_string(with.join("out/timeseries.csv")).unwrap();
    let b = std::fs::read_to_string(without.join("out/timeseries.csv")).unwrap();
    assert_eq!(a, b);
    assert!(!without.join("out/run.mcap").exists());
}

#[test]
fn a_timed_run_puts_frames_at_their_own_times() {
    // run.time = 0.08 s, 5 frames at k · 0.02 s, 9 samples at k · 0.01 s:
    // frame k shares its time with sample 2k. /collisions is left out when
    // nothing is sampled; --set works for output.mcap.
    let dir = scratch("timed_run");
    let file = scenario(
        &dir,
        500,
        "time = 0.08\nsamples = 9",
        "frames = 5\nfinal_state = \"final.csv\"",
    );
    run_ok(&file, &["--set", "output.mcap=\"logs/timed.mcap\""]);
    let path = dir.join("out/logs/timed.mcap");
    let log = read_log(&path).unwrap();
    assert_eq!(log.frames.len(), 5);
    assert_eq!(log.stats.len(), 9);
    for (k, frame) in log.frames.iter().enumerate() {
        let t = 0.08 * k as f64 / 4.0;
        assert_eq!(frame.log_time, (t * 1e9).round() as u64);
        assert_eq!(log.stats[2 * k].time, t);
        // inside the box [0, L)^3
        let edge = summary(&dir)["box_edge"].as_f64().unwrap();
        assert!(
            frame
                .positions
                .iter()
                .all(|p| { p.to_array().iter().all(|&x| (0.0..edge).contains(&x)) })
        );
    }
    let (final_positions, _) =
        read_state_csv(&std::fs::read_to_string(dir.join("out/final.csv")).unwrap()).unwrap();
    assert_eq!(log.frames[4].positions, final_positions);
    let s = LogSummary::read(&path).unwrap();
    assert!(s.topic("/collisions").is_none_or(|t| t.message_count == 0));
    // The scenario as run (after --set) is the attachment: it names the
    // log given only on the command line.
    let bytes = std::fs::read(&path).unwrap();
    let index = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let attachment = mcap::read::attachment(&bytes, &index.attachment_indexes[0]).unwrap();
    let text = String::from_utf8(attachment.data.into_owned()).unwrap();
    assert!(text.contains("logs/timed.mcap"), "{text}");
    assert_eq!(s.attachments[0].name, "scenario.toml");
}

#[test]
fn sigterm_stops_the_run_and_leaves_a_valid_log() {
    // A run far too long to finish (10^4 collisions per particle of 4000
    // spheres), with frames every 10^-2 of C = 1: wait until the log has
    // frames, then SIGTERM.
    let dir = scratch("sigterm");
    let file = scenario(
        &dir,
        4000,
        "collisions_per_particle = 10000.0\nsamples = 100000",
        "mcap = \"run.mcap\"\nframes = 1000000",
    );
    let child = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args(["run", file.to_str().unwrap(), "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let log_path = dir.join("out/run.mcap");
    let start = Instant::now();
    loop {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no frames after 60 s"
        );
        if log_path.exists() && read_log(&log_path).is_ok_and(|contents| contents.frames.len() >= 3)
        {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let status = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let output = child.wait_with_output().unwrap();
    // 128 + SIGTERM (15), the documented exit status of an interrupted run.
    assert_eq!(
        output.status.code(),
        Some(143),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let summary = summary(&dir);
    assert_eq!(summary["interrupted"], true);
    assert_eq!(summary["stop_reason"], "interrupted");
    let inspect = edgas(&["inspect", log_path.to_str().unwrap()]);
    assert!(inspect.status.success());
    let s = LogSummary::read(&log_path).unwrap();
    assert_eq!(s.metadata("edgas.end").unwrap()["interrupted"], "true");
    let log = read_log(&log_path).unwrap();
    assert!(log.complete);
    // /stats has every sample of the CSV written so far, the last one at
    // the moment of the stop.
    let rows = csv_rows(&dir.join("out/timeseries.csv"));
    assert_eq!(rows.len(), log.stats.len());
    assert_eq!(rows.last().unwrap().0, log.stats.last().unwrap().time);
    assert_eq!(
        rows.last().unwrap().0,
        summary["simulated_time"].as_f64().unwrap()
    );
}

#[test]
fn an_unwritable_log_path_fails_before_the_run() {
    // output.mcap = "." names the output folder itself: a directory cannot
    // be the log. Exit status 2, one message naming the path, no output.
    let dir = scratch("unwritable");
    let file = scenario(&dir, 100, "collisions_per_particle = 1.0", "mcap = \".\"");
    let output = edgas(&["run", file.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2));
    let message = String::from_utf8_lossy(&output.stderr);
    assert_eq!(message.lines().count(), 1, "{message}");
    let out = dir.join("out");
    let written: Vec<_> = std::fs::read_dir(&out)
        .map(|d| d.map(|e| e.unwrap().file_name()).collect())
        .unwrap_or_default();
    assert!(written.is_empty(), "{written:?}");

    // A log folder blocked by a file: also exit 2 before any work.
    let dir = scratch("blocked");
    let file = scenario(
        &dir,
        100,
        "collisions_per_particle = 1.0",
        "mcap = \"blocker/run.mcap\"",
    );
    std::fs::create_dir_all(dir.join("out")).unwrap();
    std::fs::write(dir.join("out/blocker"), b"a file").unwrap();
    let output = edgas(&["run", file.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(2));
    assert!(!dir.join("out/summary.json").exists());
    assert!(!dir.join("out/timeseries.csv").exists());
}

#[test]
fn stats_carry_the_tc_counter_when_the_rule_has_a_tc_model() {
    // With rule.tc > 0 every /stats record has tc_collisions; the last one
    // equals the summary's count (the engine's report, another path), and
    // the counter never decreases.
    let dir = scratch("tc_counter");
    let file = scenario(
        &dir,
        500,
        "collisions_per_particle = 3.0\nsamples = 5",
        "mcap = \"run.mcap\"\nframes = 2",
    );
    run_ok(&file, &["--set", "rule.tc=1e-3"]);
    let log = read_log(&dir.join("out/run.mcap")).unwrap();
    let counts: Vec<u64> = log.stats.iter().map(|r| r.tc_collisions.unwrap()).collect();
    assert!(counts.windows(2).all(|w| w[0] <= w[1]));
    assert_eq!(
        *counts.last().unwrap(),
        summary(&dir)["tc_collisions"].as_u64().unwrap()
    );
}
