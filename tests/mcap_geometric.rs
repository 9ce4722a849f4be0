//! `/collisions` and `/stats` of a run under the geometric rule
//! (docs/mcap.md, docs/geometric-rule.md), and frames that leave such a run
//! unchanged.
//!
//! Reference values come from outside the log: the rule table itself (built
//! here with the library and loaded by the run from a file), queried with
//! [`RuleTable::diagnostics`] at each record's (e, v); the run's summary and
//! CSV; a run of the same scenario without a log.

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use edgas::observe::mcap_read::read_log;
use edgas::rule::RuleTable;
use support::engine::coarse_table;
use support::scenario::{Scenario, fig4_material};

fn scratch(name: &str) -> PathBuf {
    support::scratch("mcap_geometric", name)
}

/// A coarse table (fixed 6 × 6 nodes per binade) over 0.01–100 m/s: at
/// T0 = 60 J and m = 4.78 kg the relative speeds are a few m/s, so no
/// collision of the run falls outside it (checked: `table_misses` = 0). Its
/// accuracy does not matter here: the records must equal its outcomes.
fn table(path: &Path) -> RuleTable {
    let (pair, law) = support::fig4_dashpot();
    let table = coarse_table(&pair, &law, (0.01, 100.0));
    edgas::rule::file::save(&table, path).unwrap();
    table
}

/// 600 spheres at φ = 0.01, geometric rule from `table`, C = 2 (600
/// collisions); `output` adds [output] lines.
fn scenario(dir: &Path, table: &Path, output: &str) -> PathBuf {
    Scenario::new(600, 0.01)
        .seed(11)
        .material(&fig4_material(1000.0))
        .rule(&format!(
            "kind = \"geometric\"\ntable = \"{}\"",
            table.display()
        ))
        .run("collisions_per_particle = 2.0\nsamples = 6")
        .output(&format!("final_state = \"final.csv\"\n{output}"))
        .write(dir)
}

fn run_json(file: &Path) -> serde_json::Value {
    let output = Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args(["run", file.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    support::ok(&output);
    serde_json::from_slice(&output.stdout).unwrap()
}

#[test]
fn a_geometric_run_logs_the_tables_outcomes_and_is_unchanged_by_its_log() {
    let dir = scratch("sampled");
    let table_path = dir.join("table.json");
    let table = table(&table_path);
    let (pair, _) = support::fig4_dashpot();

    let file = scenario(
        &dir,
        &table_path,
        "mcap = \"run.mcap\"\nframes = 5\ncollisions_sampled = 40",
    );
    let summary = run_json(&file);
    assert_eq!(summary["table_misses"], 0);
    let collisions = summary["collisions"].as_u64().unwrap();
    assert!(collisions >= 40, "{collisions} collisions");
    let log = read_log(&dir.join("out/run.mcap")).unwrap();
    assert!(log.complete);

    // As many records as requested, in time order, within the run.
    assert_eq!(log.collisions.len(), 40);
    let end = summary["simulated_time"].as_f64().unwrap();
    assert!(log.collisions.windows(2).all(|w| w[0].time <= w[1].time));
    assert!(log.collisions.iter().all(|c| (0.0..=end).contains(&c.time)));

    // Each record is the table's outcome at its own (e, v): ε_n^HS bit for
    // bit (the same lookup and the same expression g*·n0/(v √(1 − e²)),
    // and JSON keeps f64 exactly); the energy lost is
    // m v² (1 − |g*|²/v²) / 4 with the table's energy ratio. The engine sums
    // 1 − gn² − gt² in another order and uses the scenario's mass
    // (ρ 4/3 π R³, rounded independently of the pair's): allow 1e-13 of the
    // incoming energy m v²/4.
    for c in &log.collisions {
        assert_eq!(c.rule, "geometric");
        let d = table.diagnostics(c.eccentricity, c.impact_speed).unwrap();
        assert_eq!(
            c.eps_n_hs, d.eps_n_hs,
            "at e = {}, v = {}",
            c.eccentricity, c.impact_speed
        );
        let scale = 0.25 * pair.mass1 * c.impact_speed * c.impact_speed;
        let expected = scale * (1.0 - d.energy_ratio);
        assert!(
            (c.energy_lost - expected).abs() <= 1e-13 * scale,
            "{} vs {expected}",
            c.energy_lost
        );
        // A dissipative dashpot loses energy in every collision.
        assert!(c.energy_lost > 0.0);
    }

    // /stats carries the conflict counter; the last one is the summary's.
    let last = log.stats.last().unwrap();
    assert_eq!(
        last.contact_conflicts,
        Some(summary["conflicts"].as_u64().unwrap())
    );

    // The same run without a log: the same statistics and final state, bit
    // for bit (frames extrapolate positions without touching the state;
    // sampling only reads the rule's outcome).
    let bare = scratch("bare");
    let bare_summary = run_json(&scenario(&bare, &table_path, ""));
    for name in ["timeseries.csv", "final.csv"] {
        let a = std::fs::read_to_string(dir.join("out").join(name)).unwrap();
        let b = std::fs::read_to_string(bare.join("out").join(name)).unwrap();
        assert_eq!(a, b, "{name}");
    }
    for key in ["collisions", "conflicts", "energy_dissipated", "events"] {
        assert_eq!(summary[key], bare_summary[key], "{key}");
    }
}
