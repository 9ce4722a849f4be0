//! `edgas inspect`: the command line over a log written by the library.
//! Reference values: what the test wrote (counts follow from the writes).

mod mcap_support;

use std::process::Command;

use edgas::observe::mcap_log::LogOptions;
use mcap_support::*;

fn edgas(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn inspect_json_lists_topics_counts_time_and_metadata() {
    let dir = scratch("inspect_json");
    let path = dir.join("run.mcap");
    let gas = synthetic_gas(20, 4, EDGE, 21);
    write_log(&path, &LogOptions::new(), &gas).finish().unwrap();
    let output = edgas(&["inspect".as_ref(), path.as_os_str(), "--json".as_ref()]);
    assert!(output.status.success(), "{output:?}");
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    // 1 box + 4 frames + 4 stats + 4 collisions.
    assert_eq!(json["message_count"], 13);
    let topics = json["topics"].as_array().unwrap();
    let spheres = topics.iter().find(|t| t["topic"] == "/spheres").unwrap();
    assert_eq!(spheres["message_count"], 4);
    assert_eq!(spheres["schema_name"], "foxglove.SceneUpdate");
    assert_eq!(spheres["message_encoding"], "protobuf");
    let stats = topics.iter().find(|t| t["topic"] == "/stats").unwrap();
    assert_eq!(stats["schema_encoding"], "jsonschema");
    // Frames at 0 … 0.75 s, last collision at 0.85 s.
    assert_eq!(json["log_time_range"], serde_json::json!([0, 850_000_000]));
    assert_eq!(
        json["simulated_time_range_s"],
        serde_json::json!([0.0, 0.85])
    );
    let metadata = json["metadata"].as_array().unwrap();
    assert_eq!(metadata[0]["name"], "edgas");
    assert_eq!(metadata[0]["entries"]["scenario_hash"], "abc123");
    assert_eq!(json["attachments"][0]["name"], "scenario.toml");
}

#[test]
fn inspect_text_names_every_topic() {
    let dir = scratch("inspect_text");
    let path = dir.join("run.mcap");
    let gas = synthetic_gas(5, 2, EDGE, 22);
    write_log(&path, &LogOptions::new(), &gas).finish().unwrap();
    let output = edgas(&["inspect".as_ref(), path.as_os_str()]);
    assert!(output.status.success(), "{output:?}");
    let text = String::from_utf8(output.stdout).unwrap();
    for needle in [
        "/spheres",
        "/box",
        "/stats",
        "/collisions",
        "foxglove.SceneUpdate",
        "edgas.Stats",
        "scenario.toml",
        "interrupted = false",
    ] {
        assert!(text.contains(needle), "{needle} missing in\n{text}");
    }
}

fn assert_input_error(path: &std::path::Path, expected: &str) {
    let output = edgas(&["inspect".as_ref(), path.as_os_str()]);
    assert_eq!(output.status.code(), Some(2), "{output:?}");
    assert!(output.stdout.is_empty());
    let stderr = String::from_utf8(output.stderr).unwrap();
    assert!(stderr.starts_with("edgas: "), "{stderr}");
    assert!(stderr.contains(expected), "{stderr}");
    assert!(stderr.contains(&path.display().to_string()), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "one message: {stderr}");
}

#[test]
fn a_missing_file_exits_with_status_2() {
    let dir = scratch("inspect_missing");
    assert_input_error(&dir.join("absent.mcap"), "cannot open");
}

#[test]
fn a_directory_exits_with_status_2() {
    let dir = scratch("inspect_directory");
    assert_input_error(&dir, "is a directory");
}

#[test]
fn an_empty_file_exits_with_status_2() {
    let dir = scratch("inspect_empty");
    let path = dir.join("empty.mcap");
    std::fs::write(&path, b"").unwrap();
    assert_input_error(&path, "too short");
}

#[test]
fn a_file_that_is_not_mcap_exits_with_status_2() {
    let dir = scratch("inspect_garbage");
    let path = dir.join("garbage.mcap");
    std::fs::write(&path, b"this is not an mcap file at all, just text\n").unwrap();
    assert_input_error(&path, "not an MCAP file");
}

#[test]
fn a_truncated_file_exits_with_status_2() {
    let dir = scratch("inspect_truncated");
    let path = dir.join("run.mcap");
    let gas = synthetic_gas(50, 3, EDGE, 23);
    write_log(&path, &LogOptions::new(), &gas).finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() * 2 / 3]).unwrap();
    assert_input_error(&path, "was not closed");
}

#[test]
fn a_corrupt_summary_exits_with_status_2() {
    // Flip bytes inside the summary section (just before the footer): the
    // summary CRC or the record structure no longer holds.
    let dir = scratch("inspect_corrupt");
    let path = dir.join("run.mcap");
    let gas = synthetic_gas(50, 3, EDGE, 24);
    write_log(&path, &LogOptions::new(), &gas).finish().unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    let summary_start = mcap::read::footer(&bytes).unwrap().summary_start as usize;
    for byte in &mut bytes[summary_start + 1..summary_start + 40] {
        *byte ^= 0x5a;
    }
    std::fs::write(&path, &bytes).unwrap();
    assert_input_error(&path, "not a valid MCAP file");
}
