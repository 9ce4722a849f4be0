//! Running a validated scenario (src/scenario/) with one method: the rule
//! made run-ready, the output folder checked, the engine
//! ([`engine`]), DSMC ([`dsmc`]) or DEM (`dem::run`, a layer above) run, and
//! the outputs and the MCAP log ([`logging`]) written. Studies
//! (src/study/) run many of these.

pub mod dsmc;
pub mod engine;
pub mod logging;
pub mod placement;

use std::path::Path;

use crate::rule::build::OnProgress;
use crate::rule::cache::TableCache;
use crate::rule::resolved::{self, ResolvedRule, RuleContext, RuleSpec};
use crate::scenario::{Scenario, prefix_input};
use crate::{Error, Result};

pub use engine::{RunOutcome, simulate};

/// Make the scenario's rule run-ready: load or build its table (the cache
/// of [`TableCache::from_env`]), tabulate ε(v_n). Bad input (a table that
/// does not match the material) is [`Error::Input`].
pub fn resolve_rule(scenario: &Scenario, progress: Option<OnProgress>) -> Result<ResolvedRule> {
    let cache = match scenario.rule {
        RuleSpec::Geometric { .. } | RuleSpec::NormalOnly { .. } => TableCache::from_env()?,
        _ => TableCache::at(Path::new(".")),
    };
    resolve_rule_with_cache(scenario, &cache, progress)
}

/// [`resolve_rule`] with an explicit table cache.
pub fn resolve_rule_with_cache(
    scenario: &Scenario,
    cache: &TableCache,
    progress: Option<OnProgress>,
) -> Result<ResolvedRule> {
    let ctx = RuleContext {
        model: scenario.material.as_ref(),
        temperature: scenario.initial_temperature(),
        mass: scenario.mass(),
        cache,
        progress,
    };
    resolved::resolve(&scenario.rule, &ctx)
        .map_err(|e| prefix_input(e, &format!("{}: rule", scenario.file)))
}

/// Check that the output folder can be created and written (and the final
/// state's folder too), leaving nothing behind but the (empty) folder.
pub fn check_output(scenario: &Scenario) -> Result<()> {
    let mut folders = vec![scenario.output_dir.clone()];
    if let Some(parent) = scenario.final_state.as_ref().and_then(|p| p.parent()) {
        folders.push(parent.to_path_buf());
    }
    if let Some(parent) = scenario.mcap.as_ref().and_then(|m| m.path.parent()) {
        folders.push(parent.to_path_buf());
    }
    for folder in folders {
        let fail = |e: std::io::Error| {
            Error::input(format!(
                "output dir {}: cannot be written: {e}",
                folder.display()
            ))
        };
        std::fs::create_dir_all(&folder).map_err(fail)?;
        let probe = folder.join(format!(".edgas-write-probe-{}", std::process::id()));
        std::fs::write(&probe, b"").map_err(fail)?;
        std::fs::remove_file(&probe).map_err(fail)?;
    }
    Ok(())
}

/// CPU seconds used by the calling thread so far.
pub fn thread_cpu_seconds() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec into the pointer given.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}
