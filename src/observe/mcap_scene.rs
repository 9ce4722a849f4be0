//! The 3-D scene messages of an MCAP log: the gas as `foxglove.SceneUpdate`
//! spheres and the periodic box as lines. Pure functions of plain numbers.

use foxglove::messages::{
    Color, LinePrimitive, Point3, Pose, Quaternion, SceneEntity, SceneUpdate, SpherePrimitive,
    Timestamp, Vector3, line_primitive,
};
use glam::DVec3;

/// Frame id of every entity: the box frame, origin at one corner of the box.
pub const FRAME_ID: &str = "box";
/// Entity id of the particles on `/spheres`.
pub const GAS_ENTITY: &str = "gas";
/// Entity id of the box edges on `/box`.
pub const BOX_ENTITY: &str = "box";

/// Number of colour levels. Speeds are binned so that colours repeat exactly
/// and compress to almost nothing (a continuous colour would add about 20
/// incompressible bytes per sphere and frame).
pub const SPEED_COLOUR_LEVELS: usize = 32;
/// Speeds at or above this multiple of the rms speed get the top colour.
pub const SPEED_COLOUR_MAX_RATIO: f64 = 2.0;

const SLOW: [f64; 3] = [0.15, 0.35, 0.95];
const MEAN: [f64; 3] = [0.85, 0.85, 0.85];
const FAST: [f64; 3] = [0.95, 0.15, 0.10];

/// Root-mean-square speed √⟨|v|²⟩ (m/s); 0 for an empty slice.
pub fn rms_speed(velocities: &[DVec3]) -> f64 {
    if velocities.is_empty() {
        return 0.0;
    }
    let sum: f64 = velocities.iter().map(|v| v.length_squared()).sum();
    (sum / velocities.len() as f64).sqrt()
}

/// The colour level (0 … [`SPEED_COLOUR_LEVELS`] − 1) of a particle whose
/// speed is `ratio` times the rms speed: levels split [0, 2] evenly, higher
/// ratios share the top level. A non-finite ratio (all particles at rest)
/// gets the middle level.
pub fn speed_level(ratio: f64) -> usize {
    if !ratio.is_finite() {
        return SPEED_COLOUR_LEVELS / 2;
    }
    let scaled = ratio / SPEED_COLOUR_MAX_RATIO * SPEED_COLOUR_LEVELS as f64;
    (scaled.max(0.0) as usize).min(SPEED_COLOUR_LEVELS - 1)
}

/// The colour of a level: blue (slow) through light grey (the rms speed) to
/// red (twice the rms speed and faster), opaque, evaluated at the centre of
/// the level's speed bin.
pub fn level_colour(level: usize) -> Color {
    let x = (level as f64 + 0.5) / SPEED_COLOUR_LEVELS as f64; // in (0, 1)
    let (from, to, f) = if x < 0.5 {
        (SLOW, MEAN, x / 0.5)
    } else {
        (MEAN, FAST, (x - 0.5) / 0.5)
    };
    let mix = |i: usize| from[i] + (to[i] - from[i]) * f;
    Color {
        r: mix(0),
        g: mix(1),
        b: mix(2),
        a: 1.0,
    }
}

/// A Foxglove timestamp from a log time in ticks (read as nanoseconds).
pub fn timestamp(log_time: u64) -> Timestamp {
    // log_time ≤ MAX_LOG_TIME, so the second count fits in u32.
    let sec = (log_time / 1_000_000_000) as u32;
    let nsec = (log_time % 1_000_000_000) as u32;
    Timestamp::new(sec, nsec)
}

/// The gas at one instant: one entity [`GAS_ENTITY`] in frame [`FRAME_ID`]
/// with one sphere per particle at its position (m, f64 as given), of
/// diameter 2·`radius` (m), coloured by its speed relative to the current
/// rms speed. `velocities` must be as long as `positions`.
pub fn spheres_update(
    log_time: u64,
    positions: &[DVec3],
    velocities: &[DVec3],
    radius: f64,
) -> SceneUpdate {
    let rms = rms_speed(velocities);
    let palette: Vec<Color> = (0..SPEED_COLOUR_LEVELS).map(level_colour).collect();
    let diameter = 2.0 * radius;
    let size = Vector3 {
        x: diameter,
        y: diameter,
        z: diameter,
    };
    let spheres = positions
        .iter()
        .zip(velocities)
        .map(|(position, velocity)| SpherePrimitive {
            pose: Some(Pose {
                position: Some(Vector3 {
                    x: position.x,
                    y: position.y,
                    z: position.z,
                }),
                orientation: Some(identity()),
            }),
            size: Some(size),
            color: Some(palette[speed_level(velocity.length() / rms)]),
        })
        .collect();
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(timestamp(log_time)),
            frame_id: FRAME_ID.to_string(),
            id: GAS_ENTITY.to_string(),
            spheres,
            ..Default::default()
        }],
    }
}

