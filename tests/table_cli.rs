//! `edgas table` through the binary: refusals (exit 2), JSON keys,
//! scenario sections with preset override, determinism.

mod support;

use std::path::PathBuf;
use std::process::Output;

use support::edgas;

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("edgas-table-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

const DASHPOT: [&str; 10] = [
    "--model",
    "linear-dashpot",
    "--stiffness",
    "1.5e5",
    "--damping",
    "1000",
    "--radius",
    "0.1",
    "--density",
    "1140",
];

fn build_small(out: &str) -> PathBuf {
    let path = temp(out);
    let mut args = vec!["table", "build"];
    args.extend(DASHPOT);
    args.extend([
        "--speeds",
        "0.5:4",
        "--resolution",
        "8:8",
        "--order",
        "4",
        "-o",
        path.to_str().unwrap(),
    ]);
    let o = edgas(&args);
    support::ok(&o);
    path
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn friction_is_refused_with_the_reason() {
    let mut args = vec!["table", "build"];
    args.extend(DASHPOT);
    args.extend([
        "--friction-stiffness",
        "1e5",
        "--friction-coefficient",
        "0.3",
        "--speeds",
        "1:2",
        "-o",
        "/tmp/x.json",
    ]);
    let o = edgas(&args);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("spin"), "{}", stderr(&o));
}

#[test]
fn bad_build_flags_exit_2_before_any_work() {
    let out = temp("never.json");
    for (speeds, extra, phrase) in [
        ("10:1", None, "VMIN < VMAX"),
        ("abc", None, "malformed"),
        ("1:10", Some(["--max-error", "0"]), "max-error"),
        ("1:10", Some(["--order", "5"]), "order"),
        ("1:10", Some(["--resolution", "2:2"]), "resolution"),
    ] {
        let mut args = vec!["table", "build"];
        args.extend(DASHPOT);
        args.extend(["--speeds", speeds, "-o", out.to_str().unwrap()]);
        if let Some(x) = extra {
            args.extend(x);
        }
        let o = edgas(&args);
        assert_eq!(o.status.code(), Some(2), "{speeds} {extra:?}");
        assert!(stderr(&o).contains(phrase), "{}", stderr(&o));
        assert!(!out.exists());
    }
    let o = edgas(&[
        "table",
        "build",
        "--model",
        "linear-dashpot",
        "--speeds",
        "1:2",
        "-o",
        "/nonexistent-dir/t.json",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn lookup_json_keys_and_range_errors() {
    let path = build_small("lookup.json");
    let p = path.to_str().unwrap();
    let o = edgas(&[
        "table",
        "lookup",
        p,
        "--eccentricity",
        "0.5",
        "--speed",
        "2",
        "--json",
    ]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in [
        "eps_n_hs",
        "eps_n",
        "energy_ratio",
        "release_rotation",
        "release_time",
        "normal_velocity",
        "tangential_velocity",
    ] {
        assert!(v[key].is_f64(), "missing {key}");
    }
    // Reference: ε_n^HS = g*·n0/(v√(1−e²)) (Eq. 1) and energy ratio = |g*|²/v².
    let (gn, gt) = (
        v["normal_velocity"].as_f64().unwrap(),
        v["tangential_velocity"].as_f64().unwrap(),
    );
    assert!((v["eps_n_hs"].as_f64().unwrap() - gn / 0.75f64.sqrt()).abs() < 1e-14);
    assert!((v["energy_ratio"].as_f64().unwrap() - (gn * gn + gt * gt)).abs() < 1e-14);
    let o = edgas(&[
        "table",
        "lookup",
        p,
        "--eccentricity",
        "0.5",
        "--speed",
        "5",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("4 m/s"), "{}", stderr(&o));
    let o = edgas(&[
        "table",
        "lookup",
        p,
        "--eccentricity",
        "1.0",
        "--speed",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let o = edgas(&[
        "table", "lookup", p, "--speed", "2", "--csv", "--points", "11",
    ]);
    assert!(o.status.success());
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 12);
}

#[test]
fn check_and_show_report_their_keys() {
    let path = build_small("check.json");
    let o = edgas(&[
        "table",
        "check",
        path.to_str().unwrap(),
        "--samples",
        "200",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["max_error", "rms_error", "lookup_ns", "solve_us", "entries"] {
        assert!(v[key].is_number(), "missing {key}");
    }
    let o = edgas(&["table", "show", path.to_str().unwrap(), "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["provenance"]["law"]["model"], "linear-dashpot");
    let svg = temp("plot.svg");
    let o = edgas(&[
        "table",
        "plot",
        path.to_str().unwrap(),
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(svg.contains("<svg"));
    // Round labelled ticks on both axes, and the axes' descriptions.
    support::assert_round_ticks(&svg, "table plot");
    assert!(svg.contains("eccentricity e = d/l (dimensionless)"));
    assert!(svg.contains("ε_n^HS (dimensionless)"));
    assert!(svg.contains(" m/s"), "speeds in the legend with their unit");
}

#[test]
fn builds_are_deterministic() {
    let a = std::fs::read(build_small("det-a.json")).unwrap();
    let b = std::fs::read(build_small("det-b.json")).unwrap();
    assert_eq!(a, b);
}

#[test]
fn scenario_sections_give_the_model_and_keys_override_the_preset() {
    let scenario = temp("rubber.toml");
    std::fs::write(
        &scenario,
        "version = 1\n[scene]\nkind = \"anything\"\n[material]\nmodel = \"viscoelastic\"\npreset = \"soft-silicon-rubber\"\n\
         young = 2e7\ndissipation = 1e-4\n[species]\nradius = 0.1\n",
    )
    .unwrap();
    let out = temp("scenario.json");
    let o = edgas(&[
        "table",
        "build",
        "--scenario",
        scenario.to_str().unwrap(),
        "--speeds",
        "1:4",
        "--resolution",
        "8:8",
        "--order",
        "4",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = edgas(&["table", "show", out.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // Reference: the seed's Table I for soft silicon rubber (ν = 0.5, ρ = 2000),
    // with young overridden.
    let p = &v["provenance"];
    assert_eq!(p["law"]["young"], 2e7);
    assert_eq!(p["law"]["poisson"], 0.5);
    assert_eq!(p["species"]["density1"], 2000.0);
    assert_eq!(p["preset"], "soft-silicon-rubber");

    let bad = temp("bad.toml");
    std::fs::write(&bad, "[material]\nmodel = \"viscoelastic\"\nyoung = 1e7\npoisson = 0.5\nfriction = 0.3\n[species]\nradius = 0.1\ndensity = 1000\n").unwrap();
    let o = edgas(&[
        "table",
        "build",
        "--scenario",
        bad.to_str().unwrap(),
        "--speeds",
        "1:4",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let msg = stderr(&o);
    assert!(
        msg.contains("bad.toml") && msg.contains("friction"),
        "{msg}"
    );

    let missing = temp("missing.toml");
    std::fs::write(
        &missing,
        "[material]\nmodel = \"linear-dashpot\"\n[species]\nradius = 0.1\ndensity = 1000\n",
    )
    .unwrap();
    let o = edgas(&[
        "table",
        "build",
        "--scenario",
        missing.to_str().unwrap(),
        "--speeds",
        "1:4",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("[material] stiffness"),
        "{}",
        stderr(&o)
    );

    let o = edgas(&[
        "table",
        "build",
        "--scenario",
        missing.to_str().unwrap(),
        "--radius",
        "0.1",
        "--speeds",
        "1:4",
        "-o",
        "x.json",
    ]);
    assert_eq!(o.status.code(), Some(2));
}
