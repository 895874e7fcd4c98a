//! `orient replay LOG --foxglove 127.0.0.1:0 --speed 0` end to end: the binary serves the
//! Foxglove WebSocket protocol on an OS-assigned loopback port (printed on stderr), a client of
//! the test suite subscribes to every channel, and the messages are checked against
//! `orient fuse` on the same log: one transform per row, each the quaternion of the CSV's row.
//! Clients that misbehave on the way do not stop the replay. Every wait has a timeout; the
//! child is killed on failure.

mod fuse_support;
mod live_support;

use live_support::{Guard, canonical};
use orient_live::viewer::{Received, Viewer, rotation_wxyz};
use serde_json::Value;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::Output;
use std::time::{Duration, Instant};

const T: Duration = Duration::from_secs(60);

fn run(args: &[&str]) -> Output {
    live_support::run(args, T)
}

/// `qw, qx, qy, qz` of every row of `orient fuse`'s output.
fn fused_quaternions(csv: &Path) -> Vec<[f64; 4]> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |n: &str| header.iter().position(|h| *h == n).unwrap();
    let idx = [at("qw"), at("qx"), at("qy"), at("qz")];
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            idx.map(|i| f[i].parse::<f64>().unwrap())
        })
        .collect()
}

#[test]
fn replay_publishes_one_transform_per_row_equal_to_orient_fuse() {
    let dir = tempfile::tempdir().unwrap();
    let log_s = fuse_support::EXCERPT;
    let csv = dir.path().join("fused.csv");
    fuse_support::ok(&run(&[
        "fuse",
        log_s,
        "-o",
        csv.to_str().unwrap(),
        "--frame",
        "enu",
    ]));
    let expected = fused_quaternions(&csv);
    assert!(expected.len() > 10_000);

    let mut child = Guard::spawn(&[
        "replay",
        log_s,
        "--foxglove",
        "127.0.0.1:0",
        "--speed",
        "0",
        "--frame",
        "enu",
        "--wait-for-client",
        "60",
    ]);
    let (addr, stderr) = child.listening(T);
    assert!(addr.ip().is_loopback());
    // Before the viewer: a connection that is not HTTP, and a WebSocket upgrade without the
    // subprotocol (refused with 400).
    let mut junk = TcpStream::connect(addr).unwrap();
    junk.write_all(b"GARBAGE\r\n\r\n").unwrap();
    let mut plain = TcpStream::connect(addr).unwrap();
    plain.set_read_timeout(Some(T)).unwrap();
    plain
        .write_all(
            format!(
                "GET / HTTP/1.1\r\nHost: {addr}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n\
                 Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n"
            )
            .as_bytes(),
        )
        .unwrap();
    let mut answer = [0u8; 12];
    plain.read_exact(&mut answer).unwrap();
    assert_eq!(
        &answer,
        b"HTTP/1.1 400",
        "{}",
        String::from_utf8_lossy(&answer)
    );

    let mut viewer = Viewer::connect(addr, T).unwrap();
    assert_eq!(viewer.channels.len(), 5);
    let ch = |t: &str| {
        viewer
            .channel(t)
            .unwrap_or_else(|| panic!("{t} not advertised"))
    };
    let (tf, att, raw, pts) = (
        ch("/orient/transform"),
        ch("/orient/attitude"),
        ch("/imu/raw"),
        ch("/imu/mag_points"),
    );
    // A garbage request first: an error status, and the connection stays.
    viewer.send_text("{\"op\":").unwrap();
    assert_eq!(viewer.next_text().unwrap()["level"], 2);
    viewer.subscribe_all().unwrap();
    let got = viewer.collect(T).unwrap();
    let out = child.wait(T);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{:?}",
        stderr.try_iter().collect::<Vec<_>>()
    );
    assert!(
        stdout.contains(&format!("{} rows", expected.len())),
        "{stdout}"
    );

    let of = |c: u32| -> Vec<&Received> { got.iter().filter(|r| r.subscription == c).collect() };
    let tfs = of(tf);
    assert_eq!(tfs.len(), expected.len(), "one transform per row");
    for (i, (r, q)) in tfs.iter().zip(&expected).enumerate() {
        let rot = rotation_wxyz(&r.payload).expect("a rotation");
        assert_eq!(canonical(rot), *q, "row {i}: {}", r.payload);
    }
    let v: Value = serde_json::from_str(&tfs[0].payload).unwrap();
    assert_eq!(v["parent_frame_id"], "map");
    assert_eq!(v["child_frame_id"], "imu_link");
    // Time stamps: the log's, in order.
    assert_eq!(tfs[0].log_time_ns, 25_000_500_000);
    assert!(tfs.windows(2).all(|w| w[0].log_time_ns < w[1].log_time_ns));
    assert_eq!(of(att).len(), expected.len());
    let raws = of(raw);
    assert_eq!(raws.len(), expected.len());
    let first: Value = serde_json::from_str(&raws[0].payload).unwrap();
    // The excerpt's first row: gyr_z 0.008522443 rad/s, mag_z −39.52956 µT.
    assert!((first["gyr_z_rad_s"].as_f64().unwrap() - 0.008522443).abs() < 1e-15);
    assert!((first["mag_z_ut"].as_f64().unwrap() + 39.52956).abs() < 1e-12);
    let clouds = of(pts);
    assert!(clouds.len() >= 10, "{} clouds", clouds.len());
    let last: Value = serde_json::from_str(&clouds.last().unwrap().payload).unwrap();
    let bytes = data_encoding::BASE64
        .decode(last["data"].as_str().unwrap().as_bytes())
        .unwrap();
    let points = bytes.len() / 12;
    assert!((100..=4000).contains(&points), "{points} points");
    assert!(stdout.contains("viewer(s)"), "{stdout}");
    drop(junk);
}

