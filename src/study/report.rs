//! What a study reports: per run (estimator values, cost), per
//! configuration (means with standard errors, theory, z, the ratio to the
//! first rule and to DEM), the mean T(t) curves, and the printed table. The file
//! formats are fixed (docs/studies.md): scripts depend on the names.

use serde_json::{Map, Value, json};

use super::aggregate::{Ratio, Stat, mean_se, paired_ratio, z_score};
use super::estimator::{RunEstimate, Sample, estimate};
use super::runs::RunRecord;
use super::{RunSpec, Study};
use crate::scenario::study::{describe_point, short_value};

/// Points of the common time grid of `curves.csv`.
pub const CURVE_POINTS: usize = 101;

/// One finished run with its estimate.
pub struct RunResult {
    pub record: RunRecord,
    /// None if the run's samples gave no fit (see `fit_error`).
    pub estimate: Option<RunEstimate>,
    pub fit_error: Option<String>,
}

/// A configuration's aggregates.
pub struct ConfigurationResult {
    pub index: usize,
    pub cooling_rate: Option<Stat>,
    pub zeta0: Option<Stat>,
    pub frequency_ratio: Option<Stat>,
    pub conflict_fraction: Option<Stat>,
    /// `cooling_rate` against the first rule at the same point and method.
    pub ratio: Option<Ratio>,
    /// `cooling_rate` against DEM's at the same point (paired by replica);
    /// None for DEM itself and in a study without DEM.
    pub dem_ratio: Option<Ratio>,
    pub cpu_seconds_per_replica: Option<f64>,
    /// mean over replicas of the runs' collisions per second.
    pub collisions_per_second: Option<f64>,
    pub replicas: usize,
}

/// T/T0 on a common time grid: mean and standard error over replicas.
pub struct Curve {
    pub configuration: usize,
    /// s.
    pub time: Vec<f64>,
    pub collisions_per_particle: Vec<f64>,
    pub temperature_ratio: Vec<f64>,
    pub temperature_ratio_se: Vec<f64>,
    /// T divided by the first rule's T (same point, method and replica),
    /// mean and se over replicas; None for the first rule.
    pub rule_ratio: Option<(Vec<f64>, Vec<f64>)>,
}

/// Everything a study reports.
pub struct StudyReport {
    pub runs: Vec<RunResult>,
    pub configurations: Vec<ConfigurationResult>,
    /// (configuration, replica) of runs not finished.
    pub missing: Vec<(usize, usize)>,
    pub curves: Vec<Curve>,
}

/// The first configuration with the same point and method as `c` and the
/// first rule (None if `c` is it).
fn reference_of(study: &Study, c: usize) -> Option<usize> {
    let me = &study.prepared[c].configuration;
    if me.rule_index == 0 {
        return None;
    }
    study.prepared.iter().position(|p| {
        let o = &p.configuration;
        o.point == me.point && o.method == me.method && o.rule_index == 0
    })
}

/// The DEM configuration at the point of `c` (None if `c` is DEM or the
/// study has none there).
fn dem_of(study: &Study, c: usize) -> Option<usize> {
    let me = &study.prepared[c].configuration;
    if me.method == crate::scenario::Method::Dem {
        return None;
    }
    study.prepared.iter().position(|p| {
        let o = &p.configuration;
        o.point == me.point && o.method == crate::scenario::Method::Dem
    })
}

/// Whether the study has a DEM configuration (then the table has a
/// `γ0 / DEM` column and study.svg a panel of it).
pub fn has_dem(study: &Study) -> bool {
    study
        .prepared
        .iter()
        .any(|p| p.configuration.method == crate::scenario::Method::Dem)
}

