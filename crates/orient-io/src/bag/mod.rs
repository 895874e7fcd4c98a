//! Robot recordings as logs: ROS 2 bags (MCAP with CDR messages; sqlite3 `.db3`) and ROS 1
//! `.bag` files, read without a ROS installation, plus the MCAP writer of `orient fuse`.
//!
//! [`crate::log::LogReader::open`] comes here when the file is a bag ([`detect`]: the
//! extension `.mcap`, `.db3`, `.bag`, or the magic bytes), so every command that reads a log
//! reads a bag too, and gets the same [`crate::log::Record`]s:
//!
//! | message | gives | unit conversion |
//! |---|---|---|
//! | `sensor_msgs/msg/Imu` (`sensor_msgs/Imu` in ROS 1) | time (header stamp), gyro (`angular_velocity`), accelerometer (`linear_acceleration`) | none: rad/s, m/s² |
//! | `sensor_msgs/msg/MagneticField` | magnetometer | T → µT (× 10⁶) |
//! | `sensor_msgs/msg/Temperature` | temperature | none: °C |
//!
//! One IMU message is one row; `Record::line` is its 1-based number on the IMU topic. The time
//! is the header stamp (`sec + nanosec·10⁻⁹`), not the recording's log time. Magnetometer and
//! temperature messages at their own rate are merged by stamp as the CSV reader has
//! lower-rate columns: each lands on the first IMU row whose stamp is at or after its own
//! (the later one wins when two fall before the same row); rows without one have none.
//!
//! Topics: [`crate::log::ReadOptions::imu_topic`] / `mag_topic` name them; by default the
//! only topic of each type is taken, and two of one type are an error listing them. No IMU
//! topic is an error; no magnetometer topic means a log without magnetometer. Temperature is
//! taken when exactly one `Temperature` topic exists.
//!
//! Errors ([`crate::log::LogError::Bag`]) name the file, and where they concern a message the
//! topic, its number on the topic and its log time: a truncated or corrupt container, a topic
//! of another type than the option asks for, a payload that does not decode as its type, a
//! stamp that does not increase.
//!
//! The whole file is read into memory (sqlite: queried) and the messages of the types above
//! decoded on open (a few tens of bytes a message kept); the rows then stream from there.
//!
//! Containers: [`mcap_in`] (the `mcap` crate; CDR and `ros1` message encodings; chunks
//! uncompressed, zstd or lz4), [`sqlite`] (rosbag2's sqlite3 storage), [`ros1`] (bag format
//! 2.0, chunks uncompressed or lz4; bz2 is refused with a hint).

pub mod cdr;
pub mod mcap_in;
pub mod mcap_out;
pub mod msgs;
pub mod ros1;
pub mod sqlite;

use crate::log::LogError;
use msgs::{Decoded, Kind, Wire};
use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The recording formats read here.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BagFormat {
    /// MCAP (ROS 2 with the `mcap` storage, Foxglove).
    Mcap,
    /// ROS 2 sqlite3 storage (`.db3`).
    Sqlite,
    /// ROS 1 bag format 2.0.
    Ros1,
}

impl BagFormat {
    /// Its name in messages.
    pub fn name(self) -> &'static str {
        match self {
            Self::Mcap => "MCAP",
            Self::Sqlite => "ROS 2 sqlite3 bag",
            Self::Ros1 => "ROS 1 bag",
        }
    }
}

/// The MCAP magic (MCAP specification, "Magic"): `0x89 M C A P 0 \r \n`.
pub const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";
/// The first bytes of an sqlite3 database file (sqlite file format, "The Database Header").
pub const SQLITE_MAGIC: &[u8] = b"SQLite format 3\0";
/// The first line of a ROS 1 bag (ROS wiki, *Bags/Format/2.0*).
pub const ROS1_MAGIC: &[u8] = b"#ROSBAG V2.0\n";

/// The bag files (`*.mcap`, `*.db3`) of a rosbag2 directory (the folder `ros2 bag record`
/// writes, with `metadata.yaml`), sorted.
fn files_in_dir(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.is_file()
                && p.extension().and_then(|e| e.to_str()).is_some_and(|e| {
                    e.eq_ignore_ascii_case("mcap") || e.eq_ignore_ascii_case("db3")
                })
        })
        .collect();
    v.sort();
    v
}

