//! orient's channels on the live view, their JSON schemas and messages (encoding `json`,
//! schema encoding `jsonschema`, as Foxglove reads JSON channels).
//!
//! | id | topic | schema | per |
//! |---|---|---|---|
//! | 1 | [`TOPIC_TRANSFORM`] | `foxglove.FrameTransform` | estimate: the fused attitude as the transform earth frame → `imu_link` |
//! | 2 | [`TOPIC_ATTITUDE`] | `orient.Attitude` | estimate: quaternion, Euler angles, 1-σ, gyro bias, linear acceleration, flags |
//! | 3 | [`TOPIC_RAW`] | `orient.ImuRaw` | sample as read: gyro, accelerometer, magnetometer, temperature, the unit in every field name |
//! | 4 | [`TOPIC_MAG_POINTS`] | `foxglove.PointCloud` | the magnetometer samples so far (decimated, bounded) in frame [`MAG_FRAME`], at most 5 per second of sample time |
//! | 5 | [`TOPIC_MAG_FRAME`] | `foxglove.FrameTransform` | with each cloud: [`MAG_FRAME`] placed at the earth frame's origin, unrotated |
//!
//! Frames: the quaternion is (w, x, y, z) Hamilton, sensor-to-earth (`FrameTransform`
//! writes it x, y, z, w); the earth frame is the run's (`--frame`): parent `map` for ENU,
//! `map_ned` for NED and `map_nwu` for NWU (REP-105's suffix convention, as the MCAP output of
//! `orient fuse`, [`orient::orient_io::bag::mcap_out`]).

use crate::protocol::Channel;
use orient::orient_core::attitude::{Euler, quat_to_wxyz};
use orient::orient_io::bag::mcap_out::{
    CHILD_FRAME, FRAME_TRANSFORM_SCHEMA, frame_transform_json, parent_frame,
};
use orient::orient_io::log::LogUnits;
use orient::orient_io::log::units::ColumnUnit;
use orient::sink::{FLAG_NAMES, flag_values};
use orient::{EarthFrame, Estimate, ImuSample, UnitQuaternion};
use serde_json::{Map, Value, json};

/// Channel id of [`TOPIC_TRANSFORM`].
pub const TRANSFORM: u32 = 1;
/// Channel id of [`TOPIC_ATTITUDE`].
pub const ATTITUDE: u32 = 2;
/// Channel id of [`TOPIC_RAW`].
pub const RAW: u32 = 3;
/// Channel id of [`TOPIC_MAG_POINTS`].
pub const MAG_POINTS: u32 = 4;
/// Channel id of [`TOPIC_MAG_FRAME`].
pub const MAG_FRAME_CHANNEL: u32 = 5;

/// The fused attitude as a `foxglove.FrameTransform`.
pub const TOPIC_TRANSFORM: &str = "/orient/transform";
/// Euler angles, σ, bias and flags (`orient.Attitude`).
pub const TOPIC_ATTITUDE: &str = "/orient/attitude";
/// The samples as read (`orient.ImuRaw`).
pub const TOPIC_RAW: &str = "/imu/raw";
/// The magnetometer samples so far (`foxglove.PointCloud`).
pub const TOPIC_MAG_POINTS: &str = "/imu/mag_points";
/// The frame of the point cloud (`foxglove.FrameTransform`).
pub const TOPIC_MAG_FRAME: &str = "/imu/mag_frame";
/// The frame the magnetometer points are drawn in: sensor axes, not turned with the
/// estimate, so the cloud stands still while it fills in.
pub const MAG_FRAME: &str = "imu_mag";

/// The unit suffixes of the raw channel's fields, e.g. `gyr_x_rad_s`, `mag_x_counts`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RawUnits {
    /// Gyroscope: `rad_s` or `counts`.
    pub gyr: &'static str,
    /// Accelerometer: `m_s2` or `counts`.
    pub acc: &'static str,
    /// Magnetometer: `ut`, `counts` or `norm`.
    pub mag: &'static str,
}

