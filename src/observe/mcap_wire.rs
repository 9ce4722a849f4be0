//! A direct protobuf encoder for the `/spheres` frame: the same bytes as
//! building [`super::mcap_scene::spheres_update`] and encoding it with prost,
//! without building 10^4 nested message structs first (the struct route
//! costs about 1.8 ms per 10^4 spheres, see BENCHMARKS.md).
//!
//! Wire layout (protobuf, field numbers of `foxglove.SceneUpdate`):
//!
//! ```text
//! SceneUpdate   2: entities  → SceneEntity
//! SceneEntity   1: timestamp {1: sec, 2: nsec}   2: frame_id "box"
//!               3: id "gas"                      9: spheres (one per particle)
//! SpherePrimitive 1: pose {1: position {x, y, z}, 2: orientation {w = 1}}
//!                 2: size {d, d, d}              3: color {r, g, b, a}
//! ```
//!
//! As in proto3, a double equal to +0.0 and an integer equal to 0 are left
//! out (readers take the default). Unlike prost, −0.0 is written, so every
//! position comes back bit for bit.

use glam::DVec3;

use super::mcap_scene::{
    FRAME_ID, GAS_ENTITY, SPEED_COLOUR_LEVELS, level_colour, rms_speed, speed_level,
};

const LEN: u8 = 2;
const FIXED64: u8 = 1;
const VARINT: u8 = 0;

fn tag(field: u8, wire_type: u8) -> u8 {
    (field << 3) | wire_type
}

fn put_varint(out: &mut Vec<u8>, mut value: u64) {
    while value >= 0x80 {
        out.push((value as u8) | 0x80);
        value >>= 7;
    }
    out.push(value as u8);
}

fn varint_len(mut value: u64) -> usize {
    let mut n = 1;
    while value >= 0x80 {
        value >>= 7;
        n += 1;
    }
    n
}

/// Whether proto3 writes this double (everything but +0.0).
fn present(x: f64) -> bool {
    x.to_bits() != 0
}

/// A message of doubles in fields 1, 2, …, without its own tag and length.
fn doubles_body(values: &[f64]) -> Vec<u8> {
    let mut body = Vec::new();
    for (i, &v) in values.iter().enumerate() {
        if present(v) {
            body.push(tag(i as u8 + 1, FIXED64));
            body.extend_from_slice(&v.to_le_bytes());
        }
    }
    body
}

/// Field `field` holding the message `body` (tag, length, body).
fn nested(field: u8, body: &[u8]) -> Vec<u8> {
    let mut out = vec![tag(field, LEN)];
    put_varint(&mut out, body.len() as u64);
    out.extend_from_slice(body);
    out
}

/// The colour level of every particle: its speed relative to the rms
/// speed of all, binned by [`speed_level`].
pub fn speed_levels(velocities: &[DVec3]) -> Vec<u8> {
    let mut levels = Vec::with_capacity(velocities.len());
    speed_levels_into(velocities, &mut levels);
    levels
}

/// [`speed_levels`] into `levels`, which is cleared first (to reuse it).
pub fn speed_levels_into(velocities: &[DVec3], levels: &mut Vec<u8>) {
    let rms = rms_speed(velocities);
    levels.clear();
    levels.extend(
        velocities
            .iter()
            .map(|v| speed_level(v.length() / rms) as u8),
    );
}

/// Encode the `/spheres` frame of [`super::mcap_scene::spheres_update`]
/// (same arguments, same meaning) into `out`, which is cleared first.
pub fn encode_spheres_update(
    out: &mut Vec<u8>,
    log_time: u64,
    positions: &[DVec3],
    velocities: &[DVec3],
    radius: f64,
) {
    encode_spheres_frame(out, log_time, positions, &speed_levels(velocities), radius);
}

