//! The extraction as Foxglove sees it: the sweep as a point cloud in metres, the walls and the
//! target as a 3D scene, the vehicle's heading as a transform, the target as JSON for plots.
//! Pure conversions from a ping or a snapshot to `foxglove` messages; the MCAP results writer
//! (`report/results.rs`) and the live WebSocket server (`runtime::serve`) both log them.
//!
//! Frames: `world` is east-north-up centred on the sonar (x east, y north, z up; the sonar does
//! not know where the vehicle is, so the walls are drawn around it); `vehicle` is x forward,
//! y left, z up, turned by the heading.

use foxglove::Encode;
use foxglove::messages::{
    ArrowPrimitive, Color, FrameTransform, LinePrimitive, PackedElementField, Point3, PointCloud,
    Pose, Quaternion, SceneEntity, SceneEntityDeletion, SceneUpdate, TextPrimitive, Timestamp,
    Vector3, line_primitive, packed_element_field, scene_entity_deletion,
};
use serde::Serialize;

use crate::engine::Snapshot;
use crate::engine::refit::Wall;
use crate::source::Ping;

/// Topic of the sweep: the newest ping's echoes placed in metres.
pub const SWEEP: &str = "/sonar/sweep";
/// Topic of the walls, the target and the vehicle.
pub const WALLS: &str = "/walls";
/// Topic of the vehicle's transform.
pub const TF: &str = "/tf";
/// Topic of the tunnel's map (`foxglove.SceneUpdate`, one entity per update, kept).
pub const MAP: &str = "/map";
/// Topic of the target for Foxglove's Plot panel.
pub const TARGET: &str = "/target";
/// The sonar-centred frame.
pub const WORLD: &str = "world";
/// The vehicle's frame.
pub const VEHICLE: &str = "vehicle";

/// Bins fainter than this are left out of the sweep cloud (the background; keeps a recording
/// small: about a tenth of the bins of a typical ping are echoes).
pub const SWEEP_FLOOR: u8 = 40;

/// One protobuf-encoded message with what a writer needs to describe its channel.
pub fn encode<T: Encode>(msg: &T) -> Vec<u8> {
    let mut buf = Vec::with_capacity(msg.encoded_len().unwrap_or(256));
    // Encoding into a growing Vec cannot run out of room.
    let _ = msg.encode(&mut buf);
    buf
}

/// A Foxglove timestamp for a time in seconds (negative or non-finite times clamp to 0).
pub fn timestamp(t_s: f64) -> Timestamp {
    if !(t_s.is_finite() && t_s > 0.0) {
        return Timestamp::new(0, 0);
    }
    let sec = t_s.floor();
    let nsec = ((t_s - sec) * 1e9).round().min(999_999_999.0) as u32;
    Timestamp::new(sec.min(f64::from(u32::MAX)) as u32, nsec)
}

/// East, north of a compass bearing (deg) at `r` metres.
fn east_north(bearing_deg: f64, r: f64) -> (f64, f64) {
    let b = bearing_deg.to_radians();
    (r * b.sin(), r * b.cos())
}

/// The rotation about z (up) that turns x (east) to the compass `heading_deg`.
fn yaw(heading_deg: f64) -> Quaternion {
    let half = (90.0 - heading_deg).to_radians() / 2.0;
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: half.sin(),
        w: half.cos(),
    }
}

/// One ping's echoes at or above `floor`, in the world frame at its global bearing: fields
/// x, y, z (f32, m) and intensity (u8), 13 bytes a point.
pub fn sweep_cloud(ping: &Ping, beam: Beam, floor: u8) -> PointCloud {
    let (se, sn) = east_north(beam.bearing_deg, 1.0);
    let mut data = Vec::new();
    for (i, &v) in ping.intensities.iter().enumerate() {
        if v < floor {
            continue;
        }
        let r = (i as f64 + 0.5) * ping.bin_length_m;
        data.extend_from_slice(&((r * se) as f32).to_le_bytes());
        data.extend_from_slice(&((r * sn) as f32).to_le_bytes());
        data.extend_from_slice(&0f32.to_le_bytes());
        data.push(v);
    }
    let field =
        |name: &str, offset: u32, t: packed_element_field::NumericType| PackedElementField {
            name: name.into(),
            offset,
            r#type: t as i32,
        };
    use packed_element_field::NumericType::{Float32, Uint8};
    PointCloud {
        timestamp: Some(timestamp(ping.time_s)),
        frame_id: WORLD.into(),
        pose: Some(Pose {
            position: Some(vector(beam.position_ne)),
            orientation: Some(Quaternion {
                w: 1.0,
                ..Default::default()
            }),
        }),
        point_stride: 13,
        fields: vec![
            field("x", 0, Float32),
            field("y", 4, Float32),
            field("z", 8, Float32),
            field("intensity", 12, Uint8),
        ],
        data: data.into(),
    }
}