/// Build the report from the runs' records (one per spec; None = missing).
pub fn build(study: &Study, specs: &[RunSpec], records: Vec<Option<RunRecord>>) -> StudyReport {
    let mut runs = Vec::new();
    let mut missing = Vec::new();
    for (spec, record) in specs.iter().zip(records) {
        let Some(record) = record else {
            missing.push((spec.configuration, spec.replica));
            continue;
        };
        let p = &study.prepared[spec.configuration];
        let (estimate, fit_error) =
            match estimate(&record.samples, p.t_skip, p.enskog_frequency, p.temperature) {
                Ok(e) => (Some(e), None),
                Err(e) => (None, Some(e.to_string())),
            };
        runs.push(RunResult {
            record,
            estimate,
            fit_error,
        });
    }
    let replicas = study.plan.replicas;
    // Per configuration, values indexed by replica (NaN where missing), so
    // that ratios pair replicas.
    let by_replica = |c: usize, f: &dyn Fn(&RunResult) -> Option<f64>| -> Vec<f64> {
        let mut v = vec![f64::NAN; replicas];
        for r in runs.iter().filter(|r| r.record.configuration == c) {
            v[r.record.replica] = f(r).unwrap_or(f64::NAN);
        }
        v
    };
    let rate = |r: &RunResult| r.estimate.map(|e| e.cooling_rate);
    let mut configurations = Vec::new();
    for c in 0..study.prepared.len() {
        let rates = by_replica(c, &rate);
        let ratio =
            reference_of(study, c).and_then(|k| paired_ratio(&rates, &by_replica(k, &rate)));
        let dem_ratio = dem_of(study, c).and_then(|k| paired_ratio(&rates, &by_replica(k, &rate)));
        let cpu = by_replica(c, &|r| Some(r.record.cpu_seconds));
        let speed = by_replica(c, &|r| r.record.summary["collisions_per_second"].as_f64());
        configurations.push(ConfigurationResult {
            index: c,
            cooling_rate: mean_se(&rates),
            zeta0: mean_se(&by_replica(c, &|r| r.estimate.map(|e| e.zeta0))),
            frequency_ratio: mean_se(&by_replica(c, &|r| r.estimate.map(|e| e.frequency_ratio))),
            conflict_fraction: mean_se(&by_replica(c, &|r| {
                r.record.summary["conflict_fraction"].as_f64()
            })),
            ratio,
            dem_ratio,
            cpu_seconds_per_replica: mean_se(&cpu).map(|s| s.mean),
            collisions_per_second: mean_se(&speed).map(|s| s.mean),
            replicas: runs.iter().filter(|r| r.record.configuration == c).count(),
        });
    }
    let curves = curves(study, &runs);
    StudyReport {
        runs,
        configurations,
        missing,
        curves,
    }
}

/// T(t)/T0 of one run at time `t` (s), linear between samples; None past
/// its last sample.
fn temperature_ratio_at(samples: &[Sample], t: f64) -> Option<(f64, f64)> {
    let t0 = samples.first()?.temperature;
    let k = samples.partition_point(|s| s.time < t);
    if k == 0 {
        let s = samples[0];
        return (t <= s.time).then_some((s.temperature / t0, s.collisions_per_particle));
    }
    let b = samples.get(k)?;
    let a = samples[k - 1];
    let w = if b.time > a.time {
        (t - a.time) / (b.time - a.time)
    } else {
        1.0
    };
    Some((
        (a.temperature + w * (b.temperature - a.temperature)) / t0,
        a.collisions_per_particle + w * (b.collisions_per_particle - a.collisions_per_particle),
    ))
}

