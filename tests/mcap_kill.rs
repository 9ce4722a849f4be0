//! A writer process killed with SIGKILL mid-run: the frames it had flushed
//! stay readable by a streaming reader. The test re-runs its own binary as
//! the writer (`writer_child`, which does nothing unless the parent sets
//! the environment variable below). Reference: the positions the child was
//! given, regenerated here from the same seed.

mod mcap_support;

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};

use edgas::observe::mcap_inspect::LogSummary;
use edgas::observe::mcap_log::{LogOptions, McapLog};
use foxglove::Decode;
use foxglove::messages::SceneUpdate;
use mcap_support::*;

const CHILD_ENV: &str = "EDGAS_MCAP_KILL_CHILD_PATH";
const SEED: u64 = 31;

#[test]
fn writer_child() {
    let Ok(path) = std::env::var(CHILD_ENV) else {
        return; // only meaningful as the child of the test below
    };
    let gas = synthetic_gas(200, 1, EDGE, SEED);
    let mut log = McapLog::create(path.as_ref(), &LogOptions::new()).unwrap();
    log.write_metadata(&run_metadata()).unwrap();
    for k in 0..100_000u64 {
        log.write_frame(
            k as f64 * 0.01,
            &gas[0].positions,
            &gas[0].velocities,
            RADIUS,
        )
        .unwrap();
        log.write_stats(&stats_at(k as usize, k as f64 * 0.01))
            .unwrap();
        log.flush().unwrap();
        println!("flushed frame {k}");
        std::io::stdout().flush().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

#[test]
fn a_killed_writer_process_leaves_its_flushed_frames_readable() {
    let dir = scratch("kill_process");
    let path = dir.join("run.mcap");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args(["writer_child", "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, &path)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let mut flushed = 0;
    for line in BufReader::new(stdout).lines() {
        if line.unwrap().starts_with("flushed frame ") {
            flushed += 1;
            if flushed == 5 {
                break;
            }
        }
    }
    child.kill().unwrap(); // SIGKILL: no destructor, no summary
    child.wait().unwrap();
    assert_eq!(flushed, 5, "the child wrote its frames");

    let bytes = std::fs::read(&path).unwrap();
    let gas = synthetic_gas(200, 1, EDGE, SEED);
    let mut frames = 0;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let Ok(message) = message else { break };
        if message.channel.topic != "/spheres" {
            continue;
        }
        let update = SceneUpdate::decode(&message.data[..]).unwrap();
        let spheres = &update.entities[0].spheres;
        assert_eq!(spheres.len(), 200);
        for (sphere, p) in spheres.iter().zip(&gas[0].positions) {
            let q = sphere.pose.unwrap().position.unwrap();
            assert_eq!(
                [q.x, q.y, q.z].map(f64::to_bits),
                [p.x, p.y, p.z].map(f64::to_bits)
            );
        }
        frames += 1;
    }
    assert!(frames >= 5, "{frames} frames readable after the kill");
    let error = LogSummary::read(&path).unwrap_err();
    assert!(error.to_string().contains("was not closed"), "{error}");
}
