//! The ROS messages orient reads and writes, decoded from ROS 2 CDR and ROS 1 serialization,
//! and their definitions (the `ros2msg` schema text an MCAP channel carries).
//!
//! Field layouts from the ROS interface definitions: `std_msgs/Header` (ROS 2: `stamp` of
//! type `builtin_interfaces/Time` = `int32 sec`, `uint32 nanosec`, then `string frame_id`;
//! ROS 1: `uint32 seq`, `time stamp` = `uint32 secs`, `uint32 nsecs`, `string frame_id`),
//! `sensor_msgs/Imu` (header, `geometry_msgs/Quaternion orientation` in x, y, z, w order,
//! `float64[9] orientation_covariance`, `geometry_msgs/Vector3 angular_velocity`, its
//! covariance, `linear_acceleration`, its covariance), `sensor_msgs/MagneticField` (header,
//! `magnetic_field` in tesla, its covariance) and `sensor_msgs/Temperature` (header,
//! `float64 temperature` in °C, `float64 variance`). ROS 1 serialization (ROS wiki,
//! *roscpp/Overview/MessagesSerializationAndAdaptingTypes*, *msg*) is the fields in order,
//! little endian, without padding, strings as `uint32` length and bytes (no NUL).

use super::cdr::{CdrError, CdrReader, CdrWriter};

/// Which message a topic carries, as far as orient reads it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Kind {
    /// `sensor_msgs/msg/Imu`.
    Imu,
    /// `sensor_msgs/msg/MagneticField`.
    Mag,
    /// `sensor_msgs/msg/Temperature`.
    Temp,
}

impl Kind {
    /// The kind of a ROS type name (`sensor_msgs/msg/Imu` in ROS 2, `sensor_msgs/Imu` in ROS 1).
    pub fn of_type(name: &str) -> Option<Self> {
        match name.trim() {
            "sensor_msgs/msg/Imu" | "sensor_msgs/Imu" => Some(Self::Imu),
            "sensor_msgs/msg/MagneticField" | "sensor_msgs/MagneticField" => Some(Self::Mag),
            "sensor_msgs/msg/Temperature" | "sensor_msgs/Temperature" => Some(Self::Temp),
            _ => None,
        }
    }

    /// The ROS 2 type name.
    pub fn ros2_name(self) -> &'static str {
        match self {
            Self::Imu => "sensor_msgs/msg/Imu",
            Self::Mag => "sensor_msgs/msg/MagneticField",
            Self::Temp => "sensor_msgs/msg/Temperature",
        }
    }
}

/// How a payload is serialized.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wire {
    /// ROS 2: CDR with encapsulation header.
    Cdr,
    /// ROS 1: plain little endian.
    Ros1,
}

/// What orient takes from one message: the header stamp and the values (SI units: rad/s and
/// m/s² for `Imu`, tesla for `MagneticField`, °C in `a[0]` for `Temperature`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decoded {
    /// Header stamp, ns since the epoch of the recording's clock.
    pub stamp_ns: i64,
    /// `Imu`: angular velocity; `MagneticField`: the field; `Temperature`: `[t, var, 0]`.
    pub a: [f64; 3],
    /// `Imu`: linear acceleration; otherwise zero.
    pub b: [f64; 3],
}

/// A reader of either wire format with the calls the message layouts need.
enum Fields<'a> {
    Cdr(CdrReader<'a>),
    Ros1 { buf: &'a [u8], pos: usize },
}

impl Fields<'_> {
    fn take<const N: usize>(&mut self, what: &str) -> Result<[u8; N], CdrError> {
        match self {
            Fields::Cdr(_) => unreachable!("CDR reads go through CdrReader"),
            Fields::Ros1 { buf, pos } => {
                let end = *pos + N;
                if end > buf.len() {
                    return Err(CdrError {
                        offset: *pos,
                        message: format!("the message ends ({} bytes) before {what}", buf.len()),
                    });
                }
                let mut a = [0u8; N];
                a.copy_from_slice(&buf[*pos..end]);
                *pos = end;
                Ok(a)
            }
        }
    }

    fn f64(&mut self, what: &str) -> Result<f64, CdrError> {
        match self {
            Fields::Cdr(r) => r.f64(what),
            Fields::Ros1 { .. } => self.take::<8>(what).map(f64::from_le_bytes),
        }
    }

    fn u32(&mut self, what: &str) -> Result<u32, CdrError> {
        match self {
            Fields::Cdr(r) => r.u32(what),
            Fields::Ros1 { .. } => self.take::<4>(what).map(u32::from_le_bytes),
        }
    }

    fn vec3(&mut self, what: &str) -> Result<[f64; 3], CdrError> {
        Ok([self.f64(what)?, self.f64(what)?, self.f64(what)?])
    }

    fn skip_f64s(&mut self, n: usize, what: &str) -> Result<(), CdrError> {
        for _ in 0..n {
            self.f64(what)?;
        }
        Ok(())
    }

    /// The header; returns the stamp in ns.
    fn header(&mut self) -> Result<i64, CdrError> {
        match self {
            Fields::Cdr(r) => {
                let sec = r.i32("header.stamp.sec")?;
                let nsec = r.u32("header.stamp.nanosec")?;
                r.string("header.frame_id")?;
                Ok(i64::from(sec) * 1_000_000_000 + i64::from(nsec))
            }
            Fields::Ros1 { .. } => {
                self.u32("header.seq")?;
                let sec = self.u32("header.stamp.secs")?;
                let nsec = self.u32("header.stamp.nsecs")?;
                let n = self.u32("header.frame_id")? as usize;
                let Fields::Ros1 { buf, pos } = self else {
                    unreachable!()
                };
                if *pos + n > buf.len() {
                    return Err(CdrError {
                        offset: *pos,
                        message: format!(
                            "header.frame_id: string length {n} exceeds the message ({} bytes)",
                            buf.len()
                        ),
                    });
                }
                *pos += n;
                Ok(i64::from(sec) * 1_000_000_000 + i64::from(nsec))
            }
        }
    }

    fn remaining(&self) -> usize {
        match self {
            Fields::Cdr(r) => r.remaining(),
            Fields::Ros1 { buf, pos } => buf.len().saturating_sub(*pos),
        }
    }
}

