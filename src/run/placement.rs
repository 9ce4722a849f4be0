//! Initial states: positions on random FCC lattice sites or by random
//! sequential addition, and Maxwellian velocities. Their limits are
//! checked with the scenario (`scenario::initial`).

use glam::DVec3;
use rand::{Rng, RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

use crate::engine::SystemGeometry;
use crate::engine::cells::CellGrid;
use crate::scenario::initial::fcc_cells;

/// Positions by random sequential addition: uniform points in [0, L)³,
/// each kept if no kept one is closer than σ (1 + 1e-9) (periodic images
/// included), then sorted by cell of the engine's grid. Err if it takes
/// more than 10⁴ attempts per particle (far beyond what
/// [`crate::scenario::initial::RANDOM_PLACEMENT_MAX`] needs).
pub fn random_positions<G: Rng>(
    particles: usize,
    sigma: f64,
    box_edge: f64,
    rng: &mut G,
) -> Result<Vec<DVec3>, String> {
    // A grid of cells no smaller than σ, at most ~N cells.
    let per_axis = ((box_edge / sigma).floor() as usize)
        .min((particles as f64).cbrt().ceil() as usize + 1)
        .max(1);
    let cell = box_edge / per_axis as f64;
    let cell_of = |x: f64| ((x / cell) as usize).min(per_axis - 1);
    let mut head = vec![u32::MAX; per_axis * per_axis * per_axis];
    let mut next: Vec<u32> = Vec::with_capacity(particles);
    let mut kept: Vec<DVec3> = Vec::with_capacity(particles);
    let min_sq = (sigma * (1.0 + 1e-9)).powi(2);
    // Differences of two coordinates in [0, L) to the nearest image: one
    // compare each way (no division; the candidates are a few cells apart
    // or across the boundary).
    let half = 0.5 * box_edge;
    let wrap = |d: f64| {
        if d > half {
            d - box_edge
        } else if d < -half {
            d + box_edge
        } else {
            d
        }
    };
    // The cells around cell c along an axis, wrapped (no modulo per
    // candidate: the neighbours of every cell index are tabled).
    let around: Vec<[usize; 3]> = (0..per_axis)
        .map(|c| {
            if per_axis < 3 {
                [0, 1.min(per_axis - 1), 2.min(per_axis - 1)]
            } else {
                [(c + per_axis - 1) % per_axis, c, (c + 1) % per_axis]
            }
        })
        .collect();
    // With fewer than 3 cells per axis, each cell once.
    let span = per_axis.min(3);
    let limit = 10_000u64 * particles as u64 + 1_000;
    let mut attempts = 0u64;
    while kept.len() < particles {
        attempts += 1;
        if attempts > limit {
            return Err(format!(
                "random placement of {particles} particles failed after {limit} attempts"
            ));
        }
        let r = DVec3::new(
            rng.random::<f64>() * box_edge,
            rng.random::<f64>() * box_edge,
            rng.random::<f64>() * box_edge,
        );
        if r.x >= box_edge || r.y >= box_edge || r.z >= box_edge {
            continue;
        }
        let c = [cell_of(r.x), cell_of(r.y), cell_of(r.z)];
        // Only the neighbour cells a sphere within σ can lie in: the lower
        // one along an axis when r is within σ of the cell's lower face,
        // the upper one when within σ of its upper face (cells ≥ σ).
        let reach = |x: f64, c: usize| -> std::ops::Range<usize> {
            if span < 3 {
                return 0..span;
            }
            let local = x - c as f64 * cell;
            let lo = if local < sigma { 0 } else { 1 };
            let hi = if local > cell - sigma { 3 } else { 2 };
            lo..hi
        };
        let (rx, ry, rz) = (reach(r.x, c[0]), reach(r.y, c[1]), reach(r.z, c[2]));
        let (ax, ay, az) = (around[c[0]], around[c[1]], around[c[2]]);
        let mut free = true;
        'cells: for &z in &az[rz] {
            for &y in &ay[ry.clone()] {
                let row = (z * per_axis + y) * per_axis;
                for &x in &ax[rx.clone()] {
                    let mut k = head[row + x];
                    while k != u32::MAX {
                        let d = kept[k as usize] - r;
                        let d = DVec3::new(wrap(d.x), wrap(d.y), wrap(d.z));
                        if d.length_squared() < min_sq {
                            free = false;
                            break 'cells;
                        }
                        k = next[k as usize];
                    }
                }
            }
        }
        if free {
            let slot = (c[2] * per_axis + c[1]) * per_axis + c[0];
            next.push(head[slot]);
            head[slot] = kept.len() as u32;
            kept.push(r);
        }
    }
    if let Some(per_axis) = CellGrid::cells_per_axis(box_edge, sigma, particles) {
        kept = in_cell_order(&kept, &CellGrid::new(box_edge, per_axis));
    }
    Ok(kept)
}

