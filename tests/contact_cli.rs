//! The `collide` and `sweep` commands through the binary: bad input (exit
//! status 2, one line naming the flag, no output file), bounded work, JSON
//! keys, and the zero crossing reported by `sweep` against the quadrature.

mod support;

use edgas::theory::collision::{ElasticLaw, elastic_orbit};
use std::path::PathBuf;
use std::process::Command;

use support::edgas;

/// A fresh folder; unique per call (tests run in parallel, some with the
/// same name).
fn scratch(name: &str) -> PathBuf {
    support::unique_scratch("contact_cli", name)
}

const DASHPOT: [&str; 8] = [
    "--model",
    "linear-dashpot",
    "--stiffness",
    "1.5e5",
    "--radius",
    "0.1",
    "--density",
    "1140",
];

/// Run `collide` and `sweep` with `extra` replacing/adding flags; both must
/// fail with status 2, a single stderr line containing `needle`, and the
/// sweep must not create its output files.
fn rejects(base: &[&str], extra: &[&str], needle: &str) {
    let dir = scratch(&needle.replace(['-', ' ', '/'], "_"));
    let csv = dir.join("out.csv");
    let svg = dir.join("out.svg");
    let mut collide = vec!["collide"];
    collide.extend_from_slice(base);
    collide.extend_from_slice(extra);
    if !extra.contains(&"--speed") {
        collide.extend_from_slice(&["--speed", "10"]);
    }
    let mut sweep = vec!["sweep"];
    sweep.extend_from_slice(base);
    let extra_sweep: Vec<&str> = if let Some(i) = extra.iter().position(|a| *a == "--speed") {
        let mut v = extra.to_vec();
        v[i] = "--speeds";
        v
    } else if let Some(i) = extra.iter().position(|a| *a == "--eccentricity") {
        let mut v = extra.to_vec();
        v[i] = "--eccentricities";
        v[i + 1] = if v[i + 1].starts_with('-') {
            "-0.1:0.5:3"
        } else {
            "0:1:3"
        };
        v
    } else {
        extra.to_vec()
    };
    sweep.extend_from_slice(&extra_sweep);
    let (csv_s, svg_s) = (
        csv.to_str().unwrap().to_string(),
        svg.to_str().unwrap().to_string(),
    );
    sweep.extend_from_slice(&["-o", &csv_s, "--plot", &svg_s]);
    for args in [collide, sweep] {
        let out = edgas(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(needle),
            "{args:?}: '{stderr}' lacks '{needle}'"
        );
        assert_eq!(
            stderr.trim_end().lines().count(),
            1,
            "{args:?}: not one line: {stderr}"
        );
        assert!(stderr.starts_with("edgas: "), "{stderr}");
        assert!(out.stdout.is_empty());
    }
    assert!(!csv.exists() && !svg.exists(), "an output file was created");
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        0,
        "stray files in {dir:?}"
    );
}

#[test]
fn bad_numbers_are_rejected_with_the_flag_and_range() {
    let hertz = [
        "--model",
        "viscoelastic",
        "--material",
        "iron",
        "--radius",
        "0.1",
    ];
    rejects(
        &[
            "--model",
            "linear-dashpot",
            "--radius",
            "0.1",
            "--density",
            "1140",
        ],
        &["--stiffness", "-1"],
        "--stiffness = -1",
    );
    rejects(&DASHPOT, &["--damping", "-5"], "--damping = -5");
    rejects(&DASHPOT, &["--damping", "nan"], "--damping = NaN");
    rejects(&hertz, &["--poisson", "0.6"], "--poisson = 0.6");
    rejects(&hertz, &["--poisson", "-1"], "-1 < poisson <= 0.5");
    rejects(&hertz, &["--young", "0"], "--young = 0");
    rejects(&hertz, &["--dissipation", "-1e-4"], "--dissipation");
    rejects(&hertz, &["--density2", "inf"], "--density2 = inf");
    rejects(
        &[
            "--model",
            "linear-dashpot",
            "--stiffness",
            "1.5e5",
            "--density",
            "1140",
        ],
        &["--radius", "0"],
        "--radius = 0",
    );
    rejects(&DASHPOT, &["--radius2", "-0.1"], "--radius2 = -0.1");
    rejects(&DASHPOT, &["--speed", "0"], "--speed");
    rejects(&DASHPOT, &["--speed", "-3"], "--speed");
    rejects(&DASHPOT, &["--speed", "inf"], "--speed");
    rejects(&DASHPOT, &["--eccentricity", "1"], "--eccentricit");
    rejects(&DASHPOT, &["--eccentricity", "-0.1"], "--eccentricit");
    rejects(&DASHPOT, &["--tolerance", "0"], "--tolerance = 0");
    rejects(&DASHPOT, &["--tolerance", "0.5"], "--tolerance = 0.5");
    rejects(
        &DASHPOT,
        &[
            "--friction-stiffness",
            "-1",
            "--friction-coefficient",
            "0.3",
        ],
        "--friction-stiffness = -1",
    );
    rejects(
        &DASHPOT,
        &[
            "--friction-stiffness",
            "1e5",
            "--friction-coefficient",
            "-0.3",
        ],
        "--friction-coefficient = -0.3",
    );
}