/// Encode a `/spheres` frame from positions (m) and colour levels (see
/// [`speed_levels`]; one per position, each below
/// [`SPEED_COLOUR_LEVELS`]) into `out`, which is cleared first.
pub fn encode_spheres_frame(
    out: &mut Vec<u8>,
    log_time: u64,
    positions: &[DVec3],
    levels: &[u8],
    radius: f64,
) {
    debug_assert_eq!(positions.len(), levels.len());
    out.clear();
    // Parts that are the same for every sphere, encoded once.
    let diameter = 2.0 * radius;
    let size = nested(2, &doubles_body(&[diameter, diameter, diameter]));
    let orientation = nested(2, &doubles_body(&[0.0, 0.0, 0.0, 1.0]));
    let colours: Vec<Vec<u8>> = (0..SPEED_COLOUR_LEVELS)
        .map(|level| {
            let c = level_colour(level);
            nested(3, &doubles_body(&[c.r, c.g, c.b, c.a]))
        })
        .collect();

    let position_len =
        |p: &DVec3| 9 * (present(p.x) as usize + present(p.y) as usize + present(p.z) as usize);
    let pose_len = |p: &DVec3| {
        let position = position_len(p);
        1 + varint_len(position as u64) + position + orientation.len()
    };
    let sphere_len = |p: &DVec3, level: u8| {
        let pose = pose_len(p);
        1 + varint_len(pose as u64) + pose + size.len() + colours[level as usize].len()
    };

    // Entity header: timestamp, frame id, id.
    let sec = log_time / 1_000_000_000;
    let nsec = log_time % 1_000_000_000;
    let mut timestamp = Vec::new();
    if sec != 0 {
        timestamp.push(tag(1, VARINT));
        put_varint(&mut timestamp, sec);
    }
    if nsec != 0 {
        timestamp.push(tag(2, VARINT));
        put_varint(&mut timestamp, nsec);
    }
    let mut header = nested(1, &timestamp);
    header.extend(nested(2, FRAME_ID.as_bytes()));
    header.extend(nested(3, GAS_ENTITY.as_bytes()));

    let spheres_len: usize = positions
        .iter()
        .zip(levels)
        .map(|(p, &level)| {
            let sphere = sphere_len(p, level);
            1 + varint_len(sphere as u64) + sphere
        })
        .sum();
    let entity_len = header.len() + spheres_len;
    out.reserve(1 + varint_len(entity_len as u64) + entity_len);
    out.push(tag(2, LEN));
    put_varint(out, entity_len as u64);
    out.extend_from_slice(&header);
    for (p, &level) in positions.iter().zip(levels) {
        out.push(tag(9, LEN));
        put_varint(out, sphere_len(p, level) as u64);
        out.push(tag(1, LEN));
        put_varint(out, pose_len(p) as u64);
        out.push(tag(1, LEN));
        put_varint(out, position_len(p) as u64);
        for (field, x) in [(1, p.x), (2, p.y), (3, p.z)] {
            if present(x) {
                out.push(tag(field, FIXED64));
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out.extend_from_slice(&orientation);
        out.extend_from_slice(&size);
        out.extend_from_slice(&colours[level as usize]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observe::mcap_scene::spheres_update;
    use foxglove::Decode;
    use foxglove::Encode;
    use foxglove::messages::SceneUpdate;

    fn prost_bytes(log_time: u64, p: &[DVec3], v: &[DVec3], radius: f64) -> Vec<u8> {
        let mut out = Vec::new();
        spheres_update(log_time, p, v, radius)
            .encode(&mut out)
            .unwrap();
        out
    }

    // Reference: prost's encoder (the foxglove crate's generated types) on
    // the same frame built as structs.
    #[test]
    fn same_bytes_as_prost() {
        let positions = [
            DVec3::new(0.1, 0.2, 0.3),
            DVec3::new(0.0, 1.5, 0.0), // zero coordinates are left out
            DVec3::new(1e300, 1e-300, 7.0),
        ];
        let velocities = [
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.0, -3.0, 0.0),
            DVec3::ZERO,
        ];
        for log_time in [0, 7, 3_000_000_000, 4_000_000_000_123_456_789] {
            let mut mine = Vec::new();
            encode_spheres_update(&mut mine, log_time, &positions, &velocities, 0.25);
            assert_eq!(mine, prost_bytes(log_time, &positions, &velocities, 0.25));
        }
    }

    #[test]
    fn many_spheres_need_multibyte_lengths_and_still_match() {
        let n = 3000; // entity length > 2^16: a three-byte varint
        let positions: Vec<DVec3> = (0..n)
            .map(|i| DVec3::new(i as f64 * 0.37, (i % 7) as f64, 1.0 / (1.0 + i as f64)))
            .collect();
        let velocities: Vec<DVec3> = (0..n)
            .map(|i| DVec3::new((i % 5) as f64 - 2.0, 0.5, (i % 3) as f64))
            .collect();
        let mut mine = Vec::new();
        encode_spheres_update(&mut mine, 123, &positions, &velocities, 0.01);
        assert_eq!(mine, prost_bytes(123, &positions, &velocities, 0.01));
    }

    #[test]
    fn negative_zero_survives() {
        let positions = [DVec3::new(-0.0, 0.5, 0.5)];
        let velocities = [DVec3::X];
        let mut mine = Vec::new();
        encode_spheres_update(&mut mine, 0, &positions, &velocities, 0.1);
        let update = SceneUpdate::decode(&mine[..]).unwrap();
        let x = update.entities[0].spheres[0]
            .pose
            .unwrap()
            .position
            .unwrap()
            .x;
        assert_eq!(x.to_bits(), (-0.0f64).to_bits());
    }

    #[test]
    fn an_empty_gas_is_an_entity_without_spheres() {
        let mut mine = Vec::new();
        encode_spheres_update(&mut mine, 5, &[], &[], 0.1);
        assert_eq!(mine, prost_bytes(5, &[], &[], 0.1));
    }

    fn coordinate() -> impl proptest::strategy::Strategy<Value = f64> {
        use proptest::prelude::*;
        prop_oneof![
            proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL,
            Just(0.0),
            Just(-0.0),
            0.0..10.0f64,
        ]
    }

    proptest::proptest! {
        // Reference: prost's decoder gives back every coordinate bit for
        // bit, and prost's encoder gives the same bytes whenever no
        // coordinate is −0.0 (which prost, unlike this encoder, drops).
        #[test]
        fn decodes_to_the_input_and_matches_prost(
            coords in proptest::collection::vec((coordinate(), coordinate(), coordinate()), 0..40),
            speeds in proptest::collection::vec(0.0..5.0f64, 40),
            radius in 1e-6..1.0f64,
            log_time in 0u64..crate::observe::mcap_time::MAX_LOG_TIME,
        ) {
            let positions: Vec<DVec3> = coords.iter().map(|&(x, y, z)| DVec3::new(x, y, z)).collect();
            let velocities: Vec<DVec3> = positions.iter().zip(&speeds).map(|(_, &s)| DVec3::new(s, 0.0, 0.0)).collect();
            let mut mine = Vec::new();
            encode_spheres_update(&mut mine, log_time, &positions, &velocities, radius);
            let decoded = SceneUpdate::decode(&mine[..]).unwrap();
            let spheres = &decoded.entities[0].spheres;
            proptest::prop_assert_eq!(spheres.len(), positions.len());
            for (sphere, p) in spheres.iter().zip(&positions) {
                let q = sphere.pose.unwrap().position.unwrap();
                proptest::prop_assert_eq!(
                    [q.x.to_bits(), q.y.to_bits(), q.z.to_bits()],
                    [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
                );
            }
            let has_negative_zero = positions
                .iter()
                .any(|p| [p.x, p.y, p.z].iter().any(|c| c.to_bits() == (-0.0f64).to_bits()));
            if !has_negative_zero {
                proptest::prop_assert_eq!(mine, prost_bytes(log_time, &positions, &velocities, radius));
            }
        }
    }
}