/// Decodes one message of `kind`.
pub fn decode(kind: Kind, wire: Wire, data: &[u8]) -> Result<Decoded, CdrError> {
    let mut f = match wire {
        Wire::Cdr => Fields::Cdr(CdrReader::new(data)?),
        Wire::Ros1 => Fields::Ros1 { buf: data, pos: 0 },
    };
    let stamp_ns = f.header()?;
    let (a, b) = match kind {
        Kind::Imu => {
            f.skip_f64s(4, "orientation")?;
            f.skip_f64s(9, "orientation_covariance")?;
            let g = f.vec3("angular_velocity")?;
            f.skip_f64s(9, "angular_velocity_covariance")?;
            let acc = f.vec3("linear_acceleration")?;
            f.skip_f64s(9, "linear_acceleration_covariance")?;
            (g, acc)
        }
        Kind::Mag => {
            let m = f.vec3("magnetic_field")?;
            f.skip_f64s(9, "magnetic_field_covariance")?;
            (m, [0.0; 3])
        }
        Kind::Temp => {
            let t = f.f64("temperature")?;
            let v = f.f64("variance")?;
            ([t, v, 0.0], [0.0; 3])
        }
    };
    // CDR may pad the end to a multiple of 4 (or 8); anything longer is another type.
    if f.remaining() >= 8 {
        return Err(CdrError {
            offset: data.len() - f.remaining(),
            message: format!(
                "{} bytes left after the last field of {}: not this message type",
                f.remaining(),
                kind.ros2_name()
            ),
        });
    }
    Ok(Decoded { stamp_ns, a, b })
}

/// The fields of a `sensor_msgs/msg/Imu` to write.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuMsg<'a> {
    /// Header stamp, ns.
    pub stamp_ns: i64,
    /// Header frame id.
    pub frame_id: &'a str,
    /// Orientation, **x, y, z, w** (the message's order).
    pub orientation_xyzw: [f64; 4],
    /// Row-major 3×3 covariance of the orientation (about x, y, z), rad².
    pub orientation_covariance: [f64; 9],
    /// rad/s.
    pub angular_velocity: [f64; 3],
    /// rad²/s², all zero = unknown.
    pub angular_velocity_covariance: [f64; 9],
    /// m/s².
    pub linear_acceleration: [f64; 3],
    /// m²/s⁴, all zero = unknown.
    pub linear_acceleration_covariance: [f64; 9],
}

/// Writes a ROS 2 `std_msgs/msg/Header`.
pub fn write_header(w: &mut CdrWriter, stamp_ns: i64, frame_id: &str) {
    let sec = stamp_ns.div_euclid(1_000_000_000);
    let nsec = stamp_ns.rem_euclid(1_000_000_000);
    w.i32(sec.clamp(i64::from(i32::MIN), i64::from(i32::MAX)) as i32);
    w.u32(nsec as u32);
    w.string(frame_id);
}

impl ImuMsg<'_> {
    /// The CDR payload.
    pub fn encode(&self) -> Vec<u8> {
        let mut w = CdrWriter::new();
        write_header(&mut w, self.stamp_ns, self.frame_id);
        let all = [
            &self.orientation_xyzw[..],
            &self.orientation_covariance,
            &self.angular_velocity,
            &self.angular_velocity_covariance,
            &self.linear_acceleration,
            &self.linear_acceleration_covariance,
        ];
        for v in all.into_iter().flatten() {
            w.f64(*v);
        }
        w.into_bytes()
    }
}

