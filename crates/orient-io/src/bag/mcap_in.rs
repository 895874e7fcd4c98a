//! MCAP input: the container read with the `mcap` crate (MCAP specification, "Records":
//! Schema, Channel, Message, Chunk), the messages of the channels with a ROS schema orient reads
//! decoded by [`super::msgs`].
//!
//! A ROS 2 channel has `message_encoding` `cdr` and a schema of encoding `ros2msg` (or
//! `ros2idl`) named like `sensor_msgs/msg/Imu`; a ROS 1 channel (`ros1` encoding) decodes too.

use super::msgs::{Kind, Wire};
use super::{Collected, bag_error, fmt_ns};
use crate::log::LogError;
use std::path::Path;

/// Reads every message of `bytes` (a whole MCAP file).
pub fn collect(path: &Path, bytes: &[u8]) -> Result<Collected, LogError> {
    if !bytes.starts_with(super::MCAP_MAGIC) {
        return Err(bag_error(
            path,
            "not an MCAP file: it does not start with the MCAP magic bytes (0x89 `MCAP0` CR LF)",
        ));
    }
    let stream = mcap::MessageStream::new(bytes).map_err(|e| {
        bag_error(
            path,
            format!("not a readable MCAP file (at its start): {e}"),
        )
    })?;
    let mut c = Collected::default();
    let mut last_time = None;
    let mut types: std::collections::BTreeMap<u16, String> = std::collections::BTreeMap::new();
    // `n`: the messages read before this one.
    for (n, m) in stream.enumerate() {
        let m = m.map_err(|e| {
            let after = match last_time {
                Some(t) => format!("after message {n} (log time {})", fmt_ns(t)),
                None => "before the first message".into(),
            };
            bag_error(
                path,
                format!("the MCAP container is damaged or truncated {after}: {e}"),
            )
        })?;
        last_time = Some(m.log_time);
        let ch = &m.channel;
        // The type of each channel, registered once.
        let type_name = types.entry(ch.id).or_insert_with(|| {
            let t = ch
                .schema
                .as_ref()
                .map_or("(no schema)".to_string(), |s| s.name.clone());
            c.topic(&ch.topic, &t);
            t
        });
        let type_name = type_name.as_str();
        let wire = match ch.message_encoding.as_str() {
            "cdr" => Wire::Cdr,
            "ros1" => Wire::Ros1,
            other => {
                if Kind::of_type(type_name).is_some() {
                    c.fail(
                        &ch.topic,
                        format!(
                            "topic {} has message encoding `{other}`: orient reads `cdr` (ROS 2) \
                             and `ros1`",
                            ch.topic
                        ),
                    );
                }
                continue;
            }
        };
        c.message(&ch.topic, type_name, wire, m.log_time, &m.data);
    }
    Ok(c)
}