/// Which bag format `path` is: by its first bytes, or failing that (an empty or unreadable
/// file, or one that is not a regular file: a pipe is never read ahead) by its extension; for a
/// directory, that of the bag files in it (a rosbag2 folder);
/// `None` for anything else (a CSV log).
pub fn detect(path: &Path) -> Option<BagFormat> {
    if path.is_dir() {
        return files_in_dir(path).first().and_then(|f| detect(f));
    }
    let mut head = [0u8; 16];
    // Only a regular file is peeked at: reading a FIFO or a terminal would take its bytes
    // from the CSV reader (or block).
    // The file is not even opened otherwise: opening a FIFO waits for its writer and closing
    // it again would leave the writer with a broken pipe before the CSV reader opens it.
    let regular = std::fs::metadata(path).is_ok_and(|m| m.is_file());
    let peeked = if !regular {
        Ok(0)
    } else {
        std::fs::File::open(path).and_then(|mut f| {
            let mut n = 0;
            while n < head.len() {
                let k = f.read(&mut head[n..])?;
                if k == 0 {
                    break;
                }
                n += k;
            }
            Ok(n)
        })
    };
    let n = peeked.unwrap_or(0);
    let head = &head[..n];
    if head.starts_with(MCAP_MAGIC) {
        return Some(BagFormat::Mcap);
    }
    if head.starts_with(SQLITE_MAGIC) {
        return Some(BagFormat::Sqlite);
    }
    if head.starts_with(ROS1_MAGIC) {
        return Some(BagFormat::Ros1);
    }
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "mcap" => Some(BagFormat::Mcap),
        "db3" => Some(BagFormat::Sqlite),
        "bag" => Some(BagFormat::Ros1),
        _ => None,
    }
}

/// A topic of the recording.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Topic {
    /// Its name, e.g. `/imu/data_raw`.
    pub name: String,
    /// Its message type as the file states it, e.g. `sensor_msgs/msg/Imu`.
    pub type_name: String,
}

/// One sample of a chosen topic.
#[derive(Clone, Copy, Debug)]
struct Stamped {
    /// 1-based number on its topic.
    index: u64,
    log_time_ns: u64,
    d: Decoded,
}

/// What a container reader delivers: the topics, and the decoded messages of every topic of a
/// type orient reads (decode errors kept per topic, raised only if the topic is chosen).
#[derive(Default)]
pub struct Collected {
    topics: Vec<Topic>,
    by_topic: BTreeMap<String, Vec<Stamped>>,
    errors: BTreeMap<String, String>,
    counts: BTreeMap<String, u64>,
}

impl Collected {
    /// Registers a topic (once).
    pub fn topic(&mut self, name: &str, type_name: &str) {
        if !self.topics.iter().any(|t| t.name == name) {
            self.topics.push(Topic {
                name: name.to_string(),
                type_name: type_name.to_string(),
            });
        }
    }

    /// Marks `topic` unreadable (raised only if it is chosen).
    pub fn fail(&mut self, topic: &str, message: String) {
        self.errors.entry(topic.to_string()).or_insert(message);
    }

    /// One message on `topic` of type `type_name`, serialized as `wire`.
    pub fn message(
        &mut self,
        topic: &str,
        type_name: &str,
        wire: Wire,
        log_time_ns: u64,
        data: &[u8],
    ) {
        // (No allocation per message: the topic's key is made once.)
        let index = match self.counts.get_mut(topic) {
            Some(n) => {
                *n += 1;
                *n
            }
            None => {
                self.counts.insert(topic.to_string(), 1);
                1
            }
        };
        let Some(kind) = Kind::of_type(type_name) else {
            return;
        };
        if self.errors.contains_key(topic) {
            return;
        }
        match msgs::decode(kind, wire, data) {
            Ok(d) => {
                let s = Stamped {
                    index,
                    log_time_ns,
                    d,
                };
                match self.by_topic.get_mut(topic) {
                    Some(v) => v.push(s),
                    None => {
                        self.by_topic.insert(topic.to_string(), vec![s]);
                    }
                }
            }
            Err(e) => {
                self.errors.insert(
                    topic.to_string(),
                    format!(
                        "message {index} on {topic} (log time {}): does not decode as {}: {e}",
                        fmt_ns(log_time_ns),
                        kind.ros2_name()
                    ),
                );
            }
        }
    }
}