/// The mean curves: per (point, method), a grid of [`CURVE_POINTS`] times
/// from 0 to the earliest end among all its runs, so that every rule's
/// curve there shares it (for the ratios).
fn curves(study: &Study, runs: &[RunResult]) -> Vec<Curve> {
    let group = |c: usize| {
        let cfg = &study.prepared[c].configuration;
        (cfg.point, cfg.method)
    };
    let mut out = Vec::new();
    for c in 0..study.prepared.len() {
        let end = runs
            .iter()
            .filter(|r| group(r.record.configuration) == group(c))
            .filter_map(|r| r.record.samples.last().map(|s| s.time))
            .fold(f64::INFINITY, f64::min);
        let mine: Vec<&RunResult> = runs
            .iter()
            .filter(|r| r.record.configuration == c)
            .collect();
        if mine.is_empty() || !(end.is_finite() && end > 0.0) {
            continue;
        }
        let time: Vec<f64> = (0..CURVE_POINTS)
            .map(|k| end * k as f64 / (CURVE_POINTS - 1) as f64)
            .collect();
        let reference = reference_of(study, c);
        let (mut ratio, mut ratio_se, mut cs, mut mean, mut se) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for &t in &time {
            let at: Vec<(f64, f64)> = mine
                .iter()
                .filter_map(|r| temperature_ratio_at(&r.record.samples, t))
                .collect();
            let s = mean_se(&at.iter().map(|p| p.0).collect::<Vec<_>>());
            let cm = mean_se(&at.iter().map(|p| p.1).collect::<Vec<_>>());
            mean.push(s.map_or(f64::NAN, |s| s.mean));
            se.push(s.map_or(f64::NAN, |s| s.se));
            cs.push(cm.map_or(f64::NAN, |s| s.mean));
            if let Some(k) = reference {
                let per_replica: Vec<f64> = mine
                    .iter()
                    .filter_map(|r| {
                        let other = runs.iter().find(|o| {
                            o.record.configuration == k && o.record.replica == r.record.replica
                        })?;
                        let a = temperature_ratio_at(&r.record.samples, t)?.0;
                        let b = temperature_ratio_at(&other.record.samples, t)?.0;
                        Some(a / b)
                    })
                    .collect();
                let s = mean_se(&per_replica);
                ratio.push(s.map_or(f64::NAN, |s| s.mean));
                ratio_se.push(s.map_or(f64::NAN, |s| s.se));
            }
        }
        out.push(Curve {
            configuration: c,
            time,
            collisions_per_particle: cs,
            temperature_ratio: mean,
            temperature_ratio_se: se,
            rule_ratio: reference.map(|_| (ratio, ratio_se)),
        });
    }
    out
}

