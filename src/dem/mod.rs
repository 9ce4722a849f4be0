//! Soft-sphere DEM through LAMMPS: the referee of the hard-sphere methods
//! (docs/dem.md).
//!
//! - [`export`]: the LAMMPS input script and data file of a scenario's gas
//!   (`edgas export lammps`): same N, box, radius, density, initial state,
//!   the scenario's `[material]` as `pair_style granular` (seed Eq. 21 as
//!   `hooke`, Eq. 24–25 as `hertz/material` with `damping viscoelastic`),
//!   smooth spheres, `limit_damping` (the contact ends at F_n = 0, Eq. 8).
//! - [`collision`]: one binary collision through LAMMPS, to check the
//!   export on one pair against the contact solver.
//! - [`run`]: `method = "dem"`: run LAMMPS, count contact onsets, and make
//!   the same time series and summary as the other methods.

pub mod collision;
pub mod export;
pub mod lammps;
pub mod run;

use crate::scenario::Scenario;
use crate::{Error, Result};

pub use crate::scenario::dem_section::{
    DEFAULT_STEPS_PER_CONTACT, DEM_KEYS, DemSettings, STEPS_PER_CONTACT_RANGE, unsupported,
};

/// How to install LAMMPS, for messages.
pub const INSTALL_HINT: &str = "install LAMMPS (Debian/Ubuntu: `apt-get install lammps`, which provides `lmp` with the GRANULAR package), or give its command in [dem] command (e.g. \"mpirun -np 2 --allow-run-as-root lmp\")";

/// [`unsupported`] as an input error naming the file and key.
pub fn check_supported(scenario: &Scenario) -> Result<()> {
    match unsupported(scenario) {
        None => Ok(()),
        Some((path, why)) => Err(Error::input(format!(
            "{}: {}: {why}",
            scenario.file,
            path.join(".")
        ))),
    }
}

/// Whether the first word of `command` is an executable file: the name
/// itself if it has a `/`, else found on PATH.
pub fn find_executable(name: &str) -> Option<std::path::PathBuf> {
    use std::os::unix::fs::PermissionsExt;
    let executable = |p: &std::path::Path| {
        p.metadata()
            .map(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
            .unwrap_or(false)
    };
    if name.contains('/') {
        let p = std::path::PathBuf::from(name);
        return executable(&p).then_some(p);
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(name))
        .find(|p| executable(p))
}

/// Bad input (exit 2) unless the LAMMPS command of `settings` can be run:
/// its first word is an executable (on PATH or as a path) and, when that
/// is `mpirun`, `mpiexec` or `srun`, so is its last word (LAMMPS itself).
pub fn check_command(settings: &DemSettings) -> Result<()> {
    let Some(first) = settings.command.first() else {
        return Err(Error::input("[dem] command is empty"));
    };
    let mut words = vec![first];
    let launcher = std::path::Path::new(first)
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| matches!(n, "mpirun" | "mpiexec" | "srun"));
    if launcher && let Some(last) = settings.command.last() {
        words.push(last);
    }
    for word in words {
        if find_executable(word).is_none() {
            return Err(Error::input(format!(
                "LAMMPS not found: `{word}` (from [dem] command = \"{}\") is not an executable on PATH; {INSTALL_HINT}",
                settings.command.join(" ")
            )));
        }
    }
    Ok(())
}
