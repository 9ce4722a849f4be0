//! The cache of rule tables built for runs (`table = "auto"`, docs/rule-table.md).
//!
//! Folder: `$EDGAS_CACHE` if set, else `$XDG_CACHE_HOME/edgas/tables`, else
//! `$HOME/.cache/edgas/tables`. File name: `rule-<hash>.json`, the FNV-1a
//! 64-bit hash of a text naming everything that determines the table (force
//! law and its parameters, species, speed range, solver tolerance and step
//! limit, target max error, stencil order, program version, table file
//! version — a new format gets new keys, so stale files are rebuilt, not
//! misread). Written
//! atomically ([`super::file::save`]); a cached file that cannot be read or
//! does not match is rebuilt and replaced.
//!
//! Speed range a run needs ([`required_speeds`]): the relative speed of a
//! Maxwellian collision (temperature T0, mass m) has the collision-weighted
//! density ∝ x³ e^{−x²/2} in x = g/s, s = √(2 T0/m), whose tail beyond x is
//! P(x) = (1 + x²/2) e^{−x²/2}. The table reaches x_top with P(x_top) =
//! [`TAIL_FRACTION`] (x_top ≈ 5.78) and goes three decades below s (a gas
//! cooling from T0 by six decades stays inside). Both ends are rounded
//! outwards to powers of two so that nearby temperatures share a table.
//! Faster collisions fall back to the solver and are counted.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::build::{BuildOptions, BuildProgress, OnProgress, build};
use super::table::RuleTable;
use crate::material::ResolvedModel;
use crate::{Error, Result};

/// Fraction of Maxwellian collisions faster than the table's top.
pub const TAIL_FRACTION: f64 = 1e-6;
/// The table's bottom over the thermal relative speed √(2 T0/m).
pub const BOTTOM_OVER_THERMAL: f64 = 1e-3;

/// x with (1 + x²/2) e^{−x²/2} = `fraction` (0 < fraction < 1), by bisection.
pub fn tail_speed(fraction: f64) -> f64 {
    let tail = |x: f64| (1.0 + 0.5 * x * x) * (-0.5 * x * x).exp();
    let (mut lo, mut hi) = (0.0, 40.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if tail(mid) > fraction {
            lo = mid
        } else {
            hi = mid
        }
    }
    0.5 * (lo + hi)
}

/// The speed range (m/s) a table must cover for a gas at temperature T0
/// (J) of particles of mass m (kg); see the module notes.
pub fn required_speeds(temperature: f64, mass: f64) -> Result<(f64, f64)> {
    let s = (2.0 * temperature / mass).sqrt();
    if !(s.is_finite() && s > 0.0) {
        return Err(Error::input(format!(
            "the speed range of the rule needs a positive initial temperature (T0 = {} J)",
            crate::format::round3(temperature)
        )));
    }
    let top = tail_speed(TAIL_FRACTION) * s;
    let bottom = BOTTOM_OVER_THERMAL * s;
    Ok((
        2f64.powf(bottom.log2().floor()),
        2f64.powf(top.log2().ceil()),
    ))
}

/// FNV-1a, 64 bits.
fn fnv1a64(text: &str) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for byte in text.bytes() {
        hash ^= u64::from(byte);
        hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
    }
    hash
}

/// The folder of cached tables.
#[derive(Clone, Debug)]
pub struct TableCache {
    pub dir: PathBuf,
}

impl TableCache {
    /// The documented folder (see the module notes).
    pub fn from_env() -> Result<TableCache> {
        let var = |k: &str| {
            std::env::var_os(k)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from)
        };
        let dir = var("EDGAS_CACHE")
            .or_else(|| var("XDG_CACHE_HOME").map(|d| d.join("edgas").join("tables")))
            .or_else(|| var("HOME").map(|d| d.join(".cache").join("edgas").join("tables")))
            .ok_or_else(|| {
                Error::input(
                    "table = \"auto\" needs a cache folder: set EDGAS_CACHE (or XDG_CACHE_HOME or HOME)",
                )
            })?;
        Ok(TableCache { dir })
    }

    /// A cache in `dir`.
    pub fn at(dir: &Path) -> TableCache {
        TableCache {
            dir: dir.to_path_buf(),
        }
    }

    /// The build options of a table for `speeds` (m/s) at `max_error`.
    pub fn options(model: &ResolvedModel, speeds: (f64, f64), max_error: f64) -> BuildOptions {
        let mut options = BuildOptions::new(speeds.0, speeds.1);
        options.max_error = max_error;
        options.preset = model.preset.clone();
        options
    }

    /// The cache file of a table (see the module notes for the key).
    pub fn path_for(&self, model: &ResolvedModel, options: &BuildOptions) -> PathBuf {
        let key = format!(
            "edgas {} | table file version {} | law {:?} | pair {:?} {:?} {:?} {:?} | speeds {:?} {:?} | max_error {:?} | solver {:?} {} | order {} | resolution {:?}",
            env!("CARGO_PKG_VERSION"),
            super::file::VERSION,
            model.law,
            model.pair.radius1,
            model.pair.radius2,
            model.pair.density1,
            model.pair.density2,
            options.speed_min,
            options.speed_max,
            options.max_error,
            options.solver.tolerance,
            options.solver.max_steps,
            options.order,
            options.resolution,
        );
        self.dir.join(format!("rule-{:016x}.json", fnv1a64(&key)))
    }

    /// The table for `model` over `speeds` at `max_error`: from the cache,
    /// or built (told to `progress`, from [`BuildProgress::Started`] to
    /// [`BuildProgress::Finished`]) and saved. Returns the table and its
    /// file.
    pub fn table_for(
        &self,
        model: &ResolvedModel,
        speeds: (f64, f64),
        max_error: f64,
        progress: Option<OnProgress>,
    ) -> Result<(Arc<RuleTable>, PathBuf)> {
        let options = Self::options(model, speeds, max_error);
        options.validate()?;
        let path = self.path_for(model, &options);
        if let Ok(table) = super::file::load(&path)
            && table.matches(&model.pair, &model.law).is_ok()
            && table.provenance.requested_speeds == [options.speed_min, options.speed_max]
            && table.provenance.target_max_error == options.max_error
        {
            return Ok((Arc::new(table), path));
        }
        if let Some(progress) = progress {
            progress(BuildProgress::Started {
                speeds,
                cache: self.dir.clone(),
            });
        }
        let table = build(&model.pair, &model.law, &options, progress);
        if let Some(progress) = progress {
            progress(BuildProgress::Finished);
        }
        let table = table?;
        std::fs::create_dir_all(&self.dir).map_err(|e| {
            Error::input(format!(
                "table cache {}: cannot be created: {e} (set EDGAS_CACHE to a writable folder)",
                self.dir.display()
            ))
        })?;
        super::file::save(&table, &path)?;
        Ok((Arc::new(table), path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tail_speed_solves_the_tail() {
        // Reference: the closed-form tail (1 + x²/2) e^{−x²/2} of the
        // collision-weighted density x³ e^{−x²/2} / 2 (integrated by parts).
        let x = tail_speed(1e-6);
        assert!(((1.0 + 0.5 * x * x) * (-0.5 * x * x).exp() - 1e-6).abs() < 1e-15);
        assert!((5.7..5.9).contains(&x));
        let (lo, hi) = required_speeds(1.0, 2.0).unwrap();
        // s = 1 m/s: bottom 2^-10 ≤ 1e-3, top 8 ≥ 5.78.
        assert_eq!((lo, hi), (2f64.powi(-10), 8.0));
        assert!(required_speeds(0.0, 1.0).is_err());
    }
}