/// A float for JSON: null when not finite.
fn number(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

fn stat_json(s: &Option<Stat>) -> Value {
    match s {
        Some(s) => json!({"mean": number(s.mean), "se": number(s.se), "n": s.n}),
        None => Value::Null,
    }
}

/// A grid point as JSON: key path → value.
fn point_json(study: &Study, point: usize) -> Value {
    let mut map = Map::new();
    for (key, value) in &study.plan.points[point].values {
        map.insert(
            key.clone(),
            serde_json::to_value(value).unwrap_or(Value::Null),
        );
    }
    Value::Object(map)
}

impl StudyReport {
    /// `study.json` (docs/studies.md, "Fixed names").
    pub fn to_json(&self, study: &Study) -> Value {
        let runs: Vec<Value> = self
            .runs
            .iter()
            .map(|r| {
                let rec = &r.record;
                let p = &study.prepared[rec.configuration];
                let cfg = &p.configuration;
                let s = &rec.summary;
                let mut entry = json!({
                    "configuration": rec.configuration,
                    "replica": rec.replica,
                    "seed": rec.seed,
                    "rule": cfg.rule_kind,
                    "method": cfg.method.name(),
                    "point": point_json(study, cfg.point),
                    "zeta0": r.estimate.map_or(Value::Null, |e| number(e.zeta0)),
                    "cooling_rate": r.estimate.map_or(Value::Null, |e| number(e.cooling_rate)),
                    "frequency_ratio": r.estimate.map_or(Value::Null, |e| number(e.frequency_ratio)),
                    "fit": r.estimate.map_or_else(
                        || json!({"error": r.fit_error}),
                        |e| json!({
                            "samples": e.samples,
                            "window": [e.window[0], e.window[1]],
                            "cooling_rate_se": number(e.cooling_rate_fit_se),
                            "zeta0_se": number(e.zeta0_fit_se),
                        }),
                    ),
                    "wall_seconds": number(rec.wall_seconds),
                    "cpu_seconds": number(rec.cpu_seconds),
                    "collisions": s["collisions"],
                    "collisions_per_second": s["collisions_per_second"],
                    "stop_reason": s["stop_reason"],
                    "folder": study.plan.dir.join("runs").join(cfg.folder()).join(format!("replica-{}", rec.replica)).display().to_string(),
                });
                for key in ["conflict_fraction", "table_misses"] {
                    if !s[key].is_null() {
                        entry[key] = s[key].clone();
                    }
                }
                entry
            })
            .collect();
        let configurations: Vec<Value> = self
            .configurations
            .iter()
            .map(|c| {
                let p = &study.prepared[c.index];
                let cfg = &p.configuration;
                let theory = p.theory_zeta.unwrap_or(f64::NAN);
                let theory_rate = p.theory_rate().unwrap_or(f64::NAN);
                let mut entry = json!({
                    "configuration": c.index,
                    "rule": cfg.rule_kind,
                    "rule_index": cfg.rule_index,
                    "method": cfg.method.name(),
                    "point": point_json(study, cfg.point),
                    "point_index": cfg.point,
                    "replicas": c.replicas,
                    "cooling_rate": stat_json(&c.cooling_rate),
                    "zeta0": stat_json(&c.zeta0),
                    "frequency_ratio": stat_json(&c.frequency_ratio),
                    "theory": number(theory),
                    "theory_rate": number(theory_rate),
                    "z": c.zeta0.as_ref().and_then(|s| z_score(s, theory)).map_or(Value::Null, number),
                    "z_rate": c.cooling_rate.as_ref().and_then(|s| z_score(s, theory_rate)).map_or(Value::Null, number),
                    "cpu_seconds_per_replica": c.cpu_seconds_per_replica.map_or(Value::Null, number),
                    "collisions_per_second": c.collisions_per_second.map_or(Value::Null, number),
                    "initial_temperature": number(p.temperature),
                    "enskog_frequency": number(p.enskog_frequency),
                    "contact_time": p.contact_time.map_or(Value::Null, number),
                    "t_skip": number(p.t_skip),
                    "samples": p.samples,
                });
                if let Some(r) = c.ratio {
                    entry["ratio"] = json!({"value": number(r.value), "se": number(r.se)});
                }
                if let Some(r) = c.dem_ratio {
                    entry["dem_ratio"] = json!({"value": number(r.value), "se": number(r.se)});
                }
                if let Some(s) = &c.conflict_fraction {
                    entry["conflict_fraction"] = stat_json(&Some(*s));
                }
                entry
            })
            .collect();
        let grid: Map<String, Value> = study
            .plan
            .grid
            .iter()
            .map(|a| {
                (
                    a.key.clone(),
                    serde_json::to_value(&a.values).unwrap_or(Value::Null),
                )
            })
            .collect();
        json!({
            "edgas_version": env!("CARGO_PKG_VERSION"),
            "study": {
                // a frozen copy (`--slurm`) reports the file it was made from
                "file": study.plan.slurm.source.as_ref().map_or(study.plan.file.clone(), |s| s.display().to_string()),
                "replicas": study.plan.replicas,
                "seed": study.plan.seed,
                "fit": {"skip_contact_times": study.plan.skip_contact_times},
                "grid": grid,
            },
            "complete": self.missing.is_empty(),
            "missing": self.missing.iter().map(|(c, r)| json!({"configuration": c, "replica": r})).collect::<Vec<_>>(),
            "runs": runs,
            "configurations": configurations,
        })
    }

    /// `study.csv`: one row per run, tidy (one column per grid key).
    pub fn runs_csv(&self, study: &Study) -> String {
        let keys: Vec<&str> = study.plan.grid.iter().map(|a| a.key.as_str()).collect();
        let mut out = String::from("configuration,replica,seed,rule,method");
        for k in &keys {
            out.push(',');
            out.push_str(k);
        }
        out.push_str(",cooling_rate,zeta0,frequency_ratio,collisions,conflict_fraction,wall_seconds,cpu_seconds,collisions_per_second\n");
        let f = |v: Option<f64>| {
            v.filter(|x| x.is_finite())
                .map_or(String::new(), |x| x.to_string())
        };
        for r in &self.runs {
            let rec = &r.record;
            let cfg = &study.prepared[rec.configuration].configuration;
            out.push_str(&format!(
                "{},{},{},{},{}",
                rec.configuration,
                rec.replica,
                rec.seed,
                cfg.rule_kind,
                cfg.method.name()
            ));
            for (_, value) in &study.plan.points[cfg.point].values {
                out.push(',');
                out.push_str(&csv_field(&short_value(value)));
            }
            out.push_str(&format!(
                ",{},{},{},{},{},{},{},{}\n",
                f(r.estimate.map(|e| e.cooling_rate)),
                f(r.estimate.map(|e| e.zeta0)),
                f(r.estimate.map(|e| e.frequency_ratio)),
                rec.summary["collisions"]
                    .as_u64()
                    .map_or(String::new(), |c| c.to_string()),
                f(rec.summary["conflict_fraction"].as_f64()),
                f(Some(rec.wall_seconds)),
                f(Some(rec.cpu_seconds)),
                f(rec.summary["collisions_per_second"].as_f64()),
            ));
        }
        out
    }

    /// `curves.csv`: T/T0 against t (and the mean C) per configuration,
    /// mean and se over replicas, with the ratio to the first rule.
    pub fn curves_csv(&self, study: &Study) -> String {
        let mut out = String::from(
            "configuration,rule,method,point,time,collisions_per_particle,temperature_ratio,temperature_ratio_se,rule_ratio,rule_ratio_se\n",
        );
        let f = |x: f64| {
            if x.is_finite() {
                x.to_string()
            } else {
                String::new()
            }
        };
        for c in &self.curves {
            let cfg = &study.prepared[c.configuration].configuration;
            let point = csv_field(&describe_point(&study.plan.points[cfg.point]));
            for k in 0..c.time.len() {
                let (ratio, ratio_se) = c
                    .rule_ratio
                    .as_ref()
                    .map_or((f64::NAN, f64::NAN), |(m, s)| (m[k], s[k]));
                out.push_str(&format!(
                    "{},{},{},{},{},{},{},{},{},{}\n",
                    c.configuration,
                    cfg.rule_kind,
                    cfg.method.name(),
                    point,
                    f(c.time[k]),
                    f(c.collisions_per_particle[k]),
                    f(c.temperature_ratio[k]),
                    f(c.temperature_ratio_se[k]),
                    f(ratio),
                    f(ratio_se)
                ));
            }
        }
        out
    }

    /// The printed Markdown table: estimates and theory, error and cost
    /// side by side; with a `γ0 / DEM` column after `γ0 / first rule` when
    /// the study runs DEM.
    pub fn table(&self, study: &Study) -> String {
        let dem = has_dem(study);
        let mut out = if dem {
            String::from(
                "| point | rule | method | γ0 (1/s) | theory γ | z | ζ0 | theory ζ | z | γ0 / first rule | γ0 / DEM | ν/ν_E | conflicts | CPU s/replica | collisions/s |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
            )
        } else {
            String::from(
                "| point | rule | method | γ0 (1/s) | theory γ | z | ζ0 | theory ζ | z | γ0 / first rule | ν/ν_E | conflicts | CPU s/replica | collisions/s |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
            )
        };
        for c in &self.configurations {
            let p = &study.prepared[c.index];
            let cfg = &p.configuration;
            let theory = p.theory_zeta.unwrap_or(f64::NAN);
            let theory_rate = p.theory_rate().unwrap_or(f64::NAN);
            let stat = |s: &Option<Stat>| s.map_or("–".to_string(), |s| plus_minus(s.mean, s.se));
            let z = |s: &Option<Stat>, t: f64| {
                s.as_ref()
                    .and_then(|s| z_score(s, t))
                    .map_or("–".to_string(), |z| format!("{z:.1}"))
            };
            let ratio =
                |r: &Option<Ratio>| r.map_or("–".to_string(), |r| plus_minus(r.value, r.se));
            let dem_column = if dem {
                format!(" {} |", ratio(&c.dem_ratio))
            } else {
                String::new()
            };
            out.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |{dem_column} {} | {} | {} | {} |\n",
                describe_point(&study.plan.points[cfg.point]),
                rule_label(study, c.index),
                cfg.method.name(),
                stat(&c.cooling_rate),
                sig(theory_rate, 4),
                z(&c.cooling_rate, theory_rate),
                stat(&c.zeta0),
                sig(theory, 4),
                z(&c.zeta0, theory),
                ratio(&c.ratio),
                stat(&c.frequency_ratio),
                c.conflict_fraction
                    .map_or("–".to_string(), |s| format!("{:.2}%", 100.0 * s.mean)),
                c.cpu_seconds_per_replica
                    .map_or("–".to_string(), |x| sig(x, 3)),
                c.collisions_per_second
                    .map_or("–".to_string(), |x| format!("{x:.2e}")),
            ));
        }
        out
    }
}