/// The 12 edges of the periodic box [0, edge]^3 (m) as one line list of 24
/// points in entity [`BOX_ENTITY`], frame [`FRAME_ID`], drawn 1.5 px wide in
/// grey, shown for the whole log (no lifetime).
pub fn box_update(log_time: u64, edge: f64) -> SceneUpdate {
    let corner = |i: u32| Point3 {
        x: if i & 1 != 0 { edge } else { 0.0 },
        y: if i & 2 != 0 { edge } else { 0.0 },
        z: if i & 4 != 0 { edge } else { 0.0 },
    };
    // Corners i and j share an edge when their bit patterns differ in one bit.
    let mut points = Vec::with_capacity(24);
    for i in 0..8u32 {
        for bit in [1u32, 2, 4] {
            if i & bit == 0 {
                points.push(corner(i));
                points.push(corner(i | bit));
            }
        }
    }
    let lines = vec![LinePrimitive {
        r#type: line_primitive::Type::LineList as i32,
        pose: Some(Pose {
            position: Some(Vector3::default()),
            orientation: Some(identity()),
        }),
        thickness: 1.5,
        scale_invariant: true,
        points,
        color: Some(Color {
            r: 0.6,
            g: 0.6,
            b: 0.6,
            a: 1.0,
        }),
        ..Default::default()
    }];
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(timestamp(log_time)),
            frame_id: FRAME_ID.to_string(),
            id: BOX_ENTITY.to_string(),
            lines,
            ..Default::default()
        }],
    }
}

fn identity() -> Quaternion {
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_speed_of_known_velocities() {
        // |v|² = 9 and 16 (3-4-5 triangles): rms = √(25/2).
        let v = [DVec3::new(3.0, 0.0, 0.0), DVec3::new(0.0, 0.0, 4.0)];
        assert_eq!(rms_speed(&v), (12.5f64).sqrt());
        assert_eq!(rms_speed(&[]), 0.0);
    }

    #[test]
    fn speed_levels_split_zero_to_twice_rms_evenly() {
        // 32 levels over [0, 2]: bin width 1/16.
        assert_eq!(speed_level(0.0), 0);
        assert_eq!(speed_level(1.0 / 16.0 - 1e-12), 0);
        assert_eq!(speed_level(1.0 / 16.0), 1);
        assert_eq!(speed_level(1.0), 16);
        assert_eq!(speed_level(1.99), 31);
        assert_eq!(speed_level(50.0), 31);
        assert_eq!(speed_level(f64::NAN), 16);
    }

    #[test]
    fn colours_run_from_blue_to_red() {
        let slow = level_colour(0);
        let fast = level_colour(SPEED_COLOUR_LEVELS - 1);
        assert!(slow.b > slow.r && fast.r > fast.b);
        for level in 0..SPEED_COLOUR_LEVELS {
            let c = level_colour(level);
            for channel in [c.r, c.g, c.b] {
                assert!((0.0..=1.0).contains(&channel));
            }
            assert_eq!(c.a, 1.0);
        }
    }

    #[test]
    fn box_has_twelve_edges_of_the_box_length() {
        let update = box_update(0, 2.5);
        let points = &update.entities[0].lines[0].points;
        assert_eq!(points.len(), 24);
        for pair in points.chunks(2) {
            let d = ((pair[1].x - pair[0].x).powi(2)
                + (pair[1].y - pair[0].y).powi(2)
                + (pair[1].z - pair[0].z).powi(2))
            .sqrt();
            assert_eq!(d, 2.5);
        }
    }

    #[test]
    fn timestamps_split_nanoseconds() {
        let t = timestamp(3_000_000_007);
        assert_eq!((t.sec(), t.nsec()), (3, 7));
    }
}
