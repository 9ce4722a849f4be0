//! `[output]`: the output folder, the final state file and the MCAP
//! trajectory log, and which of them each method can write.

use std::path::{Path, PathBuf};

use super::document::Document;
use super::{DEFAULT_FRAMES, MAX_COLLISIONS_SAMPLED, MAX_FRAMES, McapOutput, Method};
use crate::Result;

/// What a run writes besides timeseries.csv and summary.json.
pub struct Outputs {
    /// `output.dir` (required, not empty).
    pub dir: PathBuf,
    /// `output.dir` / `output.final_state`, if given (not DSMC, not DEM).
    pub final_state: Option<PathBuf>,
    /// `output.mcap` and its keys, if given (not DSMC, not DEM).
    pub mcap: Option<McapOutput>,
}

/// Read `[output]` for a scene of `method`.
pub fn output(doc: &Document, method: Method) -> Result<Outputs> {
    let dir = super::required(
        doc,
        &["output", "dir"],
        doc.string(&["output", "dir"])?,
        "output folder",
    )?;
    if dir.trim().is_empty() {
        return Err(doc.error(&["output", "dir"], "must not be empty"));
    }
    let output_dir = PathBuf::from(dir);
    let final_state = doc.string(&["output", "final_state"])?.map(|name| {
        if name.trim().is_empty() {
            Err(doc.error(&["output", "final_state"], "must not be empty"))
        } else {
            Ok(output_dir.join(name))
        }
    });
    let final_state = final_state.transpose()?;
    let mcap = mcap_output(doc, &output_dir)?;

    if method == Method::Dsmc && final_state.is_some() {
        return Err(doc.error(
            &["output", "final_state"],
            "a DSMC scene has no positions, so no state file can be written; leave it out",
        ));
    }
    if method == Method::Dsmc && mcap.is_some() {
        return Err(doc.error(
            &["output", "mcap"],
            "a DSMC scene has no positions, so no trajectory log can be written; leave it out",
        ));
    }
    if method == Method::Dem {
        for (key, given) in [
            ("final_state", final_state.is_some()),
            ("mcap", mcap.is_some()),
        ] {
            if given {
                return Err(doc.error(
                    &["output", key],
                    "a DEM scene writes timeseries.csv and summary.json only (its LAMMPS input is kept in the output folder); leave it out, or use `edgas export lammps` and LAMMPS's own dumps",
                ));
            }
        }
    }
    Ok(Outputs {
        dir: output_dir,
        final_state,
        mcap,
    })
}

/// The MCAP log keys of `[output]`; `frames`, `topics` and
/// `collisions_sampled` are refused without `mcap`.
fn mcap_output(doc: &Document, output_dir: &Path) -> Result<Option<McapOutput>> {
    let frames = doc.integer(&["output", "frames"], 2, MAX_FRAMES)?;
    let sampled = doc.integer(&["output", "collisions_sampled"], 0, MAX_COLLISIONS_SAMPLED)?;
    let topics = match doc.get(&["output", "topics"]) {
        None => None,
        Some(toml::Value::Array(items)) => {
            let mut names = Vec::with_capacity(items.len());
            for item in items {
                let Some(name) = item.as_str() else {
                    return Err(doc.error(
                        &["output", "topics"],
                        "expected an array of topic names; allowed: \"/spheres\", \"/box\", \"/stats\", \"/collisions\"",
                    ));
                };
                names.push(name.to_string());
            }
            let set = crate::observe::mcap_log::TopicSet::parse(&names)
                .map_err(|e| doc.error(&["output", "topics"], e))?;
            Some(set)
        }
        Some(_) => {
            return Err(doc.error(
                &["output", "topics"],
                "expected an array of topic names, e.g. [\"/spheres\", \"/stats\"]",
            ));
        }
    };
    let Some(name) = doc.string(&["output", "mcap"])? else {
        for (key, given) in [
            ("frames", frames.is_some()),
            ("topics", topics.is_some()),
            ("collisions_sampled", sampled.is_some()),
        ] {
            if given {
                return Err(doc.error(
                    &["output", key],
                    "only with output.mcap (the log file name); add output.mcap or remove this key",
                ));
            }
        }
        return Ok(None);
    };
    if name.trim().is_empty() {
        return Err(doc.error(&["output", "mcap"], "must not be empty"));
    }
    Ok(Some(McapOutput {
        path: output_dir.join(name),
        frames: frames.unwrap_or(DEFAULT_FRAMES) as usize,
        topics: topics.unwrap_or_default(),
        collisions_sampled: sampled.unwrap_or(0) as usize,
    }))
}