/// A time in ns as seconds with 9 decimals.
pub fn fmt_ns(ns: u64) -> String {
    format!("{}.{:09} s", ns / 1_000_000_000, ns % 1_000_000_000)
}

/// The rows of a bag: what [`crate::log::LogReader`] iterates.
#[derive(Debug)]
pub struct BagLog {
    /// The format.
    pub format: BagFormat,
    /// All topics of the file.
    pub topics: Vec<Topic>,
    /// The IMU topic read.
    pub imu_topic: String,
    /// The magnetometer topic read, if any.
    pub mag_topic: Option<String>,
    /// The temperature topic read, if any.
    pub temp_topic: Option<String>,
    /// Rows: number on the IMU topic, stamp (ns), gyro, acc, mag (µT), temperature.
    pub rows: Vec<BagRow>,
}

/// One IMU message with what was merged onto it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BagRow {
    /// 1-based number on the IMU topic.
    pub index: u64,
    /// Header stamp, ns.
    pub stamp_ns: i64,
    /// rad/s.
    pub gyr: [f64; 3],
    /// m/s².
    pub acc: [f64; 3],
    /// µT.
    pub mag: Option<[f64; 3]>,
    /// °C.
    pub temp_c: Option<f64>,
}

fn bag_error(path: &Path, message: impl Into<String>) -> LogError {
    LogError::Bag {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

fn list(topics: &[&Topic]) -> String {
    if topics.is_empty() {
        return "none".into();
    }
    topics
        .iter()
        .map(|t| format!("{} ({})", t.name, t.type_name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Chooses the topic of `kind`: the named one (which must exist and be of that type), else the
/// only one of that type. `Ok(None)` when there is none and none was named.
fn choose(
    path: &Path,
    c: &Collected,
    kind: Kind,
    named: Option<&str>,
    option: &str,
) -> Result<Option<String>, LogError> {
    let all: Vec<&Topic> = c.topics.iter().collect();
    let of_kind: Vec<&Topic> = c
        .topics
        .iter()
        .filter(|t| Kind::of_type(&t.type_name) == Some(kind))
        .collect();
    let chosen = match named {
        Some(n) => {
            let Some(t) = c.topics.iter().find(|t| t.name == n) else {
                return Err(bag_error(
                    path,
                    format!("{option} {n}: no such topic; topics: {}", list(&all)),
                ));
            };
            if Kind::of_type(&t.type_name) != Some(kind) {
                return Err(bag_error(
                    path,
                    format!(
                        "{option} {n}: the topic has type {}, not {}; topics of that type: {}",
                        t.type_name,
                        kind.ros2_name(),
                        list(&of_kind)
                    ),
                ));
            }
            t.name.clone()
        }
        None => match of_kind.as_slice() {
            [] => return Ok(None),
            [t] => t.name.clone(),
            _ => {
                return Err(bag_error(
                    path,
                    format!(
                        "{} topics of type {}: choose one with {option}: {}",
                        of_kind.len(),
                        kind.ros2_name(),
                        list(&of_kind)
                    ),
                ));
            }
        },
    };
    if let Some(e) = c.errors.get(&chosen) {
        return Err(bag_error(path, e.clone()));
    }
    Ok(Some(chosen))
}

/// Checks that the stamps of a topic increase strictly.
fn check_increasing(path: &Path, topic: &str, v: &[Stamped]) -> Result<(), LogError> {
    for w in v.windows(2) {
        if w[1].d.stamp_ns <= w[0].d.stamp_ns {
            return Err(bag_error(
                path,
                format!(
                    "message {} on {topic} (log time {}): header stamp {} does not increase \
                     (message {}: {})",
                    w[1].index,
                    fmt_ns(w[1].log_time_ns),
                    fmt_stamp(w[1].d.stamp_ns),
                    w[0].index,
                    fmt_stamp(w[0].d.stamp_ns)
                ),
            ));
        }
    }
    Ok(())
}

fn fmt_stamp(ns: i64) -> String {
    if ns < 0 {
        format!("-{}", fmt_ns(ns.unsigned_abs()))
    } else {
        fmt_ns(ns as u64)
    }
}

/// Options of [`read`]: the topics asked for.
#[derive(Clone, Debug, Default)]
pub struct TopicChoice<'a> {
    /// `--imu-topic`.
    pub imu: Option<&'a str>,
    /// `--mag-topic`.
    pub mag: Option<&'a str>,
}

/// Reads the bag at `path` (of `format`) into rows.
pub fn read(path: &Path, format: BagFormat, topics: &TopicChoice) -> Result<BagLog, LogError> {
    let file;
    let path = if path.is_dir() {
        let files = files_in_dir(path);
        match files.as_slice() {
            [f] => {
                file = f.clone();
                file.as_path()
            }
            _ => {
                return Err(bag_error(
                    path,
                    format!(
                        "a rosbag2 folder split into {} files ({}): orient reads one file; \
                         merge them (`ros2 bag convert`) or pass one of them",
                        files.len(),
                        files
                            .iter()
                            .filter_map(|f| f.file_name()?.to_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
    } else {
        path
    };
    let bytes = || {
        std::fs::read(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            action: "read".into(),
            source,
        })
    };
    let collected = match format {
        BagFormat::Mcap => mcap_in::collect(path, &bytes()?)?,
        BagFormat::Ros1 => ros1::collect(path, &bytes()?)?,
        BagFormat::Sqlite => sqlite::collect(path)?,
    };
    assemble(path.to_path_buf(), format, collected, topics)
}

/// Chooses the topics of `c`, checks the stamps and merges the rows.
pub fn assemble(
    path: PathBuf,
    format: BagFormat,
    mut c: Collected,
    topics: &TopicChoice,
) -> Result<BagLog, LogError> {
    let path = path.as_path();
    let Some(imu_topic) = choose(path, &c, Kind::Imu, topics.imu, "--imu-topic")? else {
        return Err(bag_error(
            path,
            format!(
                "no sensor_msgs/msg/Imu topic; topics: {}",
                list(&c.topics.iter().collect::<Vec<_>>())
            ),
        ));
    };
    let mag_topic = choose(path, &c, Kind::Mag, topics.mag, "--mag-topic")?;
    // Temperature: only when unambiguous.
    let temp_topic = choose(path, &c, Kind::Temp, None, "").ok().flatten();
    let imu = c.by_topic.remove(&imu_topic).unwrap_or_default();
    if imu.is_empty() {
        return Err(bag_error(
            path,
            format!("the IMU topic {imu_topic} has no messages"),
        ));
    }
    check_increasing(path, &imu_topic, &imu)?;
    let mut rows: Vec<BagRow> = imu
        .iter()
        .map(|s| BagRow {
            index: s.index,
            stamp_ns: s.d.stamp_ns,
            gyr: s.d.a,
            acc: s.d.b,
            mag: None,
            temp_c: None,
        })
        .collect();
    let stamps: Vec<i64> = rows.iter().map(|r| r.stamp_ns).collect();
    // The row a sample at `t` lands on: the first with a stamp at or after it.
    let slot = |t: i64| -> Option<usize> {
        let i = stamps.partition_point(|&s| s < t);
        (i < stamps.len()).then_some(i)
    };
    if let Some(m) = &mag_topic {
        let v = c.by_topic.remove(m).unwrap_or_default();
        check_increasing(path, m, &v)?;
        for s in &v {
            if let Some(i) = slot(s.d.stamp_ns) {
                rows[i].mag = Some(s.d.a.map(|x| x * 1e6));
            }
        }
    }
    if let Some(tt) = &temp_topic {
        let v = c.by_topic.remove(tt).unwrap_or_default();
        check_increasing(path, tt, &v)?;
        for s in &v {
            if let Some(i) = slot(s.d.stamp_ns) {
                rows[i].temp_c = Some(s.d.a[0]);
            }
        }
    }
    Ok(BagLog {
        format,
        topics: c.topics,
        imu_topic,
        mag_topic,
        temp_topic,
        rows,
    })
}
