//! Whether an initial state fits its box: the lattice placement's limit,
//! the random placement's, and the checks of a state read from a file.
//! The placements themselves are made by `run::placement`.

use glam::DVec3;

use crate::engine::cells::CellGrid;

/// Relative tolerance on contact distance when checking a state for
/// overlaps: pairs closer than σ (1 − 1e-9) are refused. A state written by
/// a run can hold pairs at contact up to rounding; they must read back.
pub const OVERLAP_TOLERANCE: f64 = 1e-9;

/// FCC unit cells per axis for `particles` sites (4 sites per unit cell).
pub(crate) fn fcc_cells(particles: usize) -> usize {
    let mut m = ((particles as f64 / 4.0).cbrt().ceil() as usize).max(1);
    while 4 * m * m * m < particles {
        m += 1;
    }
    m
}

/// Largest packing fraction the FCC placement reaches with `particles`
/// particles: nearest-neighbour distance a/√2 = σ on m³ unit cells.
pub fn max_lattice_packing_fraction(particles: usize) -> f64 {
    let m = fcc_cells(particles) as f64;
    particles as f64 * std::f64::consts::PI / (6.0 * (m * std::f64::consts::SQRT_2).powi(3))
}

/// Whether `particles` spheres of diameter `sigma` fit on the FCC lattice in
/// a cube of edge `box_edge` without overlap.
/// `packing_fraction` is only quoted in the message.
pub fn check_lattice(
    particles: usize,
    sigma: f64,
    box_edge: f64,
    packing_fraction: f64,
) -> Result<(), String> {
    let m = fcc_cells(particles) as f64;
    if box_edge / m / std::f64::consts::SQRT_2 < sigma * (1.0 + 1e-12) {
        return Err(format!(
            "packing fraction {packing_fraction} cannot be reached by the lattice placement of {particles} particles (allowed up to {:.6}; or give initial.state)",
            max_lattice_packing_fraction(particles) / (1.0 + 1e-12f64).powi(3),
        ));
    }
    Ok(())
}

/// Highest packing fraction for `placement = "random"`: random sequential
/// addition of spheres jams at φ ≈ 0.38 (Torquato et al., PRE 74, 061308
/// (2006): 0.3841), and the attempts per placed sphere grow steeply well
/// before; at 0.25 the last spheres need O(10–100) attempts.
pub const RANDOM_PLACEMENT_MAX: f64 = 0.25;

/// Check a state read from a file: positions in `[0, L)³`, no pair closer
/// than σ (1 − [`OVERLAP_TOLERANCE`]) (periodic images included).
pub fn check_state(positions: &[DVec3], sigma: f64, box_edge: f64) -> Result<(), String> {
    for (i, r) in positions.iter().enumerate() {
        for k in 0..3 {
            if !(r[k] >= 0.0 && r[k] < box_edge) {
                let (value, edge) = crate::format::distinct(r[k], box_edge);
                return Err(format!(
                    "particle {} (row {}) is outside the box: {} = {value} (allowed [0, {edge}))",
                    i,
                    i + 2,
                    ["x", "y", "z"][k],
                ));
            }
        }
    }
    let Some(per_axis) = CellGrid::cells_per_axis(box_edge, sigma, positions.len()) else {
        let (edge, _) = crate::format::distinct(box_edge, 3.0 * sigma);
        return Err(format!("the box edge {edge} m is less than 3 diameters"));
    };
    let mut grid = CellGrid::new(box_edge, per_axis);
    let cells: Vec<u32> = positions.iter().map(|r| grid.cell_of(*r)).collect();
    let mut next = vec![u32::MAX; positions.len()];
    for (i, &c) in cells.iter().enumerate() {
        let slot = grid.slot(c);
        next[i] = grid.head(slot);
        grid.set_head(slot, i as u32);
    }
    let limit = sigma * (1.0 - OVERLAP_TOLERANCE);
    let mut overlap = None;
    for (i, &c) in cells.iter().enumerate() {
        grid.for_neighbourhood(c, |slot, shift| {
            let mut k = grid.head(slot);
            while k != u32::MAX {
                let m = k as usize;
                if m > i && overlap.is_none() {
                    let d = (positions[m] + shift - positions[i]).length();
                    if d < limit {
                        overlap = Some((m, d));
                    }
                }
                k = next[m];
            }
        });
        if let Some((m, d)) = overlap {
            let (d, sigma) = crate::format::distinct(d, sigma);
            return Err(format!(
                "particles {i} and {m} (rows {} and {}) overlap: distance {d} m < diameter {sigma} m",
                i + 2,
                m + 2
            ));
        }
    }
    Ok(())
}
