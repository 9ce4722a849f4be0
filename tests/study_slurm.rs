//! `edgas study --slurm`, `--only K`, `--merge` and `--slurm-status`
//! (docs/slurm.md). The reference is a local `edgas study` of the same
//! file, whose outputs the merge of the array tasks' run folders must
//! equal bit for bit apart from wall-clock keys. The first tests run the
//! tasks by hand (`--dry-run`, then `--only K`); the last ones submit to a
//! running Slurm (tools/slurm/up.sh) and are skipped without one, unless
//! EDGAS_REQUIRE_SLURM=1.

mod support;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;
use support::{edgas, ok, without_clock};

/// A scratch folder under the test target dir, emptied (the study makes
/// it).
fn scratch(name: &str) -> PathBuf {
    support::fresh("study_slurm", name)
}

/// The small study: the dashpot with both rules and methods, 2 replicas,
/// N = 3000 (8 runs), into `dir`, with `sets`.
fn small(dir: &Path, sets: &[&str]) -> Vec<String> {
    let mut args = vec![
        "scenarios/study-dashpot.toml".to_string(),
        "--set".into(),
        "scene.particles=3000".into(),
        "--set".into(),
        "study.replicas=2".into(),
        "--set".into(),
        format!("output.dir=\"{}\"", dir.display()),
    ];
    for s in sets {
        args.push("--set".into());
        args.push(s.to_string());
    }
    args
}

fn study(args: &[String], extra: &[&str]) -> Output {
    let mut all = vec!["study"];
    all.extend(args.iter().map(String::as_str));
    all.extend(extra);
    edgas(&all)
}

/// study.csv with its wall-clock columns removed.
fn csv_without_clock(text: &str) -> Vec<Vec<String>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !["wall_seconds", "cpu_seconds", "collisions_per_second"].contains(&header[i]))
        .collect();
    std::iter::once(header.iter().map(|s| s.to_string()).collect::<Vec<_>>())
        .map(|h| keep.iter().map(|&i| h[i].clone()).collect())
        .chain(lines.map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            keep.iter().map(|&i| f[i].to_string()).collect()
        }))
        .collect()
}

/// The hash in each run's run.json, by run folder.
fn hashes(dir: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for c in std::fs::read_dir(dir.join("runs")).unwrap() {
        let c = c.unwrap().path();
        for r in std::fs::read_dir(&c).unwrap() {
            let r = r.unwrap().path();
            let Ok(text) = std::fs::read_to_string(r.join("run.json")) else {
                continue;
            };
            let v: Value = serde_json::from_str(&text).unwrap();
            let name = r.strip_prefix(dir).unwrap().display().to_string();
            out.insert(name, v["hash"].as_str().unwrap().to_string());
        }
    }
    out
}

#[test]
fn merged_array_tasks_equal_a_local_study() {
    let (local, array) = (scratch("slurm-local"), scratch("slurm-array"));
    ok(&study(&small(&local, &[]), &["--quiet"]));
    // The frozen copy carries every --set: the tasks and the merge run it alone.
    let args = small(&array, &["slurm.runs_per_task=3"]);
    ok(&study(&args, &["--slurm", "--dry-run", "--quiet"]));
    let frozen = array.join("slurm/study.toml");
    let manifest: Value =
        serde_json::from_str(&std::fs::read_to_string(array.join("slurm/manifest.json")).unwrap())
            .unwrap();
    let tasks = manifest["tasks"].as_array().unwrap();
    assert_eq!(tasks.len(), 3); // 8 runs, 3 per task
    let f = frozen.display().to_string();
    for k in 0..3 {
        ok(&edgas(&["study", &f, "--only", &k.to_string(), "--quiet"]));
    }
    // Each task wrote its runs only, with the local study's hashes.
    assert_eq!(hashes(&array), hashes(&local));
    let mut listed = BTreeMap::new();
    for t in tasks {
        for r in t["runs"].as_array().unwrap() {
            let folder = Path::new(r["folder"].as_str().unwrap());
            let name = folder.strip_prefix(&array).unwrap().display().to_string();
            listed.insert(name, r["hash"].as_str().unwrap().to_string());
        }
    }
    assert_eq!(listed, hashes(&local));
    ok(&edgas(&["study", &f, "--merge", "--quiet"]));
    let read = |dir: &Path, name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
    assert_eq!(
        without_clock(&read(&local, "study.json"), &local),
        without_clock(&read(&array, "study.json"), &array)
    );
    assert_eq!(
        csv_without_clock(&read(&local, "study.csv")),
        csv_without_clock(&read(&array, "study.csv"))
    );
    for name in ["curves.csv", "study.svg", "curves.svg"] {
        assert_eq!(read(&local, name), read(&array, name), "{name}");
    }
}

