//! Round trips of the MCAP trajectory log through the `mcap` crate's readers.
//!
//! Reference values are what the test itself handed to the writer (a log
//! must return its input unchanged), the mcap crate's own indexed reader
//! (for the streaming reads of truncated files), and the MCAP/Foxglove
//! schema names of the specification.

mod mcap_support;

use std::collections::BTreeMap;

use edgas::Error;
use edgas::observe::mcap_inspect::LogSummary;
use edgas::observe::mcap_log::{LogOptions, McapLog, Topic, TopicSet};
use edgas::observe::mcap_records::{CollisionRecord, StatsRecord};
use foxglove::Decode;
use foxglove::messages::SceneUpdate;
use mcap_support::*;

fn messages_by_topic(bytes: &[u8]) -> BTreeMap<String, Vec<(u64, Vec<u8>)>> {
    let mut by_topic: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for message in mcap::MessageStream::new(bytes).unwrap() {
        let message = message.unwrap();
        by_topic
            .entry(message.channel.topic.clone())
            .or_default()
            .push((message.log_time, message.data.into_owned()));
    }
    by_topic
}

#[test]
fn round_trip_keeps_topics_schemas_counts_and_values() {
    let dir = scratch("round_trip");
    let path = dir.join("run.mcap");
    let gas = synthetic_gas(300, 5, EDGE, 7);
    write_log(&path, &LogOptions::new(), &gas).finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();

    // Schemas and counts from the summary, read by the mcap crate.
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let mut channels: Vec<(String, String, String, String)> = summary
        .channels
        .values()
        .map(|c| {
            let schema = c.schema.as_ref().unwrap();
            (
                c.topic.clone(),
                schema.name.clone(),
                schema.encoding.clone(),
                c.message_encoding.clone(),
            )
        })
        .collect();
    channels.sort();
    let expected = [
        ("/box", "foxglove.SceneUpdate", "protobuf", "protobuf"),
        ("/collisions", "edgas.Collision", "jsonschema", "json"),
        ("/spheres", "foxglove.SceneUpdate", "protobuf", "protobuf"),
        ("/stats", "edgas.Stats", "jsonschema", "json"),
    ]
    .map(|(a, b, c, d)| (a.to_string(), b.to_string(), c.to_string(), d.to_string()));
    assert_eq!(channels, expected);
    let stats = summary.stats.as_ref().unwrap();
    // 1 box + 5 frames + 5 stats + 5 collisions.
    assert_eq!(stats.message_count, 16);
    assert_eq!(stats.message_start_time, 0);
    // Last message: the collision at 4 × 0.25 s + 0.1 s = 1.1 s = 1.1e9 ns.
    assert_eq!(stats.message_end_time, 1_100_000_000);

    let by_topic = messages_by_topic(&bytes);
    assert_eq!(by_topic["/box"].len(), 1);
    assert_eq!(by_topic["/spheres"].len(), 5);

    // Frames: log time = simulated ns, one entity `gas` in frame `box`, one
    // sphere per particle at the written position, bit for bit.
    for (snapshot, (log_time, data)) in gas.iter().zip(&by_topic["/spheres"]) {
        assert_eq!(*log_time, (snapshot.time * 1e9) as u64);
        let update = SceneUpdate::decode(&data[..]).unwrap();
        assert_eq!(update.entities.len(), 1);
        let entity = &update.entities[0];
        assert_eq!(entity.id, "gas");
        assert_eq!(entity.frame_id, "box");
        assert_eq!(entity.spheres.len(), snapshot.positions.len());
        for (sphere, position) in entity.spheres.iter().zip(&snapshot.positions) {
            let p = sphere.pose.unwrap().position.unwrap();
            assert_eq!(p.x.to_bits(), position.x.to_bits());
            assert_eq!(p.y.to_bits(), position.y.to_bits());
            assert_eq!(p.z.to_bits(), position.z.to_bits());
            let size = sphere.size.unwrap();
            assert_eq!((size.x, size.y, size.z), (0.02, 0.02, 0.02));
            let colour = sphere.color.unwrap();
            assert_eq!(colour.a, 1.0);
        }
    }

    // Colour by speed relative to the rms speed: the rms speed computed here
    // from its definition; slower than rms → bluer than red, faster than
    // twice the rms → red.
    let snapshot = &gas[0];
    let rms = (snapshot
        .velocities
        .iter()
        .map(|v| v.length_squared())
        .sum::<f64>()
        / snapshot.velocities.len() as f64)
        .sqrt();
    let update = SceneUpdate::decode(&by_topic["/spheres"][0].1[..]).unwrap();
    for (sphere, v) in update.entities[0].spheres.iter().zip(&snapshot.velocities) {
        let c = sphere.color.unwrap();
        let ratio = v.length() / rms;
        if ratio < 0.9 {
            assert!(c.b > c.r, "ratio {ratio}: {c:?}");
        } else if ratio > 2.0 {
            assert!(c.r > 0.9 && c.b < 0.2, "ratio {ratio}: {c:?}");
        }
    }

    // The box: 12 edges of length EDGE.
    let boxed = SceneUpdate::decode(&by_topic["/box"][0].1[..]).unwrap();
    assert_eq!(boxed.entities[0].frame_id, "box");
    assert_eq!(boxed.entities[0].lines[0].points.len(), 24);

    // Stats and collisions: the JSON gives back exactly what was written.
    for (k, (snapshot, (log_time, data))) in gas.iter().zip(&by_topic["/stats"]).enumerate() {
        let record: StatsRecord = serde_json::from_slice(data).unwrap();
        assert_eq!(record, stats_at(k, snapshot.time));
        assert_eq!(*log_time, (snapshot.time * 1e9) as u64);
    }
    for (snapshot, (_, data)) in gas.iter().zip(&by_topic["/collisions"]) {
        let record: CollisionRecord = serde_json::from_slice(data).unwrap();
        assert_eq!(record, collision_at(snapshot.time + 0.1));
    }

    // Attachment and metadata through the indexes.
    let attachment = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
    assert_eq!(attachment.name, "scenario.toml");
    assert_eq!(attachment.media_type, "application/toml");
    assert_eq!(&attachment.data[..], SCENARIO);
    let names: Vec<&str> = summary
        .metadata_indexes
        .iter()
        .map(|m| m.name.as_str())
        .collect();
    assert_eq!(names, ["edgas", "edgas.end"]);
    let run = mcap::read::metadata(&bytes, &summary.metadata_indexes[0]).unwrap();
    for (key, value) in [
        ("program_version", "0.1.0"),
        ("scenario_hash", "abc123"),
        ("seed", "42"),
        ("rule", "constant eps=0.9"),
        ("material", "test"),
        ("log_time_per_simulated_second", "1e9"),
    ] {
        assert_eq!(run.metadata[key], value, "{key}");
    }
    let end = mcap::read::metadata(&bytes, &summary.metadata_indexes[1]).unwrap();
    assert_eq!(end.metadata["interrupted"], "false");
    assert_eq!(end.metadata["frames"], "5");
}