/// `positions` in the order of their cells' slots in `grid`, those of one
/// cell in their given order (a counting sort: O(N + cells), the same order
/// as a stable sort by slot), so that the engine's particle records of
/// neighbouring cells lie close in memory.
fn in_cell_order(positions: &[DVec3], grid: &CellGrid) -> Vec<DVec3> {
    let slots: Vec<u32> = positions
        .iter()
        .map(|r| grid.slot(grid.cell_of(*r)) as u32)
        .collect();
    let cells = grid.per_axis.pow(3);
    let mut start = vec![0u32; cells + 1];
    for &s in &slots {
        start[s as usize + 1] += 1;
    }
    for k in 0..cells {
        start[k + 1] += start[k];
    }
    let mut out = vec![DVec3::ZERO; positions.len()];
    for (r, &s) in positions.iter().zip(&slots) {
        let at = &mut start[s as usize];
        out[*at as usize] = *r;
        *at += 1;
    }
    out
}

/// A gas of `particles` unit spheres (σ = 1 m, m = 1 kg) at packing
/// fraction `phi` (box edge (N π / 6φ)^⅓ m) in a periodic cube, as
/// [`generate`] places them: lattice sites and Maxwellian velocities at
/// T = 1 J, from a PCG-64 seeded with `seed`. For tests, benchmarks and
/// examples that need a gas and no scenario file.
pub fn unit_sphere_gas(
    particles: usize,
    phi: f64,
    seed: u64,
) -> (SystemGeometry, Vec<DVec3>, Vec<DVec3>) {
    let box_edge = (particles as f64 * std::f64::consts::PI / 6.0 / phi).cbrt();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let (positions, velocities) = generate(particles, 1.0, box_edge, 1.0, 1.0, &mut rng);
    let geometry = SystemGeometry {
        box_edge,
        diameter: 1.0,
        mass: 1.0,
    };
    (geometry, positions, velocities)
}

/// Positions: `particles` sites of an FCC lattice filling the box, chosen at
/// random, sorted by cell of the engine's grid (memory locality). Velocities:
/// [`maxwellian_velocities`].
pub fn generate<G: Rng>(
    particles: usize,
    sigma: f64,
    box_edge: f64,
    mass: f64,
    temperature: f64,
    rng: &mut G,
) -> (Vec<DVec3>, Vec<DVec3>) {
    let m = fcc_cells(particles);
    let a = box_edge / m as f64;
    let basis = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 0.5, 0.5],
    ];
    let mut sites = Vec::with_capacity(4 * m * m * m);
    for z in 0..m {
        for y in 0..m {
            for x in 0..m {
                for b in basis {
                    sites.push(DVec3::new(
                        (x as f64 + 0.25 + b[0]) * a,
                        (y as f64 + 0.25 + b[1]) * a,
                        (z as f64 + 0.25 + b[2]) * a,
                    ));
                }
            }
        }
    }
    // Partial Fisher–Yates: the first `particles` sites become a uniform sample.
    for k in 0..particles {
        let pick = rng.random_range(k..sites.len());
        sites.swap(k, pick);
    }
    sites.truncate(particles);
    if let Some(per_axis) = CellGrid::cells_per_axis(box_edge, sigma, particles) {
        let grid = CellGrid::new(box_edge, per_axis);
        sites.sort_by_cached_key(|r| grid.slot(grid.cell_of(*r)));
    }
    let velocities = maxwellian_velocities(particles, mass, temperature, rng);
    (sites, velocities)
}

