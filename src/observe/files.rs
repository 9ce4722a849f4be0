//! Files: atomic writes and the particle-state CSV (`x,y,z,vx,vy,vz`).

use std::path::Path;

use glam::DVec3;

/// Write `contents` to `path` through a temporary file in the same folder
/// and a rename, so that no half-written file is ever left behind.
pub fn write_atomically(path: &Path, contents: &[u8]) -> crate::Result<()> {
    let file_name = path.file_name().ok_or_else(|| {
        crate::Error::internal(format!("cannot write {}: not a file path", path.display()))
    })?;
    let temporary = path.with_file_name(format!(
        ".{}.tmp{}",
        file_name.to_string_lossy(),
        std::process::id()
    ));
    std::fs::write(&temporary, contents)
        .and_then(|_| std::fs::rename(&temporary, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&temporary);
            crate::Error::internal(format!("cannot write {}: {e}", path.display()))
        })
}

/// The state CSV text: header `x,y,z,vx,vy,vz`, one particle a row, every
/// f64 in its shortest exact representation (a read–write round trip is exact).
pub fn write_state_csv(positions: &[DVec3], velocities: &[DVec3]) -> String {
    let mut out = String::with_capacity(positions.len() * 120);
    out.push_str("x,y,z,vx,vy,vz\n");
    for (r, v) in positions.iter().zip(velocities) {
        out.push_str(&format!(
            "{},{},{},{},{},{}\n",
            r.x, r.y, r.z, v.x, v.y, v.z
        ));
    }
    out
}

/// Parse a state CSV (header `x,y,z,vx,vy,vz`, then six finite numbers a
/// row). Errors name the line (1-based) and column.
pub fn read_state_csv(text: &str) -> Result<(Vec<DVec3>, Vec<DVec3>), String> {
    let mut lines = text.lines().enumerate();
    let header_ok = lines
        .next()
        .map(|(_, h)| {
            h.split(',')
                .map(str::trim)
                .eq(["x", "y", "z", "vx", "vy", "vz"])
        })
        .unwrap_or(false);
    if !header_ok {
        return Err("line 1: the header must be `x,y,z,vx,vy,vz`".into());
    }
    let mut positions = Vec::new();
    let mut velocities = Vec::new();
    for (index, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let mut values = [0.0f64; 6];
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != 6 {
            return Err(format!(
                "line {}: expected 6 comma-separated numbers, found {}",
                index + 1,
                fields.len()
            ));
        }
        for (k, field) in fields.iter().enumerate() {
            let value: f64 = field.trim().parse().map_err(|_| {
                format!(
                    "line {}, column {}: `{}` is not a number",
                    index + 1,
                    k + 1,
                    field.trim()
                )
            })?;
            if !value.is_finite() {
                return Err(format!(
                    "line {}, column {}: `{}` is not finite",
                    index + 1,
                    k + 1,
                    field.trim()
                ));
            }
            values[k] = value;
        }
        positions.push(DVec3::new(values[0], values[1], values[2]));
        velocities.push(DVec3::new(values[3], values[4], values[5]));
    }
    Ok((positions, velocities))
}