#[test]
fn a_merge_with_missing_runs_lists_their_tasks_and_writes_a_partial_report() {
    let dir = scratch("slurm-partial");
    ok(&study(
        &small(&dir, &["slurm.runs_per_task=3"]),
        &["--slurm", "--dry-run", "--quiet"],
    ));
    let f = dir.join("slurm/study.toml").display().to_string();
    ok(&edgas(&["study", &f, "--only", "1", "--quiet"]));
    let out = edgas(&["study", &f, "--merge", "--quiet"]);
    assert_eq!(out.status.code(), Some(1));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains("5 of 8 runs missing or failed, in array tasks 0,2:"),
        "{message}"
    );
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("study.json")).unwrap()).unwrap();
    assert_eq!(report["complete"], false);
    assert_eq!(report["missing"].as_array().unwrap().len(), 5);
    assert_eq!(report["runs"].as_array().unwrap().len(), 3);
    // A dry run now names only the unfinished tasks; running them completes it.
    let again = ok(&study(
        &small(&dir, &["slurm.runs_per_task=3"]),
        &["--slurm", "--dry-run"],
    ));
    assert!(again.contains("the tasks to submit: 0,2\n"), "{again}");
    for k in ["0", "2"] {
        ok(&edgas(&["study", &f, "--only", k, "--quiet"]));
    }
    ok(&edgas(&["study", &f, "--merge", "--quiet"]));
}

#[test]
fn the_scripts_carry_the_slurm_section() {
    let dir = scratch("slurm-scripts");
    let out = ok(&study(
        &small(
            &dir,
            &[
                "slurm.partition=\"short\"",
                "slurm.account=\"phys\"",
                "slurm.qos=\"low\"",
                "slurm.time=\"1-02:03:04\"",
                "slurm.memory=\"3G\"",
                "slurm.max_parallel=2",
                "slurm.extra=[\"module load gcc\", \"export X=1\"]",
            ],
        ),
        &["--slurm", "--dry-run"],
    ));
    assert!(
        out.contains("time per task: 1-02:03:04 (slurm.time)"),
        "{out}"
    );
    assert!(
        out.contains("memory per task: 3072 MB (slurm.memory)"),
        "{out}"
    );
    let array = std::fs::read_to_string(dir.join("slurm/array.sbatch")).unwrap();
    let merge = std::fs::read_to_string(dir.join("slurm/merge.sbatch")).unwrap();
    for line in [
        "#SBATCH --array=0-7%2",
        "#SBATCH --cpus-per-task=1",
        "#SBATCH --time=1-02:03:04",
        "#SBATCH --mem=3072M",
        "--only \"$SLURM_ARRAY_TASK_ID\"",
    ] {
        assert!(array.contains(line), "{line}\n{array}");
    }
    for script in [&array, &merge] {
        for line in [
            "#SBATCH --partition=short\n",
            "#SBATCH --account=phys\n",
            "#SBATCH --qos=low\n",
            "\nmodule load gcc\nexport X=1\n",
        ] {
            assert!(script.contains(line), "{line}\n{script}");
        }
    }
    assert!(merge.contains("--merge"));
    assert!(dir.join("slurm/logs").is_dir());
    // The default time is printed with how it was found.
    let out = ok(&study(
        &small(&scratch("slurm-default-time"), &[]),
        &["--slurm", "--dry-run"],
    ));
    assert!(
        out.contains("time per task: 0-00:10:00 (estimated"),
        "{out}"
    );
}

#[test]
fn a_bad_slurm_override_is_refused_before_anything_is_written() {
    let dir = scratch("slurm-bad-set");
    let out = study(
        &small(&dir, &["slurm.time=\"1:99\""]),
        &["--slurm", "--dry-run"],
    );
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.starts_with(
            "edgas: --set slurm.time=\"1:99\": slurm.time: \"1:99\" is not a time limit"
        ),
        "{message}"
    );
    assert!(!dir.exists());
    let out = study(&small(&dir, &[]), &["--only", "8"]);
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains(
            "--only 8: scenarios/study-dashpot.toml has 8 array tasks (0 … 7) of 1 runs per task"
        ),
        "{message}"
    );
    assert!(!dir.join("study.json").exists() && !dir.join("slurm").exists());
}

#[test]
fn edgas_run_refuses_a_slurm_section() {
    let dir = scratch("slurm-run");
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("scene.toml");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_study/zero_replicas.toml"),
    )
    .unwrap();
    let text = text.split("[study]").next().unwrap().to_string() + "[slurm]\ntime = 10\n";
    std::fs::write(&file, text).unwrap();
    let out = edgas(&["run", &file.display().to_string()]);
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains(
            ":24:2: slurm: this section is read by `edgas study FILE --slurm`, not by `edgas run`"
        ),
        "{message}"
    );
}