#[test]
fn summary_reader_reports_what_was_written() {
    let dir = scratch("summary_reader");
    let path = dir.join("run.mcap");
    let gas = synthetic_gas(50, 3, EDGE, 8);
    write_log(&path, &LogOptions::new(), &gas)
        .finish_interrupted()
        .unwrap();
    let summary = LogSummary::read(&path).unwrap();
    assert_eq!(summary.message_count, 1 + 3 + 3 + 3);
    assert_eq!(summary.topic("/spheres").unwrap().message_count, 3);
    assert_eq!(
        summary.topic("/spheres").unwrap().schema_name,
        "foxglove.SceneUpdate"
    );
    assert_eq!(
        summary.topic("/stats").unwrap().schema_encoding,
        "jsonschema"
    );
    // Frames at 0, 0.25, 0.5 s; last collision at 0.6 s.
    assert_eq!(summary.log_time_range, Some((0, 600_000_000)));
    assert_eq!(summary.simulated_time_range_s, Some((0.0, 0.6)));
    assert_eq!(summary.metadata("edgas").unwrap()["seed"], "42");
    assert_eq!(
        summary.metadata("edgas.end").unwrap()["interrupted"],
        "true"
    );
    assert_eq!(summary.attachments[0].name, "scenario.toml");
    assert_eq!(summary.attachments[0].bytes, SCENARIO.len() as u64);
    assert_eq!(summary.chunks.compression, ["zstd"]);
    assert!(summary.library.starts_with("edgas "));
}

