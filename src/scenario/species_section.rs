//! `[species]`: one species of equal spheres.

use super::document::Document;
use crate::Result;

/// `species.radius` (m, > 0, required) and `species.density` (kg/m³, > 0;
/// optional here, since a `[material]` preset may give it).
pub fn species(doc: &Document) -> Result<(f64, Option<f64>)> {
    let radius = doc.number(&["species", "radius"], |x| x > 0.0, "(0, ∞) m")?;
    let radius = super::required(doc, &["species", "radius"], radius, "sphere radius, m, > 0")?;
    let density = doc.number(&["species", "density"], |x| x > 0.0, "(0, ∞) kg/m³")?;
    Ok((radius, density))
}
