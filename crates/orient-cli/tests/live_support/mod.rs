//! Helpers of the tests that run the binary as a child (`replay_foxglove`,
//! `device_end_to_end`, `device_errors`): bounded waits, a child killed on failure, the address
//! a live view prints.

#![allow(dead_code)] // each test file uses a part

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// A child killed when dropped (a failing test leaves no server behind).
pub struct Guard(Option<Child>);

impl Drop for Guard {
    fn drop(&mut self) {
        if let Some(c) = self.0.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

impl Guard {
    /// Spawns `orient ARGS` with stdin closed and both outputs piped.
    pub fn spawn(args: &[&str]) -> Self {
        let child = Command::new(env!("CARGO_BIN_EXE_orient"))
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn orient");
        Self(Some(child))
    }

    /// The child's process id.
    pub fn id(&self) -> u32 {
        self.0.as_ref().expect("a child").id()
    }

    /// Reads stderr (in a thread) up to the `listening on ws://ADDR` line, for at most
    /// `timeout`: the address, and the later stderr lines.
    pub fn listening(&mut self, timeout: Duration) -> (SocketAddr, mpsc::Receiver<String>) {
        let child = self.0.as_mut().expect("a child");
        let stderr = child.stderr.take().expect("stderr piped once");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
        let end = Instant::now() + timeout;
        let mut seen = Vec::new();
        while let Some(left) = end.checked_duration_since(Instant::now()) {
            match rx.recv_timeout(left) {
                Ok(line) => match line.split("listening on ws://").nth(1) {
                    Some(rest) => {
                        let addr = rest.split_whitespace().next().unwrap_or_default();
                        return (addr.parse().expect("an address"), rx);
                    }
                    None => seen.push(line),
                },
                Err(_) => break,
            }
        }
        panic!("no `listening on` line within {timeout:?}; stderr: {seen:?}");
    }

    /// Waits at most `timeout` for the child to end (killed then, and the test fails).
    pub fn wait(mut self, timeout: Duration) -> Output {
        let mut child = self.0.take().expect("a child");
        let end = Instant::now() + timeout;
        while child.try_wait().expect("wait").is_none() {
            if Instant::now() > end {
                let _ = child.kill();
                let out = child.wait_with_output().expect("output");
                panic!(
                    "orient did not end within {timeout:?}; stdout: {}; stderr: {}",
                    String::from_utf8_lossy(&out.stdout),
                    String::from_utf8_lossy(&out.stderr)
                );
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        child.wait_with_output().expect("output")
    }
}

/// `orient ARGS` to its end (at most `timeout`).
pub fn run(args: &[&str], timeout: Duration) -> Output {
    Guard::spawn(args).wait(timeout)
}

/// A quaternion (w, x, y, z) with w ≥ 0, the sign orient's CSV files write (q and −q are one
/// attitude; a `FrameTransform` carries the filter's quaternion as it is).
pub fn canonical(q: [f64; 4]) -> [f64; 4] {
    if q[0] < 0.0 { q.map(|v| -v) } else { q }
}