/// Where a ping looked from: its global bearing (deg) and the vehicle's position in the
/// navigation frame (north, east; m; the origin without navigation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Beam {
    /// Global bearing (deg).
    pub bearing_deg: f64,
    /// Vehicle position (m).
    pub position_ne: [f64; 2],
}

/// A wall's colour in Foxglove, by id (the same wall keeps it).
fn wall_colour(id: u64) -> Color {
    const PALETTE: [(f64, f64, f64); 6] = [
        (0.30, 0.69, 0.93),
        (0.40, 0.85, 0.45),
        (0.80, 0.47, 0.93),
        (0.95, 0.55, 0.35),
        (0.35, 0.90, 0.85),
        (0.93, 0.40, 0.60),
    ];
    let (r, g, b) = PALETTE[(id % PALETTE.len() as u64) as usize];
    Color { r, g, b, a: 1.0 }
}

/// A position in the navigation frame as Foxglove's (x east, y north); the origin without
/// navigation.
fn vector(ne: [f64; 2]) -> Vector3 {
    Vector3 {
        x: ne[1],
        y: ne[0],
        z: 0.0,
    }
}

fn point(ne: [f64; 2]) -> Point3 {
    Point3 {
        x: ne[1],
        y: ne[0],
        z: 0.0,
    }
}

/// A wall as one entity: its segments as a line list, a label with id, ρ and α; the target
/// drawn thicker, in white, and labelled as the target.
fn wall_entity(w: &Wall, target: bool, t: Timestamp, at: [f64; 2]) -> SceneEntity {
    let mut points = Vec::with_capacity(2 * w.segments.len().max(1));
    if w.segments.is_empty() {
        points.extend([point(w.start_ne), point(w.end_ne)]);
    }
    for s in &w.segments {
        points.extend([point(s.start_ne), point(s.end_ne)]);
    }
    let colour = if target {
        Color {
            r: 1.0,
            g: 1.0,
            b: 1.0,
            a: 1.0,
        }
    } else {
        wall_colour(w.id)
    };
    let mid = [
        at[0] + (w.start_ne[0] + w.end_ne[0]) / 2.0,
        at[1] + (w.start_ne[1] + w.end_ne[1]) / 2.0,
    ];
    let label = format!(
        "{}wall {}: {:.2} m, {:.1}°, seen {:.1} s ago",
        if target { "TARGET " } else { "" },
        w.id,
        w.line.rho_m,
        w.line.alpha_deg,
        w.age_s
    );
    SceneEntity {
        timestamp: Some(t),
        frame_id: WORLD.into(),
        id: format!("wall-{}", w.id),
        lines: vec![LinePrimitive {
            r#type: line_primitive::Type::LineList as i32,
            pose: Some(Pose {
                position: Some(vector(at)),
                ..identity()
            }),
            thickness: if target { 0.12 } else { 0.06 },
            scale_invariant: false,
            points,
            color: Some(colour),
            ..Default::default()
        }],
        texts: vec![TextPrimitive {
            pose: Some(Pose {
                position: Some(Vector3 {
                    x: mid[1],
                    y: mid[0],
                    z: 0.3,
                }),
                orientation: Some(Quaternion {
                    w: 1.0,
                    ..Default::default()
                }),
            }),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: Some(colour),
            text: label,
        }],
        ..Default::default()
    }
}

