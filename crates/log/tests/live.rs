//! The live view over the Foxglove WebSocket protocol: a WebSocket client connects, is told the
//! channels, subscribes, and receives the messages the log writes; a viewer that never reads
//! loses messages on its own side only, while the log keeps all of them and the writer never
//! waits for it.

use exo_log::live::{LiveServer, SUBPROTOCOL};
use exo_log::schema::SensorCodec;
use exo_log::{LogOptions, LogWriter, RunMetadata, read};
use std::net::TcpStream;
use std::path::PathBuf;
use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, WebSocket};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-live-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn connect(server: &LiveServer) -> WebSocket<TcpStream> {
    let addr = server.local_addr();
    let mut req = format!("ws://{addr}").into_client_request().unwrap();
    req.headers_mut()
        .insert("Sec-WebSocket-Protocol", SUBPROTOCOL.parse().unwrap());
    let stream = TcpStream::connect(addr).unwrap();
    let (ws, resp) = tungstenite::client(req, stream).unwrap();
    assert_eq!(
        resp.headers()
            .get("Sec-WebSocket-Protocol")
            .and_then(|v| v.to_str().ok()),
        Some(SUBPROTOCOL),
        "the server answers with Foxglove's subprotocol"
    );
    ws
}

fn json(ws: &mut WebSocket<TcpStream>) -> serde_json::Value {
    loop {
        if let Message::Text(t) = ws.read().unwrap() {
            return serde_json::from_str(t.as_str()).unwrap();
        }
    }
}

#[test]
fn a_viewer_subscribes_and_receives_the_logged_frames() {
    let server = LiveServer::bind("127.0.0.1:0").unwrap();
    let path = tmp("live.mcap");
    let writer = LogWriter::create_with(
        &path,
        &RunMetadata::default(),
        LogOptions {
            tap: Some(server.tap()),
            ..LogOptions::default()
        },
    )
    .unwrap();
    let mut ws = connect(&server);
    let info = json(&mut ws);
    assert_eq!(info["op"], "serverInfo");
    let adv = json(&mut ws);
    assert_eq!(adv["op"], "advertise");
    let channels = adv["channels"].as_array().unwrap();
    let sensor = channels
        .iter()
        .find(|c| c["topic"] == "/sensor")
        .expect("/sensor advertised");
    assert_eq!(sensor["schemaName"], "exo.SensorFrame");
    assert_eq!(sensor["encoding"], "protobuf");
    for topic in ["/tf", "/log", "/robot_description", "/truth"] {
        assert!(channels.iter().any(|c| c["topic"] == topic), "{topic}");
    }
    let id = sensor["id"].as_u64().unwrap();
    ws.send(Message::text(
        serde_json::json!({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": id}]})
            .to_string(),
    ))
    .unwrap();
    // Frames written before the subscription reached the server are not sent; keep writing
    // until some arrive, then check them.
    let mut got = Vec::new();
    let mut k = 0u64;
    while got.len() < 50 {
        for _ in 0..10 {
            let (s, ..) = exo_log::synthetic::frames(k, true);
            writer.sensor(&s);
            k += 1;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
        ws.get_ref()
            .set_read_timeout(Some(std::time::Duration::from_millis(1)))
            .unwrap();
        while let Ok(m) = ws.read() {
            if let Message::Binary(b) = m
                && b[0] == 1
            {
                got.push(b.to_vec());
            }
        }
        assert!(k < 200_000, "no message arrived");
    }
    for b in &got {
        assert_eq!(u32::from_le_bytes(b[1..5].try_into().unwrap()), 7);
        let time = u64::from_le_bytes(b[5..13].try_into().unwrap());
        let f = SensorCodec::decode(&b[13..]).unwrap();
        assert_eq!(time, f.tick * exo_log::TICK_NS);
        assert_eq!(f, exo_log::synthetic::frames(f.tick, true).0);
    }
    writer.finish().unwrap();
    let stats = server.shutdown();
    assert!(stats.iter().any(|s| s.sent >= 50), "{stats:?}");
}

#[test]
fn a_viewer_that_never_reads_loses_messages_the_log_keeps() {
    let server = LiveServer::bind("127.0.0.1:0").unwrap();
    let path = tmp("slow.mcap");
    let writer = LogWriter::create_with(
        &path,
        &RunMetadata::default(),
        LogOptions {
            tap: Some(server.tap()),
            ..LogOptions::default()
        },
    )
    .unwrap();
    let mut ws = connect(&server);
    let _info = json(&mut ws);
    let adv = json(&mut ws);
    let subs: Vec<serde_json::Value> = adv["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| serde_json::json!({"id": c["id"], "channelId": c["id"]}))
        .collect();
    ws.send(Message::text(
        serde_json::json!({"op": "subscribe", "subscriptions": subs}).to_string(),
    ))
    .unwrap();
    // Wait until the subscription is in (the first message reaches the viewer), then stop
    // reading and write a minute of frames.
    let mut k = 0u64;
    loop {
        let (s, ..) = exo_log::synthetic::frames(k, true);
        writer.sensor(&s);
        k += 1;
        std::thread::sleep(std::time::Duration::from_millis(1));
        ws.get_ref()
            .set_read_timeout(Some(std::time::Duration::from_millis(1)))
            .unwrap();
        if matches!(ws.read(), Ok(Message::Binary(_))) {
            break;
        }
        assert!(k < 20_000, "the subscription never took effect");
    }
    let first = k;
    for k in first..first + 60_000 {
        let (s, t, d, x) = exo_log::synthetic::frames(k, true);
        writer.sensor(&s);
        writer.torque(&t);
        writer.diagnostics(&d);
        writer.truth(&x);
    }
    let stats = writer.finish().unwrap();
    assert_eq!(stats.messages.sensor, first + 60_000);
    let viewers = server.shutdown();
    assert!(
        viewers.iter().any(|v| v.dropped > 0),
        "the viewer that never reads must lose messages: {viewers:?}"
    );
    let log = read(&path).unwrap();
    assert_eq!(
        log.sensors.len() as u64,
        first + 60_000,
        "the log keeps all"
    );
    assert_eq!(log.truths.len(), 60_000);
    drop(ws);
}
