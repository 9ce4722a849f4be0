//! `edgas study --slurm --dry-run`, `--only K` and `--merge`
//! (docs/slurm.md), without Slurm: the reference is a local `edgas study`
//! of the same file, whose outputs the merge of the array tasks' run
//! folders must equal bit for bit apart from wall-clock keys.

mod support;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

use serde_json::Value;
use support::{edgas, without_clock};

/// A scratch folder under the test target dir, emptied (the study makes
/// it).
fn scratch(name: &str) -> PathBuf {
    support::fresh("study_slurm", name)
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).to_string()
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