// ---- Against a running Slurm (tools/slurm/up.sh; .ci/run starts one) ----

/// Whether a Slurm cluster answers (`sinfo` with the caller's SLURM_CONF).
/// Without one these tests are skipped, unless EDGAS_REQUIRE_SLURM=1 (set
/// by .ci/run), under which they fail.
fn slurm_is_up() -> bool {
    let up = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .is_ok_and(|o| o.status.success() && !o.stdout.is_empty());
    if !up && std::env::var("EDGAS_REQUIRE_SLURM").as_deref() == Ok("1") {
        panic!(
            "EDGAS_REQUIRE_SLURM=1 but no Slurm answers `sinfo` (start one with tools/slurm/up.sh and export SLURM_CONF)"
        );
    }
    if !up {
        eprintln!("skipped: no Slurm cluster answers `sinfo` (tools/slurm/up.sh starts one)");
    }
    up
}

/// The cluster study: the dashpot's two rules × two temperatures × 3
/// replicas, DSMC, N = 2000 (12 runs, a second each), into `dir`.
fn cluster_study(dir: &Path, sets: &[&str]) -> Vec<String> {
    let mut args = vec!["scenarios/study-dashpot.toml".to_string()];
    for set in [
        "study.methods=[\"dsmc\"]",
        "study.replicas=3",
        "study.grid={\"initial.temperature\" = [60.0, 30.0]}",
        "scene.particles=2000",
        &format!("output.dir=\"{}\"", dir.display()),
    ]
    .iter()
    .chain(sets)
    {
        args.push("--set".into());
        args.push(set.to_string());
    }
    args
}

/// `scontrol -o show job ID`: JobState by array task (None: not an array).
fn states(id: &str) -> BTreeMap<Option<usize>, String> {
    let out = Command::new("scontrol")
        .args(["-o", "show", "job", id])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .filter_map(|line| {
            let field = |key: &str| {
                line.split_whitespace()
                    .find_map(|w| w.strip_prefix(key))
                    .map(str::to_string)
            };
            let state = field("JobState=")?;
            let task = field("ArrayTaskId=").and_then(|t| t.parse().ok());
            Some((task, state))
        })
        .collect()
}

