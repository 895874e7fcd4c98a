//! The live view against real WebSocket clients on 127.0.0.1 with an OS-assigned port: the
//! handshake with the subprotocol, Server Info and Advertise, subscriptions, the Message Data
//! frames and what they decode to, several viewers, and clients that misbehave. Every read
//! has a timeout and every loop a bound.

use orient::sink::EstimateVec;
use orient::{EarthFrame, FuseOptions, Fuser, ImuSample, Vector3};
use orient_live::channels::{self, RawUnits};
use orient_live::server::{Log, Overflow, Server, ServerOptions, parse_addr};
use orient_live::viewer::{Received, Viewer, rotation_wxyz};
use orient_live::{Live, LiveOptions};
use serde_json::Value;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tungstenite::Message;
use tungstenite::client::IntoClientRequest;

const T: Duration = Duration::from_secs(20);

fn quiet() -> Log {
    Arc::new(|_| {})
}

fn collecting() -> (Log, Arc<Mutex<Vec<String>>>) {
    let notes = Arc::new(Mutex::new(Vec::new()));
    let n2 = notes.clone();
    (
        Arc::new(move |s: &str| n2.lock().unwrap().push(s.to_string())),
        notes,
    )
}

/// A slow turn with a magnetometer on every other sample, at 100 Hz.
fn samples(n: usize) -> Vec<ImuSample<f64>> {
    (0..n)
        .map(|i| {
            let t = 10.0 + i as f64 * 0.01;
            let a = 0.5 * t;
            let s = ImuSample::new(
                t,
                Vector3::new(0.0, 0.0, 0.5),
                Vector3::new(0.0, 0.0, -9.81),
            );
            if i % 2 == 0 {
                s.with_mag(Vector3::new(20.0 * a.cos(), -20.0 * a.sin(), 40.0))
            } else {
                s
            }
        })
        .collect()
}

fn start(log: Log) -> Live {
    let opts = LiveOptions {
        frame: EarthFrame::Ned,
        units: RawUnits::default(),
        overflow: Overflow::Wait,
        ..LiveOptions::default()
    };
    Live::start(parse_addr("127.0.0.1:0").unwrap(), opts, log).unwrap()
}

