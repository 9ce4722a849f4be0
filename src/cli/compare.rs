//! `edgas compare`: run a scenario once per rule and method of its
//! `[compare]` section; write each run's outputs, `compare.json`,
//! `compare.csv` and `compare.svg` (T/T0 against C, log–log); print a table.

use std::path::PathBuf;

use edgas::observe::{self, Row};
use edgas::rule::resolved::ResolvedRule;
use edgas::scenario::compare::{Variant, variants};
use edgas::scenario::compare_measure::{
    measured_cooling_per_collision, theory_cooling_per_collision,
};
use edgas::scenario::{self, Method, simulate_dsmc};
use edgas::{Error, Result};
use serde_json::{Value, json};

#[derive(clap::Args)]
pub struct CompareArgs {
    /// The scenario file with a [compare] section.
    pub file: PathBuf,
    /// Override a scenario key (applied to every run), e.g. `--set scene.particles=4000`.
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    pub set: Vec<String>,
    /// Print only {"runs": [...], "ratios": {...}} as JSON.
    #[arg(long)]
    pub json: bool,
    /// No progress and no table.
    #[arg(long)]
    pub quiet: bool,
}

struct Run {
    variant: Variant,
    rule: ResolvedRule,
}

pub fn compare(args: CompareArgs) -> Result<()> {
    // Everything is validated, and every rule resolved, before any run.
    let list = variants(&args.file, &args.set)?;
    let mut runs = Vec::new();
    for variant in list {
        let rule = scenario::resolve_rule(&variant.scenario, !args.quiet && !args.json)?;
        scenario::check_output(&variant.scenario)?;
        runs.push(Run { variant, rule });
    }
    let top = runs[0]
        .variant
        .scenario
        .output_dir
        .parent()
        .map(PathBuf::from)
        .unwrap_or_default();
    let mut records = Vec::new();
    let mut curves: Vec<(String, Vec<Row>)> = Vec::new();
    for run in &runs {
        let s = &run.variant.scenario;
        if !args.quiet && !args.json {
            eprintln!(
                "edgas compare: {} / {} ...",
                run.variant.rule_kind, run.variant.method
            );
        }
        let (rows, summary): (Vec<Row>, Value) = match s.method {
            Method::Dsmc => {
                let out = simulate_dsmc::simulate_dsmc_with_rule(s, &run.rule, &mut |_| {})?;
                simulate_dsmc::write_dsmc_outputs(s, &out)?;
                let summary: Value = serde_json::from_str(&out.summary_json())
                    .map_err(|e| Error::internal(format!("summary: {e}")))?;
                (out.series.rows, summary)
            }
            Method::EventDriven => {
                let out = scenario::simulate::simulate_with_rule(s, &run.rule, None, &mut |_| {})?;
                scenario::simulate::write_outputs(s, &out)?;
                let summary = serde_json::to_value(&out.summary)
                    .map_err(|e| Error::internal(format!("summary: {e}")))?;
                (out.series.rows, summary)
            }
        };
        let measured = measured_cooling_per_collision(&rows, s.particles);
        let t0 = rows.first().map(|r| r.temperature).unwrap_or(0.0);
        let theory = theory_cooling_per_collision(&run.rule, t0, s.mass());
        records.push(json!({
            "rule": run.variant.rule_kind,
            "rule_index": run.variant.rule_index,
            "method": run.variant.method,
            "cooling_per_collision": measured.map(|m| m.0),
            "collisions_measured": measured.map(|m| m.1),
            "theory_cooling_per_collision": theory,
            "conflict_fraction": summary.get("conflict_fraction").cloned().unwrap_or(Value::Null),
            "table_misses": summary.get("table_misses").cloned().unwrap_or(Value::Null),
            "collisions": summary.get("collisions").cloned().unwrap_or(Value::Null),
            "output_dir": s.output_dir.display().to_string(),
        }));
        curves.push((
            format!("{} / {}", run.variant.rule_kind, run.variant.method),
            rows,
        ));
    }
    let mut ratios = serde_json::Map::new();
    for method in ["dsmc", "event-driven"] {
        let find = |kind: &str| {
            records
                .iter()
                .find(|r| r["method"] == method && r["rule"] == kind)
                .and_then(|r| r["cooling_per_collision"].as_f64())
        };
        if let (Some(g), Some(c)) = (find("geometric"), find("constant")) {
            ratios.insert(format!("geometric/constant {method}"), json!(g / c));
        }
    }
    let report = json!({"runs": records, "ratios": ratios});
    let text = serde_json::to_string_pretty(&report).expect("JSON") + "\n";
    observe::write_atomically(&top.join("compare.json"), text.as_bytes())?;
    let mut csv = String::from("run,rule,method,time,collisions_per_particle,temperature\n");
    for (i, (_, rows)) in curves.iter().enumerate() {
        for r in rows {
            csv.push_str(&format!(
                "{i},{},{},{},{},{}\n",
                records[i]["rule"].as_str().unwrap_or(""),
                records[i]["method"].as_str().unwrap_or(""),
                r.time,
                r.collisions_per_particle,
                r.temperature
            ));
        }
    }
    observe::write_atomically(&top.join("compare.csv"), csv.as_bytes())?;
    let svg = super::compare_plot::plot(&curves)?;
    observe::write_atomically(&top.join("compare.svg"), svg.as_bytes())?;
    if args.json {
        print!("{text}");
    } else if !args.quiet {
        println!(
            "{:<12} {:<13} {:>14} {:>14} {:>10}",
            "rule", "method", "cooling/coll", "theory", "conflicts"
        );
        for r in &records {
            let f = |v: &Value| v.as_f64().map(|x| format!("{x:.5}")).unwrap_or("-".into());
            println!(
                "{:<12} {:<13} {:>14} {:>14} {:>10}",
                r["rule"].as_str().unwrap_or(""),
                r["method"].as_str().unwrap_or(""),
                f(&r["cooling_per_collision"]),
                f(&r["theory_cooling_per_collision"]),
                f(&r["conflict_fraction"]),
            );
        }
        for (k, v) in &ratios {
            println!("ratio {k}: {:.4}", v.as_f64().unwrap_or(f64::NAN));
        }
        println!("outputs in {}", top.display());
    }
    Ok(())
}