impl Default for RawUnits {
    /// SI: rad/s, m/s², µT.
    fn default() -> Self {
        Self {
            gyr: "rad_s",
            acc: "m_s2",
            mag: "ut",
        }
    }
}

impl RawUnits {
    /// The units of samples read with `units`: a log reader converts every unit to SI except
    /// the pass-through ones (counts, normalised field), which keep their name.
    pub fn of_log(units: &LogUnits) -> Self {
        let si = Self::default();
        fn pick<U: ColumnUnit>(u: U, si: &'static str) -> &'static str {
            if u.is_raw() { u.suffix() } else { si }
        }
        Self {
            gyr: pick(units.gyr, si.gyr),
            acc: pick(units.acc, si.acc),
            mag: pick(units.mag, si.mag),
        }
    }

    fn names(&self) -> [String; 9] {
        let n = |q: &str, u: &str| ["x", "y", "z"].map(|a| format!("{q}_{a}_{u}"));
        let [g, a, m] = [n("gyr", self.gyr), n("acc", self.acc), n("mag", self.mag)];
        [
            g[0].clone(),
            g[1].clone(),
            g[2].clone(),
            a[0].clone(),
            a[1].clone(),
            a[2].clone(),
            m[0].clone(),
            m[1].clone(),
            m[2].clone(),
        ]
    }
}

const TIME_SCHEMA: &str = r#"{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}}"#;

fn schema(title: &str, description: &str, fields: &[(&str, Value)]) -> String {
    let mut props = Map::new();
    props.insert(
        "timestamp".into(),
        serde_json::from_str(TIME_SCHEMA).expect("the time schema is JSON"),
    );
    for (k, v) in fields {
        props.insert(k.to_string(), v.clone());
    }
    json!({"title": title, "description": description, "type": "object", "properties": props})
        .to_string()
}

fn number(description: &str) -> Value {
    json!({"type": ["number", "null"], "description": description})
}

/// The schema of `orient.Attitude` ([`attitude_json`]).
pub fn attitude_schema() -> String {
    let mut f: Vec<(&str, Value)> = vec![
        (
            "t_s",
            json!({"type": "number", "description": "sample time, s"}),
        ),
        (
            "frame",
            json!({"type": "string", "description": "earth frame: ned, enu or nwu"}),
        ),
    ];
    for k in ["qw", "qx", "qy", "qz"] {
        f.push((k, number("attitude quaternion, Hamilton, sensor-to-earth")));
    }
    for k in ["yaw_deg", "pitch_deg", "roll_deg"] {
        f.push((
            k,
            number("Euler angle Z-Y-X (AN-1005) in the earth frame, degrees"),
        ));
    }
    for k in ["sigma_roll_deg", "sigma_pitch_deg", "sigma_yaw_deg"] {
        f.push((
            k,
            number("1-sigma, degrees (null: the filter has no covariance)"),
        ));
    }
    for k in ["sigma_tilt_deg", "sigma_heading_deg"] {
        f.push((k, number("1-sigma of inclination and heading, degrees")));
    }
    for k in ["bias_x_dps", "bias_y_dps", "bias_z_dps"] {
        f.push((k, number("gyro-bias estimate, deg/s (null: not estimated)")));
    }
    for k in ["lin_acc_x_m_s2", "lin_acc_y_m_s2", "lin_acc_z_m_s2"] {
        f.push((k, number("gravity-free acceleration, sensor frame, m/s^2")));
    }
    for k in FLAG_NAMES {
        f.push((k, json!({"type": "integer", "enum": [0, 1]})));
    }
    f.push((
        "flags",
        json!({"type": "string", "description": "the flags set, comma separated"}),
    ));
    schema("orient.Attitude", "One estimate of orient's filter", &f)
}

/// The schema of `orient.ImuRaw` ([`raw_json`]) with the unit suffixes of `units`.
pub fn raw_schema(units: &RawUnits) -> String {
    let names = units.names();
    let mut f: Vec<(&str, Value)> = vec![(
        "t_s",
        json!({"type": "number", "description": "sample time, s"}),
    )];
    for n in &names {
        f.push((n.as_str(), number("as read, the unit in the name")));
    }
    f.push(("temp_c", number("sensor temperature, degrees C")));
    schema(
        "orient.ImuRaw",
        "One IMU sample as read (before calibration); mag null where the magnetometer has no new sample",
        &f,
    )
}

/// The schema of `foxglove.PointCloud` (Foxglove schema documentation: timestamp, frame_id,
/// pose, point_stride, fields of `foxglove.PackedElementField` with the `foxglove.NumericType`
/// numbers, data as base64).
pub const POINT_CLOUD_SCHEMA: &str = r#"{"title":"foxglove.PointCloud","description":"A collection of N-dimensional points","type":"object","properties":{"timestamp":{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}},"frame_id":{"type":"string"},"pose":{"title":"foxglove.Pose","type":"object","properties":{"position":{"title":"foxglove.Vector3","type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"orientation":{"title":"foxglove.Quaternion","type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}},"point_stride":{"type":"integer","minimum":0},"fields":{"type":"array","items":{"title":"foxglove.PackedElementField","type":"object","properties":{"name":{"type":"string"},"offset":{"type":"integer","minimum":0},"type":{"title":"foxglove.NumericType","type":"integer","description":"UNKNOWN 0, UINT8 1, INT8 2, UINT16 3, INT16 4, UINT32 5, INT32 6, FLOAT32 7, FLOAT64 8"}}}},"data":{"type":"string","contentEncoding":"base64"}}}"#;

/// `foxglove.NumericType` FLOAT32.
const FLOAT32: u32 = 7;

/// The five channels, the raw one with the unit suffixes of `units`.
pub fn channels(units: &RawUnits) -> Vec<Channel> {
    let ch = |id, topic: &str, name: &str, schema: String| Channel {
        id,
        topic: topic.into(),
        encoding: "json".into(),
        schema_name: name.into(),
        schema,
        schema_encoding: "jsonschema".into(),
    };
    vec![
        ch(
            TRANSFORM,
            TOPIC_TRANSFORM,
            "foxglove.FrameTransform",
            FRAME_TRANSFORM_SCHEMA.into(),
        ),
        ch(
            ATTITUDE,
            TOPIC_ATTITUDE,
            "orient.Attitude",
            attitude_schema(),
        ),
        ch(RAW, TOPIC_RAW, "orient.ImuRaw", raw_schema(units)),
        ch(
            MAG_POINTS,
            TOPIC_MAG_POINTS,
            "foxglove.PointCloud",
            POINT_CLOUD_SCHEMA.into(),
        ),
        ch(
            MAG_FRAME_CHANNEL,
            TOPIC_MAG_FRAME,
            "foxglove.FrameTransform",
            FRAME_TRANSFORM_SCHEMA.into(),
        ),
    ]
}

/// A time in s as the nanoseconds of the schemas and of *Message Data* (negative → 0).
pub fn stamp_ns(t_s: f64) -> i64 {
    (t_s * 1e9).round() as i64
}

fn timestamp(t_s: f64) -> Value {
    let ns = stamp_ns(t_s).max(0);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// The estimate `q` as the transform parent (the earth frame's name) → `imu_link`.
pub fn transform_json(t_s: f64, frame: EarthFrame, q: &UnitQuaternion<f64>) -> String {
    let q = q.quaternion();
    frame_transform_json(
        stamp_ns(t_s),
        parent_frame(frame),
        CHILD_FRAME,
        [q.i, q.j, q.k, q.w],
    )
}

/// One `orient.Attitude`.
pub fn attitude_json(t_s: f64, e: &Estimate<f64>) -> String {
    let mut m = Map::new();
    m.insert("timestamp".into(), timestamp(t_s));
    m.insert("t_s".into(), json!(t_s));
    m.insert("frame".into(), json!(e.frame.name()));
    for (k, v) in ["qw", "qx", "qy", "qz"].iter().zip(quat_to_wxyz(&e.q)) {
        m.insert(k.to_string(), json!(v));
    }
    let eu = Euler::from_quaternion(&e.q).to_degrees();
    for (k, v) in ["yaw_deg", "pitch_deg", "roll_deg"].iter().zip(eu) {
        m.insert(k.to_string(), json!(v));
    }
    let deg = |v: Option<f64>| v.map(f64::to_degrees);
    for (i, k) in ["sigma_roll_deg", "sigma_pitch_deg", "sigma_yaw_deg"]
        .iter()
        .enumerate()
    {
        m.insert(k.to_string(), json!(deg(e.sigma_rpy.map(|s| s[i]))));
    }
    for (i, k) in ["sigma_tilt_deg", "sigma_heading_deg"].iter().enumerate() {
        m.insert(
            k.to_string(),
            json!(deg(e.sigma_tilt_heading.map(|s| s[i]))),
        );
    }
    for (i, k) in ["bias_x_dps", "bias_y_dps", "bias_z_dps"]
        .iter()
        .enumerate()
    {
        m.insert(k.to_string(), json!(deg(e.gyro_bias.map(|b| b[i]))));
    }
    for (i, k) in ["lin_acc_x_m_s2", "lin_acc_y_m_s2", "lin_acc_z_m_s2"]
        .iter()
        .enumerate()
    {
        m.insert(k.to_string(), json!(e.lin_acc_body[i]));
    }
    let flags = flag_values(e);
    for (k, b) in FLAG_NAMES.iter().zip(flags) {
        m.insert(k.to_string(), json!(u8::from(b)));
    }
    let set: Vec<&str> = FLAG_NAMES
        .iter()
        .zip(flags)
        .filter(|(_, b)| *b)
        .map(|(k, _)| *k)
        .collect();
    m.insert("flags".into(), json!(set.join(",")));
    Value::Object(m).to_string()
}

/// One `orient.ImuRaw` with the field names of `units`.
pub fn raw_json(s: &ImuSample<f64>, units: &RawUnits) -> String {
    let names = units.names();
    let mut m = Map::new();
    m.insert("timestamp".into(), timestamp(s.t_s));
    m.insert("t_s".into(), json!(s.t_s));
    let mag = s.mag.map(|v| [v.x, v.y, v.z]);
    let values = [
        Some(s.gyr.x),
        Some(s.gyr.y),
        Some(s.gyr.z),
        Some(s.acc.x),
        Some(s.acc.y),
        Some(s.acc.z),
        mag.map(|v| v[0]),
        mag.map(|v| v[1]),
        mag.map(|v| v[2]),
    ];
    for (k, v) in names.iter().zip(values) {
        m.insert(k.clone(), json!(v));
    }
    m.insert("temp_c".into(), json!(s.temp_c));
    Value::Object(m).to_string()
}

/// A `foxglove.PointCloud` of `points` in [`MAG_FRAME`]: x, y, z as FLOAT32, 12 bytes a
/// point, little-endian, base64.
pub fn point_cloud_json(t_s: f64, points: &[[f64; 3]]) -> String {
    let mut data = Vec::with_capacity(points.len() * 12);
    for p in points {
        for v in p {
            data.extend_from_slice(&(*v as f32).to_le_bytes());
        }
    }
    json!({
        "timestamp": timestamp(t_s),
        "frame_id": MAG_FRAME,
        "pose": {
            "position": {"x": 0, "y": 0, "z": 0},
            "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}
        },
        "point_stride": 12,
        "fields": [
            {"name": "x", "offset": 0, "type": FLOAT32},
            {"name": "y", "offset": 4, "type": FLOAT32},
            {"name": "z", "offset": 8, "type": FLOAT32}
        ],
        "data": data_encoding::BASE64.encode(&data),
    })
    .to_string()
}

/// [`MAG_FRAME`] at the origin of the earth frame, unrotated.
pub fn mag_frame_json(t_s: f64, frame: EarthFrame) -> String {
    frame_transform_json(
        stamp_ns(t_s),
        parent_frame(frame),
        MAG_FRAME,
        [0.0, 0.0, 0.0, 1.0],
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use orient::Vector3;
    use orient::orient_io::log::{AccUnit, GyrUnit, MagUnit};

    fn parse(s: &str) -> Value {
        serde_json::from_str(s).unwrap()
    }

    #[test]
    fn every_schema_is_json_and_names_its_fields() {
        let units = RawUnits::default();
        for c in channels(&units) {
            let s = parse(&c.schema);
            assert_eq!(s["title"], c.schema_name.as_str(), "{}", c.topic);
            assert!(s["properties"]["timestamp"].is_object(), "{}", c.topic);
        }
        let raw = parse(&raw_schema(&units));
        for k in ["gyr_x_rad_s", "acc_z_m_s2", "mag_y_ut", "temp_c"] {
            assert!(raw["properties"][k].is_object(), "{k}");
        }
        let att = parse(&attitude_schema());
        for k in [
            "qw",
            "yaw_deg",
            "sigma_yaw_deg",
            "bias_z_dps",
            "mag_disturbed",
            "flags",
        ] {
            assert!(att["properties"][k].is_object(), "{k}");
        }
    }

    #[test]
    fn raw_units_follow_the_reader() {
        let counts = LogUnits {
            gyr: GyrUnit::Counts,
            acc: AccUnit::G,
            mag: MagUnit::Normalized,
            ..LogUnits::default()
        };
        let u = RawUnits::of_log(&counts);
        // g is converted to m/s² by the reader; counts and norm are passed through.
        assert_eq!((u.gyr, u.acc, u.mag), ("counts", "m_s2", "norm"));
        let s = ImuSample::new(
            1.5,
            Vector3::new(1.0, 2.0, 3.0),
            Vector3::new(4.0, 5.0, 6.0),
        );
        let v = parse(&raw_json(&s, &u));
        assert_eq!(v["gyr_y_counts"], 2.0);
        assert_eq!(v["acc_z_m_s2"], 6.0);
        assert!(v["mag_x_norm"].is_null());
        assert_eq!(v["timestamp"]["sec"], 1);
        assert_eq!(v["timestamp"]["nsec"], 500_000_000);
    }

    #[test]
    fn transform_is_x_y_z_w_of_the_sensor_to_earth_quaternion() {
        let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 0.3);
        let text = transform_json(2.25, EarthFrame::Enu, &q);
        let v = parse(&text);
        assert_eq!(v["parent_frame_id"], "map");
        assert_eq!(v["child_frame_id"], "imu_link");
        assert_eq!(crate::viewer::rotation_wxyz(&text), Some(quat_to_wxyz(&q)));
        assert_eq!(
            parse(&transform_json(0.0, EarthFrame::Ned, &q))["parent_frame_id"],
            "map_ned"
        );
    }

    #[test]
    fn point_cloud_data_decodes_to_the_points() {
        let pts = [[1.5, -2.0, 40.25], [0.0, 3.0, -1.0]];
        let v = parse(&point_cloud_json(3.0, &pts));
        assert_eq!(v["frame_id"], MAG_FRAME);
        assert_eq!(v["point_stride"], 12);
        assert_eq!(v["fields"][2]["name"], "z");
        assert_eq!(v["fields"][2]["type"], 7);
        let bytes = data_encoding::BASE64
            .decode(v["data"].as_str().unwrap().as_bytes())
            .unwrap();
        assert_eq!(bytes.len(), 24);
        let f = |i: usize| f32::from_le_bytes(bytes[4 * i..4 * i + 4].try_into().unwrap());
        assert_eq!(
            [f(0), f(1), f(2), f(3), f(4), f(5)],
            [1.5, -2.0, 40.25, 0.0, 3.0, -1.0]
        );
    }
}
