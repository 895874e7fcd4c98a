//! MCAP input: the container read with the `mcap` crate (MCAP specification, "Records":
//! Schema, Channel, Message, Chunk), the messages of the channels with a ROS schema orient reads
//! decoded by [`super::msgs`].
//!
//! A ROS 2 channel has `message_encoding` `cdr` and a schema of encoding `ros2msg` (or
//! `ros2idl`) named like `sensor_msgs/msg/Imu`; a ROS 1 channel (`ros1` encoding) decodes too.

use super::msgs::{Kind, Wire};
use super::{Collected, bag_error, fmt_ns};
use crate::log::LogError;
use std::collections::BTreeMap;
use std::path::Path;

/// Reads every message of `bytes` (a whole MCAP file).
///
/// The records are read with the `mcap` crate's sans-io linear reader (chunks decompressed
/// and their CRCs checked) with a limit on a record's length, so that a damaged length field
/// is an error, not an allocation of exabytes.
pub fn collect(path: &Path, bytes: &[u8]) -> Result<Collected, LogError> {
    use mcap::records::Record;
    use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
    if !bytes.starts_with(super::MCAP_MAGIC) {
        return Err(bag_error(
            path,
            "not an MCAP file: it does not start with the MCAP magic bytes (0x89 `MCAP0` CR LF)",
        ));
    }
    check_chunks(path, bytes)?;
    let limit = (bytes.len().saturating_mul(100)).clamp(1 << 26, MAX_CHUNK as usize);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default().with_record_length_limit(limit),
    );
    let mut c = Collected::default();
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    // Channel id → topic, type name, message encoding.
    let mut channels: BTreeMap<u16, (String, String, String)> = BTreeMap::new();
    let mut rest = bytes;
    let mut n = 0u64;
    let mut last_time = None;
    let damaged = |n: u64, last: Option<u64>, e: &dyn std::fmt::Display| {
        let after = match last {
            Some(t) => format!("after message {n} (log time {})", fmt_ns(t)),
            None => "before the first message".into(),
        };
        bag_error(
            path,
            format!("the MCAP container is damaged or truncated {after}: {e}"),
        )
    };
    while let Some(event) = reader.next_event() {
        let event = event.map_err(|e| damaged(n, last_time, &e))?;
        let (opcode, data) = match event {
            LinearReadEvent::ReadRequest(need) => {
                let k = need.min(rest.len());
                reader.insert(k).copy_from_slice(&rest[..k]);
                reader.notify_read(k);
                rest = &rest[k..];
                continue;
            }
            LinearReadEvent::Record { data, opcode } => (opcode, data),
        };
        let record = mcap::parse_record(opcode, data).map_err(|e| damaged(n, last_time, &e))?;
        match record {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            Record::Channel(ch) => {
                let type_name = schemas
                    .get(&ch.schema_id)
                    .cloned()
                    .unwrap_or_else(|| "(no schema)".into());
                c.topic(&ch.topic, &type_name);
                channels.insert(ch.id, (ch.topic, type_name, ch.message_encoding));
            }
            Record::Message { header, data } => {
                n += 1;
                last_time = Some(header.log_time);
                let Some((topic, type_name, encoding)) = channels.get(&header.channel_id) else {
                    return Err(damaged(
                        n - 1,
                        last_time,
                        &format!(
                            "message {n} names channel {}, never declared",
                            header.channel_id
                        ),
                    ));
                };
                let wire = match encoding.as_str() {
                    "cdr" => Wire::Cdr,
                    "ros1" => Wire::Ros1,
                    other => {
                        if Kind::of_type(type_name).is_some() {
                            c.fail(
                                topic,
                                format!(
                                    "topic {topic} has message encoding `{other}`: orient reads \
                                     `cdr` (ROS 2) and `ros1`"
                                ),
                            );
                        }
                        continue;
                    }
                };
                c.message(topic, type_name, wire, header.log_time, &data);
            }
            _ => {}
        }
    }
    Ok(c)
}

/// A chunk may claim at most this many uncompressed bytes.
const MAX_CHUNK: u64 = 1 << 30;

/// Checks every chunk's stated uncompressed size before anything is decompressed: the reader
/// allocates what a chunk header claims, and a damaged header claiming exabytes would abort the
/// process instead of giving an error.
fn check_chunks(path: &Path, bytes: &[u8]) -> Result<(), LogError> {
    let Ok(records) = mcap::read::LinearReader::new(bytes) else {
        // MessageStream reports the damage, located.
        return Ok(());
    };
    for (k, r) in records.enumerate() {
        let Ok(r) = r else {
            return Ok(());
        };
        if let mcap::records::Record::Chunk { header, data } = r {
            let size = header.uncompressed_size;
            let stored = data.len() as u64;
            let bad = size > MAX_CHUNK || (header.compression.is_empty() && size != stored);
            if bad {
                return Err(bag_error(
                    path,
                    format!(
                        "the MCAP container is damaged: record {} is a chunk of {stored} bytes \
                         ({}) claiming {size} bytes uncompressed",
                        k + 1,
                        if header.compression.is_empty() {
                            "uncompressed"
                        } else {
                            header.compression.as_str()
                        }
                    ),
                ));
            }
        }
    }
    Ok(())
}