#[test]
fn topic_subset_writes_only_the_chosen_channels() {
    let dir = scratch("topic_subset");
    let path = dir.join("run.mcap");
    let options = LogOptions {
        topics: TopicSet::parse(&["/stats"]).unwrap(),
        ..LogOptions::new()
    };
    let gas = synthetic_gas(10, 2, EDGE, 9);
    write_log(&path, &options, &gas).finish().unwrap();
    let summary = LogSummary::read(&path).unwrap();
    let topics: Vec<&str> = summary.topics.iter().map(|t| t.topic.as_str()).collect();
    assert_eq!(topics, ["/stats"]);
    assert_eq!(summary.message_count, 2);
    assert!(
        !TopicSet::parse(&["/stats"])
            .unwrap()
            .contains(Topic::Spheres)
    );
}

#[test]
fn short_runs_are_stretched_in_log_time() {
    // A run of 1e-9 s with 100 frames: the rule gives 1e14 ticks per second
    // (mcap_time docs), so frame k at k·1e-11 s sits at log time 1000·k.
    let dir = scratch("short_run");
    let path = dir.join("run.mcap");
    let options = LogOptions::for_run(1e-9, 100).unwrap();
    let mut log = McapLog::create(&path, &options).unwrap();
    log.write_metadata(&run_metadata()).unwrap();
    let gas = synthetic_gas(4, 3, EDGE, 10);
    for (k, snapshot) in gas.iter().enumerate() {
        log.write_frame(
            k as f64 * 1e-11,
            &snapshot.positions,
            &snapshot.velocities,
            RADIUS,
        )
        .unwrap();
    }
    log.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let times: Vec<u64> = messages_by_topic(&bytes)["/spheres"]
        .iter()
        .map(|(t, _)| *t)
        .collect();
    assert_eq!(times, [0, 1000, 2000]);
    let summary = LogSummary::read(&path).unwrap();
    assert_eq!(summary.log_time_per_simulated_second, Some(1e14));
}

#[test]
fn a_truncated_log_keeps_its_completed_chunks() {
    let dir = scratch("truncated");
    let path = dir.join("run.mcap");
    let gas = synthetic_gas(200, 8, EDGE, 11);
    write_log(&path, &LogOptions::new(), &gas).finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert!(
        summary.chunk_indexes.len() >= 8,
        "one chunk per frame at least"
    );

    // Cut the file in the middle of chunk j, as a killed writer would leave
    // it. The reference: chunks 0..j read through the indexed reader of the
    // complete file. (Chunk 0 holds only the schemas and channels; the
    // first frame is in chunk 1.)
    for j in [2, 5, summary.chunk_indexes.len() - 1] {
        let chunk = &summary.chunk_indexes[j];
        let cut = (chunk.chunk_start_offset + chunk.chunk_length / 2) as usize;
        let mut expected = Vec::new();
        for index in &summary.chunk_indexes[..j] {
            for message in summary.stream_chunk(&bytes, index).unwrap() {
                let message = message.unwrap();
                expected.push((
                    message.channel.topic.clone(),
                    message.log_time,
                    message.data,
                ));
            }
        }
        let mut streamed = Vec::new();
        let mut ended_in_error = false;
        for message in mcap::MessageStream::new(&bytes[..cut]).unwrap() {
            match message {
                Ok(m) => streamed.push((m.channel.topic.clone(), m.log_time, m.data)),
                Err(_) => {
                    ended_in_error = true;
                    break;
                }
            }
        }
        assert!(ended_in_error, "a cut file ends in an error, not silently");
        assert_eq!(streamed, expected, "cut in chunk {j}");
        assert!(!expected.is_empty());
    }
}

