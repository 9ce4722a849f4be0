//! `[initial]`: the initial state (a temperature, or a state file that
//! also gives N), how generated positions are placed, and whether they fit
//! the box.

use std::path::Path;

use super::document::Document;
use super::scene_section::SceneBox;
use super::{InitialState, Method, Placement, initial};
use crate::Result;

/// `initial.temperature` (J, > 0) or `initial.state` (a CSV file, relative
/// to `base`), one of the two, with N: `scene.particles` for a
/// temperature, the file's rows for a state (then `scene.particles`, if
/// given, must agree).
pub fn initial_state(doc: &Document, base: &Path) -> Result<(InitialState, usize)> {
    let temperature = doc.number(&["initial", "temperature"], |x| x > 0.0, "(0, ∞) J")?;
    let state_file = doc.string(&["initial", "state"])?;
    let particles_key = super::scene_section::particles(doc)?;
    let (initial, particles) = match (temperature, state_file) {
        (Some(_), Some(_)) => {
            return Err(doc.error(
                &["initial", "state"],
                "give either initial.temperature or initial.state, not both",
            ));
        }
        (None, None) => {
            return Err(doc.error(
                &["initial"],
                "missing key: initial.temperature (J, > 0) or initial.state (a CSV file)",
            ));
        }
        (Some(temperature), None) => {
            let n = super::required(
                doc,
                &["scene", "particles"],
                particles_key,
                "number of particles, an integer ≥ 1",
            )?;
            (InitialState::Generated { temperature }, n as usize)
        }
        (None, Some(name)) => {
            let path = base.join(&name);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                doc.error(
                    &["initial", "state"],
                    format!("cannot read {}: {e}", path.display()),
                )
            })?;
            let (positions, velocities) = crate::observe::read_state_csv(&text).map_err(|e| {
                doc.error(&["initial", "state"], format!("{}: {e}", path.display()))
            })?;
            if positions.is_empty() {
                return Err(doc.error(
                    &["initial", "state"],
                    format!("{}: no particles (allowed: ≥ 1 row)", path.display()),
                ));
            }
            if let Some(n) = particles_key
                && n as usize != positions.len()
            {
                return Err(doc.error(
                    &["scene", "particles"],
                    format!("{n} disagrees with the {} rows of {}; leave it out (N comes from the file)", positions.len(), path.display()),
                ));
            }
            let n = positions.len();
            (
                InitialState::File {
                    path,
                    positions,
                    velocities,
                },
                n,
            )
        }
    };
    Ok((initial, particles))
}

/// `initial.placement`: "lattice" (default) or "random"; only for generated
/// positions. Then, for the methods that use positions (the engine, and
/// DEM, which starts from the engine's), whether they fit: the random
/// placement's limit, the cell grid, the lattice, or a state file's
/// overlaps. `particles`, `diameter` (m) and `scene_box` as read.
pub fn placement(
    doc: &Document,
    method: Method,
    initial: &InitialState,
    particles: usize,
    diameter: f64,
    scene_box: &SceneBox,
) -> Result<Placement> {
    let (box_edge, packing_fraction, where_geometry) =
        (scene_box.edge, scene_box.packing_fraction, scene_box.key);
    let placement = match doc.string(&["initial", "placement"])?.as_deref() {
        None | Some("lattice") => Placement::Lattice,
        Some("random") => Placement::Random,
        Some(other) => {
            return Err(doc.error(
                &["initial", "placement"],
                format!("unknown placement \"{other}\"; allowed: \"lattice\", \"random\""),
            ));
        }
    };
    if doc.get(&["initial", "placement"]).is_some() && matches!(initial, InitialState::File { .. })
    {
        return Err(doc.error(
            &["initial", "placement"],
            "places generated positions; a state file has its own: leave it out",
        ));
    }
    // DEM starts from the engine's positions: the same placement checks.
    let positions_used = matches!(method, Method::EventDriven | Method::Dem);
    if positions_used
        && placement == Placement::Random
        && packing_fraction > initial::RANDOM_PLACEMENT_MAX
    {
        return Err(doc.error(
            &["initial", "placement"],
            format!(
                "\"random\" at packing fraction {packing_fraction}: allowed up to {} (random sequential addition jams at φ ≈ 0.38 and needs ever more attempts well before it); use \"lattice\"",
                initial::RANDOM_PLACEMENT_MAX
            ),
        ));
    }
    if positions_used {
        let geometry = (particles, diameter, box_edge, packing_fraction);
        check_event_driven_geometry(initial, placement, geometry).map_err(|(key, why)| {
            doc.error(
                if key == "state" {
                    &["initial", "state"]
                } else {
                    &where_geometry
                },
                why,
            )
        })?;
    }
    Ok(placement)
}

/// The event engine's placement checks: the box holds the cell grid and the
/// initial positions fit without overlap. Errors name the key they concern
/// ("state" for the state file, "geometry" otherwise).
fn check_event_driven_geometry(
    initial: &InitialState,
    placement: Placement,
    (particles, diameter, box_edge, packing_fraction): (usize, f64, f64, f64),
) -> std::result::Result<(), (&'static str, String)> {
    crate::engine::check_geometry(
        &crate::engine::SystemGeometry {
            box_edge,
            diameter,
            mass: 1.0,
        },
        particles,
    )
    .map_err(|why| ("geometry", why.to_string()))?;
    match initial {
        // Random placement: its limit is checked with its key.
        InitialState::Generated { .. } if placement == Placement::Random => {}
        InitialState::Generated { .. } => {
            initial::check_lattice(particles, diameter, box_edge, packing_fraction)
                .map_err(|why| ("geometry", why))?;
        }
        InitialState::File {
            path, positions, ..
        } => {
            initial::check_state(positions, diameter, box_edge)
                .map_err(|why| ("state", format!("{}: {why}", path.display())))?;
        }
    }
    Ok(())
}
