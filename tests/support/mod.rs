//! Helpers shared by the integration tests (`mod support;`): running the
//! binary, a fresh scratch folder, the seed paper's Fig. 4 dashpot, and a
//! study report's JSON without its wall-clock keys.
//! Each test file uses only some of them.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use edgas::contact::{NormalLaw, Pair};

/// Run the `edgas` binary with `args` and wait for it.
pub fn edgas(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_edgas"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// An empty folder `group/name` under the tests' temporary directory
/// (removed first if a previous run left it).
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The seed's dissipative linear dashpot (Fig. 4: k = 1.5e5 N/m,
/// γ = 1000 kg/s) for equal spheres of R = 0.1 m, ρ = 1140 kg/m³.
pub fn fig4_dashpot() -> (Pair, NormalLaw) {
    (
        Pair::equal(0.1, 1140.0).unwrap(),
        NormalLaw::linear_dashpot(1.5e5, 1000.0).unwrap(),
    )
}

/// Assert that both axes of the figure `svg` (named `what` in messages)
/// carry at least three round, distinct, evenly spaced tick labels, read
/// back by [`edgas::report::svg_text`].
pub fn assert_round_ticks(svg: &str, what: &str) {
    use edgas::report::svg_text::{round_axis_problem, tick_labels};
    let (x, y) = tick_labels(svg);
    assert_eq!(round_axis_problem(&x, true), None, "{what}: x axis");
    assert_eq!(round_axis_problem(&y, true), None, "{what}: y axis");
}

/// A study's JSON text (study.json, summary.json, run.json) with the
/// wall-clock keys removed, recursively, and the output `folder` (which
/// names the scratch folder) replaced by `DIR`: what two studies of the
/// same file must agree on bit for bit.
pub fn without_clock(text: &str, folder: &Path) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(map) => {
                for key in [
                    "wall_seconds",
                    "cpu_seconds",
                    "collisions_per_second",
                    "cpu_seconds_per_replica",
                ] {
                    map.remove(key);
                }
                map.values_mut().for_each(strip);
            }
            serde_json::Value::Array(items) => items.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v: serde_json::Value =
        serde_json::from_str(&text.replace(&folder.display().to_string(), "DIR")).unwrap();
    strip(&mut v);
    v
}
