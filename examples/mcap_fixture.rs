//! Writes a small MCAP log plus plain-text copies of what went into it, for
//! the Python reader test (`tools/tests/test_read_mcap.py`), until the test
//! can run on a real `edgas run`.
//!
//! Usage: `cargo run --release --example mcap_fixture -- OUT_DIR`
//! writes OUT_DIR/run.mcap, OUT_DIR/stats.csv (time, temperature,
//! kinetic_energy, collisions per sample), OUT_DIR/frame_K.csv (x, y, z of
//! every particle in frame K, for K = 0 and the last frame) and
//! OUT_DIR/fixture.json (box edge, radius, particle and frame counts).
//! Numbers are printed with Rust's shortest round-trip formatting, so a
//! reader parses back the exact f64.

use std::fmt::Write as _;
use std::path::PathBuf;

use edgas::observe::mcap_log::{LogOptions, McapLog, RunMetadata};
use edgas::observe::mcap_records::StatsRecord;
use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

const PARTICLES: usize = 500;
const FRAMES: usize = 11;
const EDGE: f64 = 0.1; // m
const RADIUS: f64 = 0.001; // m
const MASS: f64 = 1e-5; // kg
const DURATION: f64 = 0.5; // s

fn main() {
    let Some(out) = std::env::args_os().nth(1).map(PathBuf::from) else {
        eprintln!("usage: mcap_fixture OUT_DIR");
        std::process::exit(2);
    };
    if let Err(error) = write_fixture(&out) {
        eprintln!("mcap_fixture: {error}");
        std::process::exit(error.exit_code());
    }
}

fn write_fixture(out: &std::path::Path) -> edgas::Result<()> {
    let io = |e: std::io::Error| edgas::Error::internal(format!("{}: {e}", out.display()));
    std::fs::create_dir_all(out).map_err(io)?;
    let mut rng = Pcg64::seed_from_u64(2012);
    let start: Vec<DVec3> = (0..PARTICLES)
        .map(|_| DVec3::new(rng.random(), rng.random(), rng.random()) * EDGE)
        .collect();
    let velocities: Vec<DVec3> = (0..PARTICLES)
        .map(|_| {
            let (x, y, z): (f64, f64, f64) = (
                rng.sample(StandardNormal),
                rng.sample(StandardNormal),
                rng.sample(StandardNormal),
            );
            DVec3::new(x, y, z) * 0.1
        })
        .collect();

    let options = LogOptions::for_run(DURATION, FRAMES as u64)?;
    let mut log = McapLog::create(&out.join("run.mcap"), &options)?;
    log.write_metadata(&RunMetadata {
        program_version: env!("CARGO_PKG_VERSION"),
        scenario_hash: "fixture",
        seed: 2012,
        rule: "free flight",
        material: "fixture",
    })?;
    log.write_box(0.0, EDGE)?;
    let mut stats_csv = String::from("time,temperature,kinetic_energy,collisions\n");
    for k in 0..FRAMES {
        let time = DURATION * k as f64 / (FRAMES - 1) as f64;
        // Free flight in the periodic box; speeds shrink with time as in a
        // cooling gas (the fixture needs changing numbers, not physics).
        let cooling = 1.0 / (1.0 + time);
        let positions: Vec<DVec3> = start
            .iter()
            .zip(&velocities)
            .map(|(r, v)| (*r + *v * time).rem_euclid(DVec3::splat(EDGE)))
            .collect();
        let now: Vec<DVec3> = velocities.iter().map(|v| *v * cooling).collect();
        let kinetic_energy: f64 = now.iter().map(|v| 0.5 * MASS * v.length_squared()).sum();
        let temperature = 2.0 * kinetic_energy / (3.0 * PARTICLES as f64);
        let collisions = 37 * k as u64;
        log.write_frame(time, &positions, &now, RADIUS)?;
        log.write_stats(&StatsRecord {
            time,
            temperature,
            kinetic_energy,
            collisions,
            collisions_per_particle: 2.0 * collisions as f64 / PARTICLES as f64,
            tc_collisions: None,
            contact_conflicts: None,
        })?;
        let _ = writeln!(
            stats_csv,
            "{time:?},{temperature:?},{kinetic_energy:?},{collisions}"
        );
        if k == 0 || k == FRAMES - 1 {
            let mut frame_csv = String::from("x,y,z\n");
            for p in &positions {
                let _ = writeln!(frame_csv, "{:?},{:?},{:?}", p.x, p.y, p.z);
            }
            std::fs::write(out.join(format!("frame_{k}.csv")), frame_csv).map_err(io)?;
        }
    }
    log.finish()?;
    std::fs::write(out.join("stats.csv"), stats_csv).map_err(io)?;
    let fixture = serde_json::json!({
        "edge": EDGE,
        "radius": RADIUS,
        "particles": PARTICLES,
        "frames": FRAMES,
        "last_frame": FRAMES - 1,
    });
    std::fs::write(out.join("fixture.json"), fixture.to_string()).map_err(io)?;
    Ok(())
}
