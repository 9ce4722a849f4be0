//! Helpers shared by the integration tests (`mod support;`): running the
//! binary, a fresh scratch folder, and the seed paper's Fig. 4 dashpot.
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