#[test]
fn a_killed_writer_leaves_every_frame_readable() {
    // A writer that is never closed (std::mem::forget: no finish, no drop),
    // as after SIGKILL: every frame the writing thread has taken from its
    // queue was handed to the OS. `flush` waits for the queue to drain, so
    // that the test does not race the thread.
    let dir = scratch("killed");
    let path = dir.join("run.mcap");
    let gas = synthetic_gas(100, 4, EDGE, 12);
    let mut log = write_log(&path, &LogOptions::new(), &gas);
    log.flush().unwrap();
    std::mem::forget(log);
    let bytes = std::fs::read(&path).unwrap();
    let mut frames = Vec::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let Ok(message) = message else { break };
        if message.channel.topic == "/spheres" {
            frames.push(SceneUpdate::decode(&message.data[..]).unwrap());
        }
    }
    assert_eq!(frames.len(), gas.len());
    let last = &frames[gas.len() - 1].entities[0].spheres;
    let p = last[17].pose.unwrap().position.unwrap();
    assert_eq!(p.x.to_bits(), gas[gas.len() - 1].positions[17].x.to_bits());

    // The summary reader says what is wrong, as an input error.
    let error = LogSummary::read(&path).unwrap_err();
    assert!(matches!(error, Error::Input(_)));
    assert!(error.to_string().contains("was not closed"), "{error}");
}

#[test]
fn unwritable_paths_are_input_errors_naming_the_path() {
    let dir = scratch("unwritable");
    let missing = dir.join("no-such-folder").join("run.mcap");
    let error = McapLog::create(&missing, &LogOptions::new())
        .err()
        .expect("a missing folder cannot be written");
    assert!(matches!(error, Error::Input(_)));
    assert!(
        error.to_string().contains("no-such-folder/run.mcap"),
        "{error}"
    );
    assert_eq!(error.exit_code(), 2);

    // A directory in place of the file.
    let error = McapLog::create(&dir, &LogOptions::new())
        .err()
        .expect("a directory is not a file");
    assert!(matches!(error, Error::Input(_)));
}

#[test]
fn same_input_gives_identical_bytes() {
    let dir = scratch("deterministic");
    let gas = synthetic_gas(100, 3, EDGE, 13);
    for name in ["a.mcap", "b.mcap"] {
        write_log(&dir.join(name), &LogOptions::new(), &gas)
            .finish()
            .unwrap();
    }
    assert_eq!(
        std::fs::read(dir.join("a.mcap")).unwrap(),
        std::fs::read(dir.join("b.mcap")).unwrap()
    );
}

#[test]
fn a_log_written_over_an_earlier_one_replaces_it_and_leaves_nothing_beside_it() {
    // The earlier log is moved aside and deleted (not truncated): the new
    // file has the bytes of the same log written to a fresh path, and the
    // folder holds nothing else once the log is closed.
    let dir = scratch("replace");
    let fresh = scratch("replace_fresh");
    let gas = synthetic_gas(100, 3, EDGE, 13);
    let other = synthetic_gas(300, 2, EDGE, 14);
    let path = dir.join("run.mcap");
    write_log(&path, &LogOptions::new(), &other)
        .finish()
        .unwrap();
    write_log(&path, &LogOptions::new(), &gas).finish().unwrap();
    write_log(&fresh.join("run.mcap"), &LogOptions::new(), &gas)
        .finish()
        .unwrap();
    assert_eq!(
        std::fs::read(&path).unwrap(),
        std::fs::read(fresh.join("run.mcap")).unwrap()
    );
    let names: Vec<_> = std::fs::read_dir(&*dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["run.mcap"]);
}