/// A `diagnostic_msgs/msg/DiagnosticArray` with one `DiagnosticStatus` (level, name, message,
/// hardware id, key/value pairs).
pub fn encode_diagnostics(
    stamp_ns: i64,
    frame_id: &str,
    level: u8,
    name: &str,
    message: &str,
    values: &[(&str, String)],
) -> Vec<u8> {
    let mut w = CdrWriter::new();
    write_header(&mut w, stamp_ns, frame_id);
    w.u32(1);
    w.u8(level);
    w.string(name);
    w.string(message);
    w.string("orient");
    w.u32(values.len() as u32);
    for (k, v) in values {
        w.string(k);
        w.string(v);
    }
    w.into_bytes()
}

const SEP: &str =
    "================================================================================\n";

const HEADER_DEF: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const TIME_DEF: &str = "int32 sec\nuint32 nanosec\n";
const QUAT_DEF: &str = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
const VEC3_DEF: &str = "float64 x\nfloat64 y\nfloat64 z\n";

fn with_deps(top: &str, deps: &[(&str, &str)]) -> String {
    let mut s = top.to_string();
    for (name, def) in deps {
        s.push_str(SEP);
        s.push_str("MSG: ");
        s.push_str(name);
        s.push('\n');
        s.push_str(def);
    }
    s
}

/// The `ros2msg` definition of `sensor_msgs/msg/Imu` with its dependencies.
pub fn imu_schema() -> String {
    with_deps(
        "std_msgs/Header header\n\
         geometry_msgs/Quaternion orientation\n\
         float64[9] orientation_covariance\n\
         geometry_msgs/Vector3 angular_velocity\n\
         float64[9] angular_velocity_covariance\n\
         geometry_msgs/Vector3 linear_acceleration\n\
         float64[9] linear_acceleration_covariance\n",
        &[
            ("std_msgs/Header", HEADER_DEF),
            ("builtin_interfaces/Time", TIME_DEF),
            ("geometry_msgs/Quaternion", QUAT_DEF),
            ("geometry_msgs/Vector3", VEC3_DEF),
        ],
    )
}

/// The `ros2msg` definition of `diagnostic_msgs/msg/DiagnosticArray` with its dependencies.
pub fn diagnostics_schema() -> String {
    with_deps(
        "std_msgs/Header header\nDiagnosticStatus[] status\n",
        &[
            ("std_msgs/Header", HEADER_DEF),
            ("builtin_interfaces/Time", TIME_DEF),
            (
                "diagnostic_msgs/DiagnosticStatus",
                "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\nstring name\n\
                 string message\nstring hardware_id\nKeyValue[] values\n",
            ),
            ("diagnostic_msgs/KeyValue", "string key\nstring value\n"),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn imu_round_trip_and_field_order() {
        let m = ImuMsg {
            stamp_ns: 1_700_000_000_123_456_789,
            frame_id: "imu_link",
            orientation_xyzw: [0.1, 0.2, 0.3, 0.9],
            orientation_covariance: [1e-4, 0.0, 0.0, 0.0, 2e-4, 0.0, 0.0, 0.0, 3e-4],
            angular_velocity: [0.5, -0.25, 2.0],
            angular_velocity_covariance: [0.0; 9],
            linear_acceleration: [0.0, 0.1, 9.81],
            linear_acceleration_covariance: [0.0; 9],
        };
        let b = m.encode();
        // Header: sec 4..8, nanosec 8..12, frame_id length 12..16, "imu_link\0" 16..25; the
        // float64 align to 8 counted from byte 4 → orientation.x at 28.
        assert_eq!(&b[0..4], &[0, 1, 0, 0]);
        assert_eq!(&b[28..36], &0.1f64.to_le_bytes(), "orientation.x first");
        assert_eq!(&b[52..60], &0.9f64.to_le_bytes(), "orientation.w fourth");
        let d = decode(Kind::Imu, Wire::Cdr, &b).unwrap();
        assert_eq!(d.stamp_ns, m.stamp_ns);
        assert_eq!(d.a, m.angular_velocity);
        assert_eq!(d.b, m.linear_acceleration);
        // A MagneticField read as an Imu runs out of bytes; an Imu read as a MagneticField
        // has bytes left over.
        assert!(decode(Kind::Mag, Wire::Cdr, &b).is_err());
        assert!(decode(Kind::Imu, Wire::Cdr, &b[..100]).is_err());
    }

    #[test]
    fn ros1_layout() {
        let mut b = Vec::new();
        b.extend_from_slice(&7u32.to_le_bytes());
        b.extend_from_slice(&12u32.to_le_bytes());
        b.extend_from_slice(&500u32.to_le_bytes());
        b.extend_from_slice(&3u32.to_le_bytes());
        b.extend_from_slice(b"mag");
        for v in [20e-6, -5e-6, 40e-6] {
            b.extend_from_slice(&f64::to_le_bytes(v));
        }
        for _ in 0..9 {
            b.extend_from_slice(&0f64.to_le_bytes());
        }
        let d = decode(Kind::Mag, Wire::Ros1, &b).unwrap();
        assert_eq!(d.stamp_ns, 12_000_000_500);
        assert_eq!(d.a, [20e-6, -5e-6, 40e-6]);
    }
}
