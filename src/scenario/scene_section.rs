//! `[scene]`: the method (`kind`), the seed, and the box (`packing_fraction`
//! or `box`, given N and σ).

use super::Method;
use super::document::Document;
use crate::Result;
use crate::theory::gas;

/// `scene.kind`: "event-driven", "dsmc" or "dem" (required).
pub fn method(doc: &Document) -> Result<Method> {
    let kind = super::required(
        doc,
        &["scene", "kind"],
        doc.string(&["scene", "kind"])?,
        "\"event-driven\"",
    )?;
    match kind.as_str() {
        "event-driven" => Ok(Method::EventDriven),
        "dsmc" => Ok(Method::Dsmc),
        "dem" => Ok(Method::Dem),
        _ => Err(doc.error(
            &["scene", "kind"],
            format!("unknown scene kind \"{kind}\"; allowed: \"event-driven\", \"dsmc\", \"dem\""),
        )),
    }
}

/// `scene.seed`: an integer in [0, 2⁶³), default 1.
pub fn seed(doc: &Document) -> Result<u64> {
    Ok(doc.integer(&["scene", "seed"], 0, i64::MAX)?.unwrap_or(1) as u64)
}

/// `scene.particles` if given: an integer in [1, [`super::MAX_PARTICLES`]].
pub fn particles(doc: &Document) -> Result<Option<i64>> {
    doc.integer(&["scene", "particles"], 1, super::MAX_PARTICLES)
}

/// The periodic cube of a scene.
pub struct SceneBox {
    /// edge L, m.
    pub edge: f64,
    /// φ = N π σ³ / (6 L³).
    pub packing_fraction: f64,
    /// the key that gave it, for messages about the geometry.
    pub key: [&'static str; 2],
}

/// `scene.packing_fraction` in (0, 0.74) or `scene.box` (m, > 0), one of
/// the two, for `particles` spheres of diameter `diameter` (m); the packing
/// fraction below close packing.
pub fn scene_box(doc: &Document, particles: usize, diameter: f64) -> Result<SceneBox> {
    let phi_key = doc.number(
        &["scene", "packing_fraction"],
        |x| x > 0.0 && x < 0.7405,
        "(0, 0.74)",
    )?;
    let box_key = doc.number(&["scene", "box"], |x| x > 0.0, "(0, ∞) m")?;
    let (edge, packing_fraction) = match (phi_key, box_key) {
        (Some(_), Some(_)) => {
            return Err(doc.error(
                &["scene", "box"],
                "give either scene.box or scene.packing_fraction, not both",
            ));
        }
        (None, None) => {
            return Err(doc.error(
                &["scene"],
                "missing key: scene.packing_fraction (0, 0.74) or scene.box (m, > 0)",
            ));
        }
        (Some(phi), None) => {
            let volume = particles as f64 * std::f64::consts::PI * diameter.powi(3) / 6.0 / phi;
            (volume.cbrt(), phi)
        }
        (None, Some(edge)) => (edge, gas::packing_fraction(particles, diameter, edge)),
    };
    let key = if box_key.is_some() {
        ["scene", "box"]
    } else {
        ["scene", "packing_fraction"]
    };
    if packing_fraction >= 0.7405 {
        return Err(doc.error(
            &key,
            format!(
                "packing fraction {packing_fraction} exceeds close packing (allowed below 0.7405)"
            ),
        ));
    }
    Ok(SceneBox {
        edge,
        packing_fraction,
        key,
    })
}
