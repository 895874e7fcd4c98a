//! ROS 1 bag files, format 2.0, read from the format description (ROS wiki, *Bags/Format/2.0*).
//!
//! After the line `#ROSBAG V2.0\n` the file is a sequence of records, each
//! `header_len: u32`, the header (fields `field_len: u32` then `name=value`), `data_len: u32`,
//! the data; all integers little endian. The header field `op` (one byte) gives the record:
//! `0x03` bag header, `0x05` chunk (fields `compression` = `none` | `bz2` | `lz4`, `size`; the data
//! holds more records, compressed), `0x07` connection (field `conn`, `topic`; the data is the
//! connection header with `type`, `md5sum`, `message_definition`), `0x02` message data (fields
//! `conn`, `time` = secs, nsecs as two u32), `0x04` index data and `0x06` chunk info (skipped:
//! the file is read front to back). Messages are in ROS 1 serialization ([`super::msgs`]).

use super::msgs::Wire;
use super::{Collected, bag_error, fmt_ns};
use crate::log::LogError;
use std::collections::BTreeMap;
use std::io::Read;
use std::path::Path;

const OP_MSG_DATA: u8 = 0x02;
const OP_CHUNK: u8 = 0x05;
const OP_CONNECTION: u8 = 0x07;

struct Conn {
    topic: String,
    type_name: String,
}

/// Reads every message of `bytes` (a whole ROS 1 bag).
pub fn collect(path: &Path, bytes: &[u8]) -> Result<Collected, LogError> {
    let Some(body) = bytes.strip_prefix(super::ROS1_MAGIC) else {
        return Err(bag_error(
            path,
            "not a ROS 1 bag 2.0 (no `#ROSBAG V2.0` line)",
        ));
    };
    let mut st = State {
        path,
        conns: BTreeMap::new(),
        c: Collected::default(),
        n: 0,
        last_ns: None,
    };
    st.records(body, super::ROS1_MAGIC.len(), None)?;
    Ok(st.c)
}

struct State<'a> {
    path: &'a Path,
    conns: BTreeMap<u32, Conn>,
    c: Collected,
    n: u64,
    last_ns: Option<u64>,
}

/// The header fields of a record.
fn fields(h: &[u8]) -> Option<BTreeMap<&str, &[u8]>> {
    let mut out = BTreeMap::new();
    let mut p = 0;
    while p < h.len() {
        let len = u32::from_le_bytes(h.get(p..p + 4)?.try_into().ok()?) as usize;
        let f = h.get(p + 4..p + 4 + len)?;
        let eq = f.iter().position(|&b| b == b'=')?;
        out.insert(std::str::from_utf8(&f[..eq]).ok()?, &f[eq + 1..]);
        p += 4 + len;
    }
    Some(out)
}

fn u32_field(f: &BTreeMap<&str, &[u8]>, k: &str) -> Option<u32> {
    Some(u32::from_le_bytes(f.get(k)?.get(..4)?.try_into().ok()?))
}

impl State<'_> {
    fn where_(&self, offset: usize, chunk: Option<usize>) -> String {
        let inside = chunk.map_or(String::new(), |c| format!(" in the chunk at byte {c}"));
        let after = match self.last_ns {
            Some(t) => format!(", after message {} (log time {})", self.n, fmt_ns(t)),
            None => String::new(),
        };
        format!("record at byte {offset}{inside}{after}")
    }

    /// The records of `buf`, which starts at `base` of the file (or of a chunk's data).
    fn records(&mut self, buf: &[u8], base: usize, chunk: Option<usize>) -> Result<(), LogError> {
        let mut p = 0;
        while p < buf.len() {
            let at = base + p;
            let bad = |s: &Self, what: &str| {
                bag_error(
                    s.path,
                    format!(
                        "{}: {what} (the file is truncated or damaged)",
                        s.where_(at, chunk)
                    ),
                )
            };
            let read_u32 = |q: usize| -> Option<usize> {
                Some(u32::from_le_bytes(buf.get(q..q + 4)?.try_into().ok()?) as usize)
            };
            let Some(hl) = read_u32(p) else {
                return Err(bad(self, "the record header length is cut off"));
            };
            let Some(h) = buf.get(p + 4..p + 4 + hl) else {
                return Err(bad(self, "the record header is cut off"));
            };
            let Some(dl) = read_u32(p + 4 + hl) else {
                return Err(bad(self, "the record data length is cut off"));
            };
            let Some(data) = buf.get(p + 8 + hl..p + 8 + hl + dl) else {
                return Err(bad(self, "the record data is cut off"));
            };
            let Some(f) = fields(h) else {
                return Err(bad(self, "the record header does not parse"));
            };
            let op = f.get("op").and_then(|v| v.first()).copied();
            match op {
                Some(OP_CHUNK) => {
                    let comp = f
                        .get("compression")
                        .map_or("none".into(), |v| String::from_utf8_lossy(v).into_owned());
                    let size = u32_field(&f, "size").unwrap_or(0) as usize;
                    let plain = match comp.as_str() {
                        "none" => data.to_vec(),
                        "lz4" => {
                            let mut out = Vec::with_capacity(size);
                            lz4::Decoder::new(data)
                                .and_then(|mut d| d.read_to_end(&mut out))
                                .map_err(|e| bad(self, &format!("lz4 chunk: {e}")))?;
                            out
                        }
                        other => {
                            return Err(bag_error(
                                self.path,
                                format!(
                                    "{}: chunk compression `{other}` is not read (orient reads \
                                     none and lz4): `rosbag decompress` the file, or convert it \
                                     to MCAP",
                                    self.where_(at, chunk)
                                ),
                            ));
                        }
                    };
                    self.records(&plain, 0, Some(at))?;
                }
                Some(OP_CONNECTION) => {
                    let (Some(id), Some(topic)) = (u32_field(&f, "conn"), f.get("topic")) else {
                        return Err(bad(self, "a connection record without conn or topic"));
                    };
                    let ch = fields(data).unwrap_or_default();
                    let type_name = ch.get("type").map_or("(no type)".into(), |t| {
                        String::from_utf8_lossy(t).into_owned()
                    });
                    let topic = String::from_utf8_lossy(topic).into_owned();
                    self.c.topic(&topic, &type_name);
                    self.conns.insert(id, Conn { topic, type_name });
                }
                Some(OP_MSG_DATA) => {
                    let id = u32_field(&f, "conn");
                    let time = f.get("time").filter(|t| t.len() >= 8).map(|t| {
                        let s = u32::from_le_bytes(t[..4].try_into().unwrap_or_default());
                        let ns = u32::from_le_bytes(t[4..8].try_into().unwrap_or_default());
                        u64::from(s) * 1_000_000_000 + u64::from(ns)
                    });
                    let (Some(id), Some(t)) = (id, time) else {
                        return Err(bad(self, "a message record without conn or time"));
                    };
                    let Some(conn) = self.conns.get(&id) else {
                        return Err(bad(
                            self,
                            &format!("a message of connection {id}, never declared"),
                        ));
                    };
                    self.n += 1;
                    self.last_ns = Some(t);
                    let (topic, ty) = (conn.topic.clone(), conn.type_name.clone());
                    self.c.message(&topic, &ty, Wire::Ros1, t, data);
                }
                _ => {}
            }
            p += 8 + hl + dl;
        }
        Ok(())
    }
}