fn identity() -> Pose {
    Pose {
        position: Some(Vector3::default()),
        orientation: Some(Quaternion {
            w: 1.0,
            ..Default::default()
        }),
    }
}

/// The scene of one update: everything earlier is deleted, then each wall, and the vehicle as
/// an arrow along its heading at the sonar; with navigation, all where the vehicle is in the
/// navigation frame (`world`).
pub fn scene_update(s: &Snapshot) -> SceneUpdate {
    let t = timestamp(s.time_s);
    let target = s.target.map(|t| t.id);
    let at = s.position_ne.unwrap_or([0.0; 2]);
    let mut entities: Vec<SceneEntity> = s
        .walls
        .iter()
        .map(|w| wall_entity(w, Some(w.id) == target, t, at))
        .collect();
    entities.push(SceneEntity {
        timestamp: Some(t),
        frame_id: WORLD.into(),
        id: "vehicle".into(),
        arrows: vec![ArrowPrimitive {
            pose: Some(Pose {
                position: Some(vector(at)),
                orientation: Some(yaw(s.heading_deg)),
            }),
            shaft_length: 0.5,
            shaft_diameter: 0.08,
            head_length: 0.25,
            head_diameter: 0.2,
            color: Some(Color {
                r: 1.0,
                g: 0.85,
                b: 0.2,
                a: 1.0,
            }),
        }],
        ..Default::default()
    });
    SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: Some(t),
            r#type: scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }],
        entities,
    }
}

/// One update's part of the tunnel's map for Foxglove: its walls' segments where they are in
/// the navigation frame (`world`) and a dot where the vehicle was, as an entity of its own
/// (`map-<time in ns>`) that is never deleted, so a viewer accumulates the map along the dive.
/// `None` without navigation (the scans would pile up around the sonar).
pub fn map_update(s: &Snapshot) -> Option<SceneUpdate> {
    let at = s.position_ne?;
    let t = timestamp(s.time_s);
    let mut points = Vec::new();
    let mut colors = Vec::new();
    for w in &s.walls {
        let c = Color {
            a: 0.8,
            ..wall_colour(w.id)
        };
        for seg in &w.segments {
            points.extend([
                point([at[0] + seg.start_ne[0], at[1] + seg.start_ne[1]]),
                point([at[0] + seg.end_ne[0], at[1] + seg.end_ne[1]]),
            ]);
            colors.extend([c, c]);
        }
    }
    let entity = SceneEntity {
        timestamp: Some(t),
        frame_id: WORLD.into(),
        id: format!("map-{}", crate::source::event::to_ns(s.time_s)),
        frame_locked: false,
        lines: vec![LinePrimitive {
            r#type: line_primitive::Type::LineList as i32,
            pose: Some(identity()),
            thickness: 0.04,
            scale_invariant: false,
            points,
            colors,
            ..Default::default()
        }],
        spheres: vec![foxglove::messages::SpherePrimitive {
            pose: Some(Pose {
                position: Some(vector(at)),
                ..identity()
            }),
            size: Some(Vector3 {
                x: 0.08,
                y: 0.08,
                z: 0.08,
            }),
            color: Some(Color {
                r: 0.47,
                g: 0.86,
                b: 1.0,
                a: 1.0,
            }),
        }],
        ..Default::default()
    };
    Some(SceneUpdate {
        deletions: Vec::new(),
        entities: vec![entity],
    })
}

/// world → vehicle at the snapshot's heading, and at its position when navigation gives one
/// (Foxglove sees the vehicle move).
pub fn frame_transform(
    time_s: f64,
    heading_deg: f64,
    position_ne: Option<[f64; 2]>,
) -> FrameTransform {
    FrameTransform {
        timestamp: Some(timestamp(time_s)),
        parent_frame_id: WORLD.into(),
        child_frame_id: VEHICLE.into(),
        translation: Some(vector(position_ne.unwrap_or([0.0; 2]))),
        rotation: Some(yaw(heading_deg)),
    }
}