#[test]
fn unknown_material_and_missing_parameters_are_rejected() {
    rejects(
        &["--model", "viscoelastic", "--radius", "0.1"],
        &["--material", "unobtainium"],
        "unknown material 'unobtainium'",
    );
    rejects(
        &[
            "--model",
            "linear-dashpot",
            "--radius",
            "0.1",
            "--density",
            "1140",
        ],
        &[],
        "missing --stiffness",
    );
    rejects(
        &[
            "--model",
            "linear-dashpot",
            "--stiffness",
            "1e5",
            "--density",
            "1140",
        ],
        &[],
        "missing --radius",
    );
    rejects(
        &[
            "--model",
            "linear-dashpot",
            "--stiffness",
            "1e5",
            "--radius",
            "0.1",
        ],
        &[],
        "missing --density",
    );
    rejects(
        &["--stiffness", "1e5", "--radius", "0.1", "--density", "1"],
        &[],
        "missing --model",
    );
    rejects(
        &[
            "--model",
            "viscoelastic",
            "--radius",
            "0.1",
            "--density",
            "1000",
            "--poisson",
            "0.3",
        ],
        &[],
        "missing --young",
    );
    rejects(
        &DASHPOT,
        &["--friction-stiffness", "1e5"],
        "missing --friction-coefficient",
    );
    rejects(&DASHPOT, &["--young", "1e9"], "--young does not apply");
}

