//! ROS 2 bags in the sqlite3 storage (`.db3`), from the rosbag2 sqlite3 storage plugin's schema:
//! table `topics` (`id`, `name`, `type`, `serialization_format`, …) and table `messages`
//! (`id`, `topic_id`, `timestamp` in ns, `data` = the serialized message, CDR for ROS 2).
//! Read with the system's sqlite library, read-only.

use super::msgs::{Kind, Wire};
use super::{Collected, bag_error};
use crate::log::LogError;
use std::collections::BTreeMap;
use std::path::Path;

/// Reads every message of the database at `path`.
pub fn collect(path: &Path) -> Result<Collected, LogError> {
    let sql = |e: rusqlite::Error| bag_error(path, format!("sqlite3 bag: {e}"));
    let db = rusqlite::Connection::open_with_flags(
        path,
        rusqlite::OpenFlags::SQLITE_OPEN_READ_ONLY | rusqlite::OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(sql)?;
    let mut c = Collected::default();
    let mut topics: BTreeMap<i64, (String, String, String)> = BTreeMap::new();
    {
        let mut q = db
            .prepare("SELECT id, name, type, serialization_format FROM topics ORDER BY id")
            .map_err(|e| {
                bag_error(
                    path,
                    format!(
                        "not a ROS 2 sqlite3 bag (no table `topics` as rosbag2 writes it): {e}"
                    ),
                )
            })?;
        let rows = q
            .query_map([], |r| {
                Ok((
                    r.get::<_, i64>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, String>(2)?,
                    r.get::<_, String>(3)?,
                ))
            })
            .map_err(sql)?;
        for row in rows {
            let (id, name, ty, ser) = row.map_err(sql)?;
            c.topic(&name, &ty);
            if ser != "cdr" && Kind::of_type(&ty).is_some() {
                c.fail(
                    &name,
                    format!("topic {name} has serialization format `{ser}`: orient reads `cdr`"),
                );
            }
            topics.insert(id, (name, ty, ser));
        }
    }
    let mut q = db
        .prepare("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id")
        .map_err(|e| {
            bag_error(
                path,
                format!("not a ROS 2 sqlite3 bag (no table `messages`): {e}"),
            )
        })?;
    let mut rows = q.query([]).map_err(sql)?;
    let mut n = 0u64;
    while let Some(r) = rows
        .next()
        .map_err(|e| bag_error(path, format!("sqlite3 bag damaged after message {n}: {e}")))?
    {
        n += 1;
        let id: i64 = r.get(0).map_err(sql)?;
        let t: i64 = r.get(1).map_err(sql)?;
        let data: Vec<u8> = r.get(2).map_err(sql)?;
        let Some((name, ty, ser)) = topics.get(&id) else {
            return Err(bag_error(
                path,
                format!("message {n} (log time {t} ns) names topic id {id}, which `topics` lacks"),
            ));
        };
        if ser == "cdr" {
            c.message(name, ty, Wire::Cdr, t.max(0) as u64, &data);
        }
    }
    Ok(c)
}