#[test]
fn ten_thousand_spheres_times_a_hundred_frames_fit_in_sixty_megabytes() {
    // The size target (BENCHMARKS.md, "Targets"): 10^4 spheres × 100 frames ≤ 60 MB with f64
    // positions. Positions uniform in the box carry full 52-bit mantissas,
    // like a real gas, so compression cannot cheat on them.
    let dir = scratch("size");
    let path = dir.join("run.mcap");
    let n = 10_000;
    let gas = synthetic_gas(n, 2, EDGE, 14);
    let options = LogOptions {
        topics: TopicSet::none().with(Topic::Spheres),
        ..LogOptions::new()
    };
    let mut log = McapLog::create(&path, &options).unwrap();
    for k in 0..100 {
        // Every frame is a zstd chunk of its own, compressed independently,
        // so reusing two snapshots cannot make frames compress against each
        // other; it only keeps the set-up short.
        let snapshot = &gas[k % 2];
        log.write_frame(
            k as f64 * 0.01,
            &snapshot.positions,
            &snapshot.velocities,
            RADIUS,
        )
        .unwrap();
    }
    log.finish().unwrap();
    let bytes = std::fs::metadata(&path).unwrap().len();
    let per_sphere_frame = bytes as f64 / (n as f64 * 100.0);
    eprintln!(
        "10^4 spheres x 100 frames: {bytes} bytes, {per_sphere_frame:.2} bytes per sphere-frame"
    );
    std::fs::remove_file(&path).unwrap();
    assert!(bytes <= 60_000_000, "{bytes} bytes");
}

#[test]
fn a_failing_disk_is_reported_as_an_internal_error() {
    // /dev/full accepts the open and fails every write with ENOSPC. The
    // failure shows already when the header is written (the mcap writer
    // seeks, which flushes the write buffer), so this checks the kind and
    // the message, not which call reports it.
    let path = std::path::Path::new("/dev/full");
    if !path.exists() {
        return; // not a Linux machine
    }
    let gas = synthetic_gas(100, 1, EDGE, 15);
    let result = McapLog::create(path, &LogOptions::new()).and_then(|mut log| {
        log.write_frame(0.0, &gas[0].positions, &gas[0].velocities, RADIUS)?;
        log.flush()?;
        log.finish()
    });
    let error = result.expect_err("the disk is full");
    assert!(matches!(error, Error::Internal(_)), "{error}");
    assert!(error.to_string().contains("/dev/full"), "{error}");
    assert_eq!(error.exit_code(), 1);
}

#[test]
fn a_dropped_log_is_closed_without_the_end_record() {
    let dir = scratch("dropped");
    let path = dir.join("run.mcap");
    let gas = synthetic_gas(30, 2, EDGE, 16);
    drop(write_log(&path, &LogOptions::new(), &gas));
    let summary = LogSummary::read(&path).unwrap();
    assert_eq!(summary.topic("/spheres").unwrap().message_count, 2);
    assert!(summary.metadata("edgas").is_some());
    assert!(summary.metadata("edgas.end").is_none());
}

#[test]
fn read_log_returns_what_was_written() {
    use edgas::observe::mcap_read::read_log;
    let dir = scratch("read_log");
    let path = dir.join("run.mcap");
    let gas = synthetic_gas(64, 3, EDGE, 17);
    write_log(&path, &LogOptions::new(), &gas).finish().unwrap();
    let contents = read_log(&path).unwrap();
    assert!(contents.complete);
    assert_eq!(contents.frames.len(), 3);
    for (frame, snapshot) in contents.frames.iter().zip(&gas) {
        assert_eq!(frame.log_time, (snapshot.time * 1e9) as u64);
        let written: Vec<[u64; 3]> = snapshot
            .positions
            .iter()
            .map(|p| [p.x, p.y, p.z].map(f64::to_bits))
            .collect();
        let read: Vec<[u64; 3]> = frame
            .positions
            .iter()
            .map(|p| [p.x, p.y, p.z].map(f64::to_bits))
            .collect();
        assert_eq!(read, written);
        assert!(frame.diameters.iter().all(|&d| d == 2.0 * RADIUS));
    }
    let stats: Vec<StatsRecord> = (0..3).map(|k| stats_at(k, gas[k].time)).collect();
    assert_eq!(contents.stats, stats);
    assert_eq!(contents.collisions[2], collision_at(gas[2].time + 0.1));

    // A cut copy: incomplete, with a prefix of the frames.
    let bytes = std::fs::read(&path).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let partial = read_log(&cut).unwrap();
    assert!(!partial.complete);
    assert!(partial.frames.len() < 3);
    assert_eq!(partial.frames[..], contents.frames[..partial.frames.len()]);

    // Not a file of ours.
    assert!(matches!(
        read_log(&dir.join("absent.mcap")),
        Err(Error::Input(_))
    ));
}