#[test]
fn missing_speed_bad_grids_and_missing_folders_are_rejected() {
    let out = edgas(&[&["collide"], &DASHPOT[..]].concat());
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing --speed"));
    for grid in ["0:0.5", "0.5:0.1:10", "0:1:10", "0:0.9:1", "a:b:c"] {
        let out = edgas(&[&["sweep"], &DASHPOT[..], &["--eccentricities", grid]].concat());
        assert_eq!(out.status.code(), Some(2), "{grid}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("--eccentricities"));
    }
    for speeds in ["1,x", "1,-2", "0"] {
        let out = edgas(&[&["sweep"], &DASHPOT[..], &["--speeds", speeds]].concat());
        assert_eq!(out.status.code(), Some(2), "{speeds}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("--speeds"));
    }
    let out = edgas(
        &[
            &["sweep"],
            &DASHPOT[..],
            &["-o", "/nonexistent-edgas-folder/x.csv"],
        ]
        .concat(),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not exist"));
}

#[test]
fn a_collision_that_does_not_end_stops_with_bounded_work() {
    // Five steps cannot finish any contact: the solver must stop and say why.
    let out = edgas(
        &[
            &["collide"],
            &DASHPOT[..],
            &["--speed", "10", "--max-steps", "5"],
        ]
        .concat(),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("did not end within --max-steps 5"),
        "{stderr}"
    );
    // A law so soft that the spheres would pass through each other.
    let out = edgas(&[
        "collide",
        "--model",
        "linear-dashpot",
        "--stiffness",
        "1",
        "--radius",
        "0.1",
        "--density",
        "1140",
        "--speed",
        "10",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("far too soft"));
}

#[test]
fn collide_json_has_the_documented_keys() {
    let out = edgas(
        &[
            &["collide"],
            &DASHPOT[..],
            &[
                "--damping",
                "1000",
                "--speed",
                "10",
                "--eccentricity",
                "0.9",
                "--json",
            ],
        ]
        .concat(),
    );
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "contact_time",
        "rotation",
        "eps_n",
        "eps_n_hs",
        "separation",
        "energy_ratio",
        "release_rotation",
        "release_time",
        "steps",
        "rhs_evaluations",
        "out_normal",
        "out_tangential",
    ] {
        assert!(v[key].is_number(), "missing {key}");
    }
    // Damped: the contact ends compressed, and the free flight adds time and turn.
    assert!(v["separation"].as_f64().unwrap() < 1.0);
    assert!(v["release_time"].as_f64().unwrap() > v["contact_time"].as_f64().unwrap());
    assert!(v["release_rotation"].as_f64().unwrap() > v["rotation"].as_f64().unwrap());
}

/// The root of φ′(e) = arccos e (ε_n^HS = 0 by Eq. 16) for the elastic
/// dashpot of the seed's Fig. 4, with φ′ from the orbit quadrature, by bisection.
fn fig4_quadrature_root() -> f64 {
    let m_eff = 0.5 * 1140.0 * 4.0 / 3.0 * std::f64::consts::PI * 0.1_f64.powi(3);
    let law = ElasticLaw::Linear { stiffness: 1.5e5 };
    let f = |e: f64| elastic_orbit(law, m_eff, 0.2, 10.0, e, 96).1 - e.acos();
    let (mut lo, mut hi) = (0.5, 0.999);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 { hi = mid } else { lo = mid }
    }
    0.5 * (lo + hi)
}

#[test]
fn sweep_zero_crossing_equals_the_quadrature_root_for_fig4() {
    // Seed Fig. 4, elastic: k = 1.5e5 N/m, R = 0.1 m, ρ = 1140 kg/m³, v = 10 m/s.
    // Reference: the root of φ′(e) = arccos e (ε_n^HS = 0 by Eq. 16) with φ′
    // from the orbit quadrature, found by bisection here.
    let dir = scratch("fig4");
    let csv = dir.join("fig4.csv");
    let out = edgas(
        &[
            &["sweep"],
            &DASHPOT[..],
            &[
                "--eccentricities",
                "0:0.999:50",
                "--speeds",
                "10",
                "-o",
                csv.to_str().unwrap(),
                "--json",
            ],
        ]
        .concat(),
    );
    support::ok(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["rows"], 50);
    let reported = v["zero_crossings"][0]["eccentricity"].as_f64().unwrap();
    let root = fig4_quadrature_root();
    assert!(
        (reported - root).abs() < 1e-8,
        "sweep {reported} vs quadrature {root}"
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 51);
    assert!(text.starts_with("eccentricity,speed,contact_time,rotation,eps_n,eps_n_hs"));
}

#[test]
fn sweep_output_is_deterministic_and_written_whole() {
    // Same input, same output bytes, whatever the thread scheduling; the
    // CSV and SVG exist only after the run and no temporary file remains.
    let dir = scratch("determinism");
    let mut texts = Vec::new();
    for (run, threads) in [(0, "1"), (1, "2")] {
        let csv = dir.join(format!("run{run}.csv"));
        let svg = dir.join(format!("run{run}.svg"));
        let out = Command::new(env!("CARGO_BIN_EXE_edgas"))
            .env("RAYON_NUM_THREADS", threads)
            .args(
                [
                    &["sweep"],
                    &DASHPOT[..],
                    &[
                        "--damping",
                        "1000",
                        "--friction-stiffness",
                        "1e5",
                        "--friction-coefficient",
                        "0.3",
                        "--eccentricities",
                        "0:0.99:40",
                        "--speeds",
                        "3,10",
                        "-o",
                        csv.to_str().unwrap(),
                        "--plot",
                        svg.to_str().unwrap(),
                    ],
                ]
                .concat(),
            )
            .output()
            .unwrap();
        support::ok(&out);
        let svg = std::fs::read_to_string(&svg).unwrap();
        assert!(svg.starts_with("<svg"));
        support::assert_round_ticks(&svg, "sweep --plot");
        texts.push(std::fs::read_to_string(&csv).unwrap());
    }
    assert_eq!(texts[0], texts[1]);
    assert_eq!(texts[0].lines().count(), 81);
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
}

#[test]
fn paper_figures_script_regenerates_every_figure() {
    // tools/paper_figures.py drives the CLI for Figs. 3–10; it must run to the
    // end (every sweep of every figure solves) and write its table. The
    // script needs python3; without it this test has nothing to check.
    if Command::new("python3").arg("--version").output().is_err() {
        eprintln!("python3 not found: skipped");
        return;
    }
    let dir = scratch("figures");
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tools/paper_figures.py");
    let out = Command::new("python3")
        .arg(script)
        .arg(&dir)
        .env("EDGAS", env!("CARGO_BIN_EXE_edgas"))
        .output()
        .unwrap();
    support::ok(&out);
    for fig in [
        "fig3", "fig4a", "fig4b", "fig4c", "fig5a", "fig5b", "fig6a", "fig6b", "fig6c", "fig7",
        "fig8a", "fig8b", "fig8c", "fig9a", "fig9b", "fig9c", "fig10a", "fig10b",
    ] {
        let svg = std::fs::read_to_string(dir.join(format!("{fig}.svg")))
            .unwrap_or_else(|e| panic!("{fig}.svg: {e}"));
        support::assert_round_ticks(&svg, fig);
    }
    // The axis descriptions give their units.
    let fig4a = std::fs::read_to_string(dir.join("fig4a.svg")).unwrap();
    assert!(fig4a.contains("eccentricity e = d/l (dimensionless)"));
    assert!(fig4a.contains("contact time τ (s)"));
    let table = std::fs::read_to_string(dir.join("zero_crossings.csv")).unwrap();
    // Fig. 4, γ = 0: the same crossing as the sweep test above (quadrature
    // root 0.89780…, see sweep_zero_crossing_equals_the_quadrature_root_for_fig4).
    let row = table
        .lines()
        .find(|l| l.starts_with("4,γ = 0,"))
        .expect("Fig. 4 elastic row");
    let e: f64 = row.split(',').nth(3).unwrap().parse().unwrap();
    assert!((e - 0.8978).abs() < 1e-4, "{row}");
}
