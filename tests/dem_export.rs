//! `edgas export lammps`: the files it writes (names, the data file's
//! state equals the engine's for the seed, the force-law mapping of seed
//! Eq. 21 and Eq. 24–25) and what it refuses (exit status 2, nothing
//! written). No LAMMPS needed.

mod support;

use std::path::{Path, PathBuf};

use support::edgas;
use support::scenario::{Scenario, fig4_material};

fn scratch(name: &str) -> PathBuf {
    support::scratch("dem_export", name)
}

/// A scene of 300 spheres (placed at random) with the `material` and
/// `rule` lines, written as `dir/scene.toml`.
fn scene(dir: &Path, material: &str, rule: &str) -> PathBuf {
    let text = Scenario::new(300, 0.02)
        .material(material)
        .initial("temperature = 60.0\nplacement = \"random\"")
        .rule(rule)
        .run("collisions_per_particle = 1.0")
        .text(&dir.join("out"));
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The seed's Fig. 4 dashpot, γ = 1000 kg/s.
fn dashpot() -> String {
    fig4_material(1000.0)
}

#[test]
fn the_data_file_holds_the_engines_initial_state_and_the_script_the_dashpot() {
    let dir = scratch("dashpot");
    let file = scene(&dir, &dashpot(), "kind = \"geometric\"");
    let out = dir.join("lammps");
    let o = edgas(&[
        "export",
        "lammps",
        file.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    support::ok(&o);
    let script = std::fs::read_to_string(out.join("in.lammps")).unwrap();
    assert!(script.contains("read_data data.lammps"));
    assert!(script.contains(
        "pair_coeff * * hooke 1.5e5 1e3 tangential linear_nohistory 0 0 damping velocity limit_damping"
    ));
    assert!(script.contains("fix integrate all nve/sphere"));
    // Every command line carries a comment, but `dimension` and `thermo_style`.
    for line in script.lines().filter(|l| !l.starts_with('#')) {
        assert!(
            line.contains(" # ")
                || line.starts_with("dimension")
                || line.starts_with("thermo_style"),
            "no comment: {line}"
        );
    }
    // Timestep: the central contact time at 2√(T0/m) over 200. Reference:
    // the closed form of the dashpot with the F_n = 0 end (Schwager &
    // Pöschel 2007): τ = atan2(2βω, β² − ω²)/ω (under-damped) — independent
    // of speed for the linear law.
    let m = 1140.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-3;
    let m_eff = m / 2.0;
    let beta: f64 = 1000.0 / (2.0 * m_eff);
    let omega = (1.5e5 / m_eff - beta * beta).sqrt();
    let tau = (2.0 * beta * omega).atan2(beta * beta - omega * omega) / omega;
    let dt: f64 = script
        .lines()
        .find_map(|l| l.strip_prefix("timestep "))
        .and_then(|l| l.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    assert!((dt * 200.0 / tau - 1.0).abs() < 1e-8, "dt {dt}, tau {tau}");

    // The data file: the same N, box and state as the engine's generator
    // for seed 7 (the `edgas run` final state of a zero-length run).
    let data = std::fs::read_to_string(out.join("data.lammps")).unwrap();
    assert!(data.contains("300 atoms"));
    let atoms: Vec<Vec<f64>> = section(&data, "Atoms # sphere");
    let velocities: Vec<Vec<f64>> = section(&data, "Velocities");
    assert_eq!((atoms.len(), velocities.len()), (300, 300));
    let state_run = dir.join("zero");
    let o = edgas(&[
        "run",
        file.to_str().unwrap(),
        "--quiet",
        "--set",
        "run.collisions_per_particle=0",
        "--set",
        &format!("output.dir=\"{}\"", state_run.display()),
        "--set",
        "output.final_state=\"state.csv\"",
    ]);
    support::ok(&o);
    let state = std::fs::read_to_string(state_run.join("state.csv")).unwrap();
    let rows: Vec<Vec<f64>> = state
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 300);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(atoms[k][0], (k + 1) as f64);
        assert_eq!((atoms[k][2], atoms[k][3]), (0.2, 1140.0));
        for a in 0..3 {
            assert!((atoms[k][4 + a] - row[a]).abs() < 1e-12, "atom {k}");
            assert_eq!(velocities[k][1 + a], row[3 + a], "atom {k}");
            assert_eq!(velocities[k][4 + a], 0.0, "no spin");
        }
    }
}

/// The numeric rows of a data-file section.
fn section(data: &str, title: &str) -> Vec<Vec<f64>> {
    data.lines()
        .skip_while(|l| l.trim() != title)
        .skip(2)
        .take_while(|l| !l.trim().is_empty())
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect()
}

#[test]
fn the_viscoelastic_damping_maps_to_lammps_eta() {
    let dir = scratch("hertz");
    let material = "model = \"viscoelastic\"\nyoung = 1e7\npoisson = 0.3\ndissipation = 1e-4";
    let file = scene(
        &dir,
        material,
        "kind = \"constant\"\nrestitution = \"central\"",
    );
    let out = dir.join("lammps");
    let o = edgas(&[
        "export",
        "lammps",
        file.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    support::ok(&o);
    let script = std::fs::read_to_string(out.join("in.lammps")).unwrap();
    let line = script
        .lines()
        .find(|l| l.starts_with("pair_coeff"))
        .unwrap();
    let words: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(words[3], "hertz/material");
    let (young, eta, poisson): (f64, f64, f64) = (
        words[4].parse().unwrap(),
        words[5].parse().unwrap(),
        words[6].parse().unwrap(),
    );
    // η = A·Y/((1 − ν²)·m_eff), m_eff = m/2 (the mapping measured against the solver, docs/dem.md).
    let m = 1140.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-3;
    let expected = 1e-4 * 1e7 / ((1.0 - 0.09) * (m / 2.0));
    assert_eq!((young, poisson), (1e7, 0.3));
    assert!((eta / expected - 1.0).abs() < 1e-12, "{eta} vs {expected}");
    assert!(line.contains("damping viscoelastic limit_damping"));
    assert!(line.contains("tangential linear_nohistory 0 0"));
}

#[test]
fn what_dem_cannot_do_is_refused_with_status_2_and_nothing_written() {
    let dashpot = dashpot();
    let cases = [
        (
            "constant_without_material",
            "",
            "kind = \"constant\"\nrestitution = 0.9",
            "material: DEM needs a force law, and a constant-ε rule",
        ),
        (
            "tc_model",
            dashpot.as_str(),
            "kind = \"constant\"\nrestitution = 0.9\ntc = 1e-4",
            "rule.tc: the TC model",
        ),
    ];
    for (name, material, rule, expected) in cases {
        let dir = scratch(name);
        let file = scene(&dir, material, rule);
        let out = dir.join("lammps");
        let o = edgas(&[
            "export",
            "lammps",
            file.to_str().unwrap(),
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(expected), "{name}: {err}");
        assert_eq!(err.lines().count(), 1, "{name}: {err}");
        assert!(!out.exists(), "{name}: wrote {}", out.display());
    }
    // Friction: refused by the scenario reader (smooth spheres only).
    let dir = scratch("friction");
    let file = scene(
        &dir,
        &format!("{dashpot}\nfriction_coefficient = 0.5"),
        "kind = \"geometric\"",
    );
    let o = edgas(&[
        "export",
        "lammps",
        file.to_str().unwrap(),
        dir.join("x").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("friction is not supported"));
}

#[test]
fn dem_section_keys_are_checked() {
    let dir = scratch("dem_keys");
    let file = scene(&dir, &dashpot(), "kind = \"geometric\"");
    let out = dir.join("lammps");
    for (set, expected) in [
        (
            "dem.steps_per_contact=5",
            "dem.steps_per_contact: 5 is out of range: allowed integers in [10, 1000000]",
        ),
        ("dem.command=\" \"", "dem.command: must not be empty"),
        (
            "dem.speed=1",
            "dem.speed: unknown key; allowed: command, steps_per_contact",
        ),
    ] {
        let o = edgas(&[
            "export",
            "lammps",
            file.to_str().unwrap(),
            out.to_str().unwrap(),
            "--set",
            set,
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(expected), "{set}: {err}");
    }
    let o = edgas(&[
        "export",
        "lammps",
        file.to_str().unwrap(),
        out.to_str().unwrap(),
        "--set",
        "dem.steps_per_contact=400",
    ]);
    assert!(o.status.success());
    let script = std::fs::read_to_string(out.join("in.lammps")).unwrap();
    assert!(script.contains("tau_c/400"));
}

#[test]
fn without_lammps_a_dem_run_exits_2_with_how_to_install_it_and_writes_nothing() {
    let dir = scratch("no_lammps");
    let out = dir.join("out");
    let o = edgas(&[
        "run",
        "scenarios/dem-dashpot.toml",
        "--set",
        &format!("output.dir=\"{}\"", out.display()),
        "--set",
        "dem.command=\"no-such-lmp\"",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("LAMMPS not found") && err.contains("apt-get install lammps"),
        "{err}"
    );
    assert!(!out.exists());
}