/// Poll `squeue` until the jobs have left it (at most `seconds`).
fn wait_for(ids: &[&str], seconds: u64) {
    let list = ids.join(",");
    let start = std::time::Instant::now();
    loop {
        let out = Command::new("squeue")
            .args(["-h", "-o", "%i %T", "-j", &list])
            .output()
            .unwrap();
        if out.status.success() && out.stdout.is_empty() {
            return;
        }
        assert!(
            start.elapsed().as_secs() < seconds,
            "jobs {list} still queued after {seconds} s: {}",
            String::from_utf8_lossy(&out.stdout)
        );
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
}

/// `--slurm --quiet` prints `ARRAY MERGE`.
fn submit(args: &[String]) -> (String, String) {
    let out = ok(&study(args, &["--slurm", "--quiet"]));
    let ids: Vec<&str> = out.split_whitespace().collect();
    assert_eq!(ids.len(), 2, "{out}");
    (ids[0].to_string(), ids[1].to_string())
}

/// Every output of the merged study equals the local one's, wall clock
/// and folder names apart.
fn assert_same_report(local: &Path, merged: &Path) {
    let read = |dir: &Path, name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
    assert_eq!(
        without_clock(&read(local, "study.json"), local),
        without_clock(&read(merged, "study.json"), merged)
    );
    assert_eq!(
        csv_without_clock(&read(local, "study.csv")),
        csv_without_clock(&read(merged, "study.csv"))
    );
    for name in ["curves.csv", "study.svg", "curves.svg"] {
        assert_eq!(read(local, name), read(merged, name), "{name}");
    }
}

#[test]
fn a_study_through_slurm_merges_into_the_local_study() {
    if !slurm_is_up() {
        return;
    }
    let (local, cluster) = (scratch("cluster-local"), scratch("cluster-array"));
    ok(&study(&cluster_study(&local, &[]), &["--quiet"]));
    let args = cluster_study(&cluster, &["slurm.runs_per_task=2"]);
    let (array, merge) = submit(&args);
    wait_for(&[&array, &merge], 300);
    let tasks = states(&array);
    assert_eq!(tasks.len(), 6, "{tasks:?}"); // 12 runs, 2 per task
    for (task, state) in &tasks {
        assert_eq!(state, "COMPLETED", "array task {task:?}");
    }
    assert_eq!(
        states(&merge).get(&None).map(String::as_str),
        Some("COMPLETED")
    );
    assert_same_report(&local, &cluster);
    let logs = std::fs::read_dir(cluster.join("slurm/logs"))
        .unwrap()
        .count();
    assert_eq!(logs, 7); // six tasks and the merge
    let status = ok(&study(&args, &["--slurm-status"]));
    assert!(
        status.contains("\ndone: 12\nrunning: 0\npending: 0\nfailed: 0\n"),
        "{status}"
    );
    // Nothing left to do: a second --slurm submits nothing.
    let again = ok(&study(&args, &["--slurm"]));
    assert!(
        again.contains("every run is finished: nothing submitted"),
        "{again}"
    );
}

#[test]
fn a_failed_task_is_reported_and_resubmitted_alone() {
    if !slurm_is_up() {
        return;
    }
    let (local, cluster) = (scratch("cluster-fail-local"), scratch("cluster-fail"));
    ok(&study(&cluster_study(&local, &[]), &["--quiet"]));
    // Task 1 waits for a verdict file (at most 2 min) and fails on "fail".
    let verdict = cluster.join("verdict");
    let extra = format!(
        "slurm.extra=['if [ \"$SLURM_ARRAY_TASK_ID\" = 1 ]; then for i in $(seq 1200); do [ -s {v} ] && break; sleep 0.1; done; [ \"$(cat {v})\" = ok ] || exit 3; fi']",
        v = verdict.display()
    );
    let args = cluster_study(&cluster, &["slurm.runs_per_task=3", &extra]);
    let (array, merge) = submit(&args);
    // While task 1 waits, a second --slurm is refused and submits nothing.
    let start = std::time::Instant::now();
    while states(&array).get(&Some(1)).map(String::as_str) != Some("RUNNING") {
        assert!(
            start.elapsed().as_secs() < 120,
            "task 1 never ran: {:?}",
            states(&array)
        );
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
    let out = study(&args, &["--slurm"]);
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    // Task 1 runs; others may still be pending or running too.
    let listed = message
        .split_once(&format!("array job {array} (tasks "))
        .and_then(|(_, rest)| rest.split_once(')'))
        .map(|(tasks, _)| tasks.to_string())
        .unwrap_or_else(|| panic!("no array job {array} in: {message}"));
    let includes_1 = listed.split(',').any(|part| {
        let (a, b) = part.split_once('-').unwrap_or((part, part));
        (a.parse::<usize>().unwrap()..=b.parse::<usize>().unwrap()).contains(&1)
    });
    assert!(
        includes_1,
        "task 1 not among the listed {listed}: {message}"
    );
    assert!(message.contains(&format!("merge job {merge}")), "{message}");
    let jobs = std::fs::read_to_string(cluster.join("slurm/jobs.json")).unwrap();
    assert_eq!(
        serde_json::from_str::<Value>(&jobs)
            .unwrap()
            .as_array()
            .unwrap()
            .len(),
        1
    );

    std::fs::write(&verdict, "fail").unwrap();
    wait_for(&[&array, &merge], 300);
    let tasks = states(&array);
    assert_eq!(tasks.len(), 4, "{tasks:?}"); // 12 runs, 3 per task
    for (task, state) in &tasks {
        let want = if *task == Some(1) {
            "FAILED"
        } else {
            "COMPLETED"
        };
        assert_eq!(state, want, "array task {task:?}");
    }
    // kill_invalid_depend: the merge is cancelled, not left pending.
    assert_eq!(
        states(&merge).get(&None).map(String::as_str),
        Some("CANCELLED")
    );
    let log = cluster.join(format!("slurm/logs/task-1-{array}.out"));
    assert!(log.is_file(), "no log {}", log.display());
    let status = ok(&study(&args, &["--slurm-status"]));
    assert!(status.contains("\ndone: 9\n"), "{status}");
    assert!(
        status.contains("\nfailed: 3 (tasks 1): logs in "),
        "{status}"
    );
    let frozen = cluster.join("slurm/study.toml").display().to_string();
    let out = edgas(&["study", &frozen, "--merge", "--quiet"]);
    assert_eq!(out.status.code(), Some(1));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains("3 of 12 runs missing or failed, in array tasks 1:"),
        "{message}"
    );

    // Resubmission: task 1 alone, and the merge then equals the local study.
    std::fs::write(&verdict, "ok").unwrap();
    let (array2, merge2) = submit(&args);
    wait_for(&[&array2, &merge2], 300);
    let tasks = states(&array2);
    assert_eq!(
        tasks.keys().collect::<Vec<_>>(),
        vec![&Some(1)],
        "{tasks:?}"
    );
    assert_eq!(tasks[&Some(1)], "COMPLETED");
    assert_eq!(
        states(&merge2).get(&None).map(String::as_str),
        Some("COMPLETED")
    );
    assert_same_report(&local, &cluster);
}