/// Maxwellian velocities, shifted to zero total momentum and scaled to
/// exactly `temperature` (J) for particles of `mass` (kg).
pub fn maxwellian_velocities<G: Rng>(
    particles: usize,
    mass: f64,
    temperature: f64,
    rng: &mut G,
) -> Vec<DVec3> {
    let mut velocities: Vec<DVec3> = (0..particles)
        .map(|_| {
            DVec3::new(
                StandardNormal.sample(rng),
                StandardNormal.sample(rng),
                StandardNormal.sample(rng),
            )
        })
        .collect();
    let mean = velocities.iter().copied().sum::<DVec3>() / particles as f64;
    let mut c2 = 0.0;
    for v in &mut velocities {
        *v -= mean;
        c2 += v.length_squared();
    }
    if particles > 1 && c2 > 0.0 {
        // T = m ⟨c²⟩ / 3 exactly (up to rounding).
        let scale = (3.0 * temperature * particles as f64 / (mass * c2)).sqrt();
        for v in &mut velocities {
            *v *= scale;
        }
    }
    velocities
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::initial::{RANDOM_PLACEMENT_MAX, check_state};
    use rand::SeedableRng;
    use rand_pcg::Pcg64;

    #[test]
    fn random_positions_do_not_overlap_and_fill_the_box_uniformly() {
        // References: no overlap (check_state, the definition with
        // periodic images) at the highest allowed φ; uniformity: the
        // count in the lower half-box (x < L/2) of a dilute placement is
        // binomial(N, 1/2), σ = √N/2; tolerance 4σ.
        let sigma = 1.0;
        for (n, phi) in [(2000usize, RANDOM_PLACEMENT_MAX), (20_000, 0.001)] {
            let edge = (n as f64 * std::f64::consts::PI / 6.0 / phi).cbrt();
            let mut rng = Pcg64::seed_from_u64(9);
            let r = random_positions(n, sigma, edge, &mut rng).unwrap();
            assert_eq!(r.len(), n);
            check_state(&r, sigma, edge).unwrap();
            let lower = r.iter().filter(|p| p.x < edge / 2.0).count() as f64;
            assert!((lower - n as f64 / 2.0).abs() < 4.0 * (n as f64).sqrt() / 2.0);
        }
    }

    #[test]
    fn unit_sphere_gas_has_the_asked_packing_fraction_and_temperature() {
        // References: φ = N (π/6) σ³ / L³ by definition; T = m⟨v²⟩/3 = 1 J
        // exactly (maxwellian_velocities rescales to it); no overlaps
        // (check_state).
        let (n, phi) = (4000, 0.2);
        let (geometry, r, v) = unit_sphere_gas(n, phi, 5);
        assert_eq!((geometry.diameter, geometry.mass), (1.0, 1.0));
        let packing = n as f64 * std::f64::consts::PI / 6.0 / geometry.box_edge.powi(3);
        assert!((packing / phi - 1.0).abs() < 1e-12);
        let temperature = v.iter().map(|v| v.length_squared()).sum::<f64>() / (3.0 * n as f64);
        assert!((temperature - 1.0).abs() < 1e-12);
        assert_eq!(r.len(), n);
        check_state(&r, 1.0, geometry.box_edge).unwrap();
    }
}