/// The target as Foxglove's Plot panel reads it (`/target.rho_m` etc.).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct TargetJson {
    /// Time of the update (s).
    pub time_s: f64,
    /// True when a wall lies in the target sector.
    pub valid: bool,
    /// The target wall's id.
    pub id: Option<u64>,
    /// ρ* (m).
    pub rho_m: Option<f64>,
    /// α* (deg, compass).
    pub alpha_deg: Option<f64>,
    /// α* relative to the vehicle (deg).
    pub alpha_robot_deg: Option<f64>,
    /// Time since the target wall's newest point (s).
    #[serde(default)]
    pub age_s: Option<f64>,
    /// Walls extracted.
    pub walls: usize,
    /// Where the vehicle's motion came from, and the sweep's velocity estimate with its σ and
    /// observable axes when that is the source.
    #[serde(default)]
    pub motion: super::json::MotionLine,
}

/// JSON Schema of [`TargetJson`].
pub const TARGET_SCHEMA: &str = r#"{"title":"sonarwall.Target","type":"object","properties":{"time_s":{"type":"number"},"valid":{"type":"boolean"},"id":{"type":["integer","null"]},"rho_m":{"type":["number","null"],"description":"rho* (m)"},"alpha_deg":{"type":["number","null"],"description":"alpha*, compass (deg)"},"alpha_robot_deg":{"type":["number","null"],"description":"alpha* from the vehicle's forward axis (deg)"},"age_s":{"type":["number","null"],"description":"time since the target wall's newest point (s)"},"walls":{"type":"integer"},"motion":{"type":"object","description":"the motion used: source nav|sweep|none, and from the sweep velocity_ne (m/s), velocity_sigma_ne (m/s), observable both|one|none, observed_axis_ne","properties":{"source":{"type":"string","enum":["nav","sweep","none"]},"velocity_ne":{"type":"array","items":{"type":"number"}},"velocity_sigma_ne":{"type":"array","items":{"type":"number"}},"observable":{"type":"string"},"observed_axis_ne":{"type":"array","items":{"type":"number"}}}}},"required":["time_s","valid","walls"]}"#;

/// The target of a snapshot.
pub fn target_json(s: &Snapshot) -> TargetJson {
    TargetJson {
        time_s: s.time_s,
        valid: s.target.is_some(),
        id: s.target.map(|t| t.id),
        rho_m: s.target.map(|t| t.rho_m),
        alpha_deg: s.target.map(|t| t.alpha_deg),
        alpha_robot_deg: s.target.map(|t| t.alpha_robot_deg),
        age_s: s.target.and_then(|t| s.walls.get(t.wall)).map(|w| w.age_s),
        walls: s.walls.len(),
        motion: super::json::MotionLine::from_snapshot(s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use foxglove::Decode;

    #[test]
    fn the_sweep_keeps_echoes_at_their_bearing_in_metres() {
        let mut intensities = vec![0u8; 100];
        intensities[49] = 200; // 4.95 m at 0.1 m bins
        let p = Ping {
            time_s: 12.5,
            head_angle_deg: 0.0,
            bin_length_m: 0.1,
            intensities,
            device: Default::default(),
        };
        let c = sweep_cloud(
            &p,
            Beam {
                bearing_deg: 90.0,
                position_ne: [0.0; 2],
            },
            SWEEP_FLOOR,
        );
        let back = PointCloud::decode(&encode(&c)[..]).expect("decodes");
        assert_eq!(back.data.len(), 13, "one echo above the floor");
        let f = |o: usize| f32::from_le_bytes(back.data[o..o + 4].try_into().unwrap_or([0; 4]));
        assert!(
            (f(0) - 4.95).abs() < 1e-4 && f(4).abs() < 1e-4,
            "due east, mid-bin"
        );
        assert_eq!(back.data[12], 200);
        assert_eq!(back.timestamp, Some(Timestamp::new(12, 500_000_000)));
    }

    #[test]
    fn a_heading_of_90_turns_the_vehicle_frame_to_face_east() {
        let q = yaw(90.0);
        assert!(q.z.abs() < 1e-12 && (q.w - 1.0).abs() < 1e-12, "{q:?}");
        let q = yaw(0.0); // north: 90° counterclockwise from east
        assert!((q.z - (std::f64::consts::FRAC_PI_4).sin()).abs() < 1e-12);
    }
}