#[test]
fn replay_refuses_bad_input_with_a_clear_error() {
    let log_s = fuse_support::EXCERPT;
    let err = |out: &Output| {
        assert!(!out.status.success());
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let e = err(&run(&["replay", log_s, "--foxglove", "0.0.0.0:8765"]));
    assert!(e.contains("not a loopback address"), "{e}");
    let e = err(&run(&["replay", log_s, "--foxglove", "192.168.1.2"]));
    assert!(e.contains("not a loopback address"), "{e}");
    let e = err(&run(&["replay", log_s, "--foxglove", "127.0.0.1:http"]));
    assert!(e.contains("port"), "{e}");
    let e = err(&run(&["replay", log_s, "--speed=-1"]));
    assert!(e.contains("--speed"), "{e}");
    let e = err(&run(&[
        "replay",
        "no/such/log.csv",
        "--foxglove",
        "127.0.0.1:0",
    ]));
    assert!(e.contains("no/such/log.csv"), "{e}");
    // Nobody subscribes: the replay gives up after the wait and says so.
    let start = Instant::now();
    let e = err(&run(&[
        "replay",
        log_s,
        "--foxglove",
        "127.0.0.1:0",
        "--wait-for-client",
        "0.3",
    ]));
    assert!(e.contains("no viewer subscribed"), "{e}");
    assert!(start.elapsed() < Duration::from_secs(30));
}

#[test]
fn replay_keeps_the_pace_of_the_time_stamps_and_stops_on_sigint() {
    // 60 s of log at 30× real time: about 2 s from the first message to the last.
    let mut child = Guard::spawn(&[
        "replay",
        fuse_support::EXCERPT,
        "--foxglove",
        "127.0.0.1:0",
        "--speed",
        "30",
    ]);
    let (addr, _) = child.listening(T);
    let mut viewer = Viewer::connect(addr, T).unwrap();
    let tf = viewer.channel("/orient/transform").unwrap();
    viewer.subscribe(&[(1, tf)]).unwrap();
    let start = Instant::now();
    let got = viewer.collect(T).unwrap();
    let took = start.elapsed().as_secs_f64();
    let span_s = (got.last().unwrap().log_time_ns - got[0].log_time_ns) as f64 * 1e-9;
    assert!(span_s > 59.0, "{span_s} s of log");
    assert!(
        took > 0.9 * span_s / 30.0 && took < span_s / 30.0 + 10.0,
        "{span_s} s of log at 30× took {took} s"
    );
    fuse_support::ok(&child.wait(T));

    // In real time, Ctrl-C after half a second ends the replay cleanly.
    let mut child = Guard::spawn(&["replay", fuse_support::EXCERPT, "--foxglove", "127.0.0.1:0"]);
    let (addr, _) = child.listening(T);
    let mut viewer = Viewer::connect(addr, T).unwrap();
    viewer.subscribe(&[(1, tf)]).unwrap();
    let reader = std::thread::spawn(move || viewer.collect(T).unwrap());
    std::thread::sleep(Duration::from_millis(500));
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let got = reader.join().unwrap();
    let out = fuse_support::ok(&child.wait(T));
    assert!(out.contains("stopped by SIGINT"), "{out}");
    // Half a second of a 285 Hz log, give or take the start-up.
    assert!(
        !got.is_empty() && got.len() < 2000,
        "{} messages",
        got.len()
    );
}