fn wait_until(what: &str, f: impl Fn() -> bool) {
    let start = Instant::now();
    while !f() {
        assert!(start.elapsed() < T, "{what} did not happen within {T:?}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn json(r: &Received) -> Value {
    serde_json::from_str(&r.payload).unwrap()
}

#[test]
fn viewers_get_the_advertised_channels_and_exactly_what_they_subscribed() {
    let live = start(quiet());
    let addr = live.local_addr();
    assert!(addr.ip().is_loopback() && addr.port() != 0);
    let mut a = Viewer::connect(addr, T).unwrap();
    let mut b = Viewer::connect(addr, T).unwrap();
    assert_eq!(a.channels, b.channels);
    assert_eq!(a.server_info["metadata"]["frame"], "ned");
    for c in &a.channels {
        assert_eq!(c.encoding, "json");
        let schema: Value = serde_json::from_str(&c.schema).unwrap();
        assert_eq!(schema["title"], c.schema_name.as_str());
    }
    let ch = |t: &str| a.channel(t).unwrap_or_else(|| panic!("{t} not advertised"));
    let (tf, att, raw, pts, mf) = (
        ch(channels::TOPIC_TRANSFORM),
        ch(channels::TOPIC_ATTITUDE),
        ch(channels::TOPIC_RAW),
        ch(channels::TOPIC_MAG_POINTS),
        ch(channels::TOPIC_MAG_FRAME),
    );
    // a: everything, with its own ids; b: the transform only.
    a.subscribe(&[
        (100 + tf, tf),
        (100 + att, att),
        (100 + raw, raw),
        (100 + pts, pts),
        (100 + mf, mf),
    ])
    .unwrap();
    b.subscribe(&[(7, tf)]).unwrap();
    wait_until("the subscriptions", || {
        live.server().has_subscribers(mf) && live.server().subscribers(tf) == 2
    });

    let xs = samples(300);
    let opts = FuseOptions::default();
    let (expected, _) = orient::fuse_samples(&xs, &opts).unwrap();
    let mut fuser = Fuser::new(&opts).unwrap();
    let mut sink = live.clone();
    for s in &xs {
        live.publish_sample(s);
        fuser.push(s, None, None, None, &mut sink).unwrap();
    }
    fuser.finish(&mut EstimateVec::default(), "test").unwrap();
    let ta = std::thread::spawn(move || a.collect(T).unwrap());
    let tb = std::thread::spawn(move || b.collect(T).unwrap());
    let stats = live.close();
    let (got_a, got_b) = (ta.join().unwrap(), tb.join().unwrap());

    let of =
        |sub: u32| -> Vec<&Received> { got_a.iter().filter(|r| r.subscription == sub).collect() };
    let tfs = of(100 + tf);
    assert_eq!(tfs.len(), xs.len());
    for (r, (s, e)) in tfs.iter().zip(xs.iter().zip(&expected.estimates)) {
        assert_eq!(r.log_time_ns, (s.t_s * 1e9).round() as u64);
        let v = json(r);
        assert_eq!(v["parent_frame_id"], "map_ned");
        assert_eq!(v["child_frame_id"], "imu_link");
        let q = e.q.quaternion();
        assert_eq!(rotation_wxyz(&r.payload), Some([q.w, q.i, q.j, q.k]));
    }
    let atts = of(100 + att);
    assert_eq!(atts.len(), xs.len());
    assert_eq!(json(atts[5])["frame"], "ned");
    assert!(json(atts[5])["sigma_yaw_deg"].as_f64().unwrap() > 0.0);
    let raws = of(100 + raw);
    assert_eq!(raws.len(), xs.len());
    assert_eq!(json(raws[0])["mag_z_ut"], 40.0);
    assert!(json(raws[1])["mag_x_ut"].is_null());
    assert_eq!(json(raws[2])["gyr_z_rad_s"], 0.5);
    // The cloud: at most every 0.2 s of sample time while it grows, and once at the end.
    let clouds = of(100 + pts);
    assert!(
        (10..=20).contains(&clouds.len()),
        "{} clouds over 3 s",
        clouds.len()
    );
    let last = json(clouds.last().unwrap());
    let n = data_encoding::BASE64
        .decode(last["data"].as_str().unwrap().as_bytes())
        .unwrap()
        .len()
        / 12;
    assert!(n > 10 && n <= 150, "{n} points");
    assert_eq!(of(100 + mf).len(), clouds.len());
    // b subscribed to the transform only, with its own id.
    assert_eq!(got_b.len(), xs.len());
    assert!(got_b.iter().all(|r| r.subscription == 7));
    assert_eq!(stats.clients, 2);
    assert_eq!(stats.dropped, 0);
}

#[test]
fn misbehaving_clients_lose_their_own_connection_only() {
    let (log, notes) = collecting();
    let live = start(log);
    let addr = live.local_addr();

    // Not HTTP at all.
    let mut junk = TcpStream::connect(addr).unwrap();
    junk.write_all(b"\x16\x03\x01garbage\r\n\r\n").unwrap();
    // A WebSocket client that does not offer the subprotocol: HTTP 400.
    let stream = TcpStream::connect(addr).unwrap();
    stream.set_read_timeout(Some(T)).unwrap();
    let req = format!("ws://{addr}/").into_client_request().unwrap();
    match tungstenite::client(req, stream) {
        Err(tungstenite::HandshakeError::Failure(tungstenite::Error::Http(resp))) => {
            assert_eq!(resp.status(), 400)
        }
        Err(e) => panic!("expected HTTP 400, got {e}"),
        Ok(_) => panic!("a client without the subprotocol was accepted"),
    }
    // A good client that sends bad requests gets an error status for each and stays.
    let mut good = Viewer::connect(addr, T).unwrap();
    for bad in [
        "not json",
        r#"{"op":"getParameters","parameterNames":[]}"#,
        r#"{"op":"subscribe","subscriptions":[{"id":1,"channelId":999}]}"#,
        r#"{"op":"subscribe","subscriptions":[{"id":"x","channelId":1}]}"#,
        r#"{"op":"unsubscribe","subscriptionIds":[42]}"#,
    ] {
        good.send_text(bad).unwrap();
        let s = good.next_text().unwrap();
        assert_eq!(s["op"], "status", "{bad}: {s}");
        assert_eq!(s["level"], 2, "{bad}: {s}");
    }
    good.ws_mut()
        .send(Message::binary(vec![1u8, 2, 3]))
        .unwrap();
    assert_eq!(good.next_text().unwrap()["level"], 2);
    let tf = good.channel(channels::TOPIC_TRANSFORM).unwrap();
    good.subscribe(&[(1, tf), (2, tf)]).unwrap();
    let s = good.next_text().unwrap();
    assert!(
        s["message"]
            .as_str()
            .unwrap()
            .contains("already subscribed"),
        "{s}"
    );
    // A client that breaks RFC 6455 after the handshake (an unmasked frame with a reserved
    // opcode) and one that vanishes after subscribing.
    let mut rude = Viewer::connect(addr, T).unwrap();
    rude.ws_mut().get_mut().write_all(&[0x83, 0x00]).unwrap();
    let mut gone = Viewer::connect(addr, T).unwrap();
    gone.subscribe(&[(5, tf)]).unwrap();
    wait_until("three clients and two subscriptions", || {
        live.server().stats().clients == 3 && live.server().subscribers(tf) == 2
    });
    drop(gone);

    let xs = samples(200);
    let mut fuser = Fuser::new(&FuseOptions::default()).unwrap();
    let mut sink = live.clone();
    for s in &xs {
        fuser.push(s, None, None, None, &mut sink).unwrap();
    }
    let tg = std::thread::spawn(move || good.collect(T).unwrap());
    let stats = live.close();
    let got = tg.join().unwrap();
    assert_eq!(got.len(), xs.len(), "the good client lost messages");
    assert!(got.iter().all(|r| r.subscription == 1));
    // The junk connection and the client without subprotocol were refused; the rude one
    // was closed; seven bad requests were answered.
    assert_eq!(stats.refused, 2, "{stats:?}");
    assert_eq!(stats.bad_requests, 7, "{stats:?}");
    let notes = notes.lock().unwrap().join("\n");
    assert!(notes.contains("protocol error"), "{notes}");
    assert!(notes.contains("foxglove.websocket.v1"), "{notes}");
    let mut rest = Vec::new();
    let _ = rude.ws_mut().get_mut().read_to_end(&mut rest);
    let _ = junk.read_to_end(&mut rest);
}

#[test]
fn a_stalled_viewer_is_disconnected_and_the_others_get_everything() {
    let opts = ServerOptions {
        channels: channels::channels(&RawUnits::default()),
        overflow: Overflow::Wait,
        queue: 8,
        stall_timeout: Duration::from_millis(300),
        ..ServerOptions::default()
    };
    let server = Server::bind(parse_addr("127.0.0.1:0").unwrap(), opts, quiet()).unwrap();
    let addr = server.local_addr();
    let mut reader = Viewer::connect(addr, T).unwrap();
    let mut stalled = Viewer::connect(addr, T).unwrap();
    reader.subscribe(&[(1, channels::RAW)]).unwrap();
    stalled.subscribe(&[(1, channels::RAW)]).unwrap();
    wait_until("two subscriptions", || {
        server.subscribers(channels::RAW) == 2
    });
    let tr = std::thread::spawn(move || reader.collect(T).unwrap());
    // 600 messages of 100 kB: far more than the stalled client's socket buffers hold.
    let payload = format!("{{\"pad\":\"{}\"}}", "x".repeat(100_000));
    let start = Instant::now();
    for i in 0..600u64 {
        server.publish(channels::RAW, i, payload.as_bytes());
    }
    let publish_s = start.elapsed().as_secs_f64();
    let stats = server.close();
    let got = tr.join().unwrap();
    assert_eq!(got.len(), 600, "the reading viewer lost messages");
    assert_eq!(stats.stalled, 1, "{stats:?}");
    assert!(publish_s < 20.0, "publishing took {publish_s} s");
    drop(stalled);
}

#[test]
fn unsubscribe_stops_a_channel_and_keeps_the_others() {
    let live = start(quiet());
    let mut v = Viewer::connect(live.local_addr(), T).unwrap();
    v.subscribe(&[(9, channels::RAW), (10, channels::TRANSFORM)])
        .unwrap();
    wait_until("the subscriptions", || {
        live.server().has_subscribers(channels::RAW)
            && live.server().has_subscribers(channels::TRANSFORM)
    });
    v.send_text(r#"{"op":"unsubscribe","subscriptionIds":[9]}"#)
        .unwrap();
    wait_until("the unsubscription", || {
        !live.server().has_subscribers(channels::RAW)
    });
    let xs = samples(50);
    let mut fuser = Fuser::new(&FuseOptions::default()).unwrap();
    let mut sink = live.clone();
    for s in &xs {
        live.publish_sample(s);
        fuser.push(s, None, None, None, &mut sink).unwrap();
    }
    let t = std::thread::spawn(move || v.collect(T).unwrap());
    live.close();
    let got = t.join().unwrap();
    assert_eq!(got.len(), xs.len());
    assert!(got.iter().all(|r| r.subscription == 10));
}