/// A rule as the table names it: its kind, with its restitution when it
/// is a constant rule (`constant (ε = 0.1705)`).
pub fn rule_label(study: &Study, c: usize) -> String {
    let p = &study.prepared[c];
    if p.configuration.method == crate::scenario::Method::Dem {
        return "material (DEM)".to_string();
    }
    match &p.rule {
        crate::rule::resolved::ResolvedRule::Constant { restitution, .. } => {
            format!("constant (ε = {})", sig(*restitution, 4))
        }
        _ => p.configuration.rule_kind.clone(),
    }
}

/// A CSV field, quoted if it holds a comma or a quote.
fn csv_field(s: &str) -> String {
    if s.contains(',') || s.contains('"') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `x` to `digits` significant digits ("–" when not finite).
pub fn sig(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return "–".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let magnitude = x.abs().log10().floor() as i32;
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

/// `mean ± se` with the se to two significant digits and the mean to the
/// same decimal place; the mean alone (4 digits) without a finite se.
pub fn plus_minus(mean: f64, se: f64) -> String {
    if !mean.is_finite() {
        return "–".into();
    }
    if !(se.is_finite() && se > 0.0) {
        return sig(mean, 4);
    }
    let decimals = (1 - se.log10().floor() as i32).max(0) as usize;
    format!("{mean:.decimals$} ± {se:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_to_their_error() {
        assert_eq!(plus_minus(2.71234, 0.0123), "2.712 ± 0.012");
        assert_eq!(plus_minus(0.27591, 0.0042), "0.2759 ± 0.0042");
        assert_eq!(plus_minus(1234.5, 56.0), "1234 ± 56");
        assert_eq!(plus_minus(0.5, f64::NAN), "0.5000");
        assert_eq!(sig(0.29661, 4), "0.2966");
    }

    #[test]
    fn a_run_is_interpolated_between_its_samples() {
        let s = |time: f64, temperature: f64| Sample {
            time,
            collisions_per_particle: time,
            temperature,
        };
        let samples = [s(0.0, 2.0), s(1.0, 1.0), s(2.0, 0.5)];
        assert_eq!(temperature_ratio_at(&samples, 0.0), Some((1.0, 0.0)));
        assert_eq!(temperature_ratio_at(&samples, 0.5), Some((0.75, 0.5)));
        assert_eq!(temperature_ratio_at(&samples, 2.0), Some((0.25, 2.0)));
        assert_eq!(temperature_ratio_at(&samples, 2.5), None);
    }
}
