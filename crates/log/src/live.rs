//! The live view: the log's channels served over the Foxglove WebSocket protocol
//! (`foxglove.websocket.v1`) while a run goes on, so Foxglove (Open connection → Foxglove
//! WebSocket → `ws://ADDR`) shows the same panels as for the finished log.
//!
//! The server is a [`MessageTap`] on the logger thread: it sees each message as it is written,
//! already encoded, and never touches the control loop. Each viewer has a bounded queue of
//! [`CLIENT_QUEUE`] messages; when a viewer does not keep up (a slow link, a faster-than-real-time
//! run) its messages are dropped and counted for that viewer only. The log keeps everything and
//! the loop never waits.
//!
//! Protocol subset served: `serverInfo` (capability `time`: the simulated clock), `advertise`
//! (protobuf channels with their `FileDescriptorSet`, base64), `subscribe` / `unsubscribe`,
//! binary message data (opcode 1) and time (opcode 2), and a `status` warning to a viewer that
//! lost messages.

use crate::writer::MessageTap;
use base64::Engine;
use std::collections::HashMap;
use std::io::ErrorKind;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;
use tungstenite::handshake::server::{Request, Response};
use tungstenite::{Message, WebSocket};

/// The WebSocket subprotocol Foxglove speaks.
pub const SUBPROTOCOL: &str = "foxglove.websocket.v1";
/// Messages queued per viewer before its messages are dropped (a few seconds at the 1 kHz
/// channels in real time).
pub const CLIENT_QUEUE: usize = 8192;
/// How often a viewer's thread looks for requests when it has nothing to send.
const POLL: Duration = Duration::from_millis(5);

/// What one viewer got and lost.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ViewerStats {
    /// The viewer's address.
    pub peer: SocketAddr,
    /// Messages sent to it.
    pub sent: u64,
    /// Messages dropped because it did not keep up.
    pub dropped: u64,
}

struct Client {
    peer: SocketAddr,
    tx: SyncSender<Arc<Vec<u8>>>,
    /// Channel index → subscription id.
    subscriptions: Arc<Mutex<HashMap<usize, u32>>>,
    sent: Arc<AtomicU64>,
    dropped: Arc<AtomicU64>,
    alive: Arc<AtomicBool>,
}

#[derive(Default)]
struct Shared {
    /// The `advertise` message, once the channels are known.
    advertise: Option<String>,
    clients: Vec<Client>,
    finished: Vec<ViewerStats>,
}

/// A running live-view server. Dropping it (or [`LiveServer::shutdown`]) closes every viewer.
#[derive(Debug)]
pub struct LiveServer {
    addr: SocketAddr,
    shared: Arc<Mutex<Shared>>,
    stop: Arc<AtomicBool>,
    acceptor: Option<JoinHandle<()>>,
}

impl std::fmt::Debug for Shared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Shared")
            .field("clients", &self.clients.len())
            .finish_non_exhaustive()
    }
}

impl LiveServer {
    /// Listens on `addr` (e.g. `127.0.0.1:8765`; port 0 picks a free one).
    pub fn bind(addr: &str) -> std::io::Result<LiveServer> {
        let listener = TcpListener::bind(addr)?;
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let shared = Arc::new(Mutex::new(Shared::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let (s, st) = (shared.clone(), stop.clone());
        let acceptor = std::thread::Builder::new()
            .name("exo-live".into())
            .spawn(move || accept_loop(&listener, &s, &st))?;
        Ok(LiveServer {
            addr,
            shared,
            stop,
            acceptor: Some(acceptor),
        })
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The tap to give the log writer ([`crate::LogOptions::tap`]).
    pub fn tap(&self) -> Box<dyn MessageTap> {
        Box::new(LiveTap {
            shared: self.shared.clone(),
        })
    }

    /// Viewers connected now and their counts so far, then those that left.
    pub fn stats(&self) -> Vec<ViewerStats> {
        let Ok(s) = self.shared.lock() else {
            return Vec::new();
        };
        s.clients
            .iter()
            .map(stats_of)
            .chain(s.finished.iter().cloned())
            .collect()
    }

    /// Closes every viewer and stops listening; returns every viewer's counts.
    pub fn shutdown(mut self) -> Vec<ViewerStats> {
        self.close();
        self.stats()
    }

    fn close(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(a) = self.acceptor.take() {
            let _ = a.join();
        }
        if let Ok(s) = self.shared.lock() {
            for c in &s.clients {
                c.alive.store(false, Ordering::Relaxed);
            }
        }
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        self.close();
    }
}

fn stats_of(c: &Client) -> ViewerStats {
    ViewerStats {
        peer: c.peer,
        sent: c.sent.load(Ordering::Relaxed),
        dropped: c.dropped.load(Ordering::Relaxed),
    }
}

fn accept_loop(listener: &TcpListener, shared: &Arc<Mutex<Shared>>, stop: &AtomicBool) {
    while !stop.load(Ordering::Relaxed) {
        match listener.accept() {
            Ok((stream, peer)) => {
                let shared = shared.clone();
                let _ = std::thread::Builder::new()
                    .name("exo-live-viewer".into())
                    .spawn(move || serve(stream, peer, &shared));
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => std::thread::sleep(POLL),
            Err(_) => std::thread::sleep(POLL),
        }
    }
}

/// Accepts the handshake only with Foxglove's subprotocol, and answers with it.
fn handshake(stream: TcpStream) -> Option<WebSocket<TcpStream>> {
    let callback = |req: &Request, mut resp: Response| {
        let offered = req
            .headers()
            .get("Sec-WebSocket-Protocol")
            .and_then(|v| v.to_str().ok())
            .is_some_and(|v| v.split(',').any(|p| p.trim() == SUBPROTOCOL));
        if offered && let Ok(v) = SUBPROTOCOL.parse() {
            resp.headers_mut().insert("Sec-WebSocket-Protocol", v);
        }
        Ok(resp)
    };
    stream.set_nonblocking(false).ok()?;
    tungstenite::accept_hdr(stream, callback).ok()
}

fn serve(stream: TcpStream, peer: SocketAddr, shared: &Arc<Mutex<Shared>>) {
    let Some(mut ws) = handshake(stream) else {
        return;
    };
    let info = serde_json::json!({
        "op": "serverInfo",
        "name": concat!("exo ", env!("CARGO_PKG_VERSION")),
        "capabilities": ["time"],
        "supportedEncodings": [],
        "metadata": {},
        "sessionId": format!("{}", crate::meta::unix_now_ns()),
    });
    if ws.send(Message::text(info.to_string())).is_err() {
        return;
    }
    let (tx, rx) = mpsc::sync_channel(CLIENT_QUEUE);
    let client = Client {
        peer,
        tx,
        subscriptions: Arc::default(),
        sent: Arc::default(),
        dropped: Arc::default(),
        alive: Arc::new(AtomicBool::new(true)),
    };
    let (subs, sent, dropped, alive) = (
        client.subscriptions.clone(),
        client.sent.clone(),
        client.dropped.clone(),
        client.alive.clone(),
    );
    let advertise = {
        let Ok(mut s) = shared.lock() else { return };
        s.clients.push(client);
        s.advertise.clone()
    };
    if let Some(a) = advertise
        && ws.send(Message::text(a)).is_err()
    {
        alive.store(false, Ordering::Relaxed);
    }
    let _ = ws.get_ref().set_read_timeout(Some(POLL));
    run_viewer(&mut ws, &rx, &subs, &sent, &dropped, &alive);
    alive.store(false, Ordering::Relaxed);
    let _ = ws.close(None);
    let _ = ws.flush();
    if let Ok(mut s) = shared.lock()
        && let Some(i) = s.clients.iter().position(|c| c.peer == peer)
    {
        let c = s.clients.swap_remove(i);
        let stats = stats_of(&c);
        s.finished.push(stats);
    }
}

fn run_viewer(
    ws: &mut WebSocket<TcpStream>,
    rx: &Receiver<Arc<Vec<u8>>>,
    subs: &Mutex<HashMap<usize, u32>>,
    sent: &AtomicU64,
    dropped: &AtomicU64,
    alive: &AtomicBool,
) {
    let mut reported = 0u64;
    while alive.load(Ordering::Relaxed) {
        // Send what is queued (up to a batch, so requests are still read).
        let mut wrote = false;
        for _ in 0..256 {
            match rx.try_recv() {
                Ok(frame) => {
                    if ws.write(Message::binary(frame.to_vec())).is_err() {
                        return;
                    }
                    sent.fetch_add(1, Ordering::Relaxed);
                    wrote = true;
                }
                Err(mpsc::TryRecvError::Empty) => break,
                Err(mpsc::TryRecvError::Disconnected) => return,
            }
        }
        if wrote && ws.flush().is_err() {
            return;
        }
        let lost = dropped.load(Ordering::Relaxed);
        if lost >= reported + 1000 || (lost > reported && !wrote) {
            reported = lost;
            let status = serde_json::json!({
                "op": "status", "level": 1, "id": "exo-dropped",
                "message": format!("this viewer is too slow: {lost} messages dropped so far \
                                    (the log keeps every message)"),
            });
            if ws.send(Message::text(status.to_string())).is_err() {
                return;
            }
        }
        match ws.read() {
            Ok(Message::Text(t)) => handle_request(t.as_str(), subs),
            Ok(Message::Close(_)) => return,
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(_) => return,
        }
    }
}

/// `subscribe` and `unsubscribe`; everything else is ignored, as the protocol allows.
fn handle_request(text: &str, subs: &Mutex<HashMap<usize, u32>>) {
    let Ok(v) = serde_json::from_str::<serde_json::Value>(text) else {
        return;
    };
    let Ok(mut subs) = subs.lock() else { return };
    match v["op"].as_str() {
        Some("subscribe") => {
            for s in v["subscriptions"].as_array().into_iter().flatten() {
                if let (Some(id), Some(ch)) = (s["id"].as_u64(), s["channelId"].as_u64())
                    && let (Ok(id), Ok(ch)) = (u32::try_from(id), usize::try_from(ch))
                    && ch >= 1
                {
                    subs.insert(ch - 1, id);
                }
            }
        }
        Some("unsubscribe") => {
            for id in v["subscriptionIds"].as_array().into_iter().flatten() {
                if let Some(id) = id.as_u64() {
                    subs.retain(|_, s| u64::from(*s) != id);
                }
            }
        }
        _ => {}
    }
}

/// The logger thread's side: fans each written message out to the viewers subscribed to it.
struct LiveTap {
    shared: Arc<Mutex<Shared>>,
}

impl MessageTap for LiveTap {
    fn channels(&mut self, channels: &[(&'static str, &'static str, Arc<[u8]>)]) {
        let b64 = base64::engine::general_purpose::STANDARD;
        let list: Vec<serde_json::Value> = channels
            .iter()
            .enumerate()
            .map(|(i, (topic, schema, data))| {
                serde_json::json!({
                    // Channel ids start at 1: index + 1.
                    "id": i + 1,
                    "topic": topic,
                    "encoding": crate::schema::ENCODING,
                    "schemaName": schema,
                    "schema": b64.encode(data),
                    "schemaEncoding": crate::schema::ENCODING,
                })
            })
            .collect();
        let advertise = serde_json::json!({"op": "advertise", "channels": list}).to_string();
        if let Ok(mut s) = self.shared.lock() {
            s.advertise = Some(advertise);
        }
    }

    fn message(&mut self, index: usize, log_time_ns: u64, data: &[u8]) {
        let Ok(mut s) = self.shared.lock() else {
            return;
        };
        s.clients.retain(|c| c.alive.load(Ordering::Relaxed));
        let mut time: Option<Arc<Vec<u8>>> = None;
        for c in &s.clients {
            let Some(sub) = c
                .subscriptions
                .lock()
                .ok()
                .and_then(|m| m.get(&index).copied())
            else {
                continue;
            };
            // Opcode 1: subscription id (u32), log time (u64), payload; all little-endian.
            let mut frame = Vec::with_capacity(13 + data.len());
            frame.push(1);
            frame.extend_from_slice(&sub.to_le_bytes());
            frame.extend_from_slice(&log_time_ns.to_le_bytes());
            frame.extend_from_slice(data);
            offer(c, Arc::new(frame));
            // The simulated clock (opcode 2), with each /sensor message.
            if index == 0 {
                let t = time.get_or_insert_with(|| {
                    let mut f = vec![2];
                    f.extend_from_slice(&log_time_ns.to_le_bytes());
                    Arc::new(f)
                });
                offer(c, t.clone());
            }
        }
    }
}

/// Queues a frame for one viewer, or drops and counts it: never waits.
fn offer(c: &Client, frame: Arc<Vec<u8>>) {
    match c.tx.try_send(frame) {
        Ok(()) => {}
        Err(TrySendError::Full(_)) => {
            c.dropped.fetch_add(1, Ordering::Relaxed);
        }
        Err(TrySendError::Disconnected(_)) => c.alive.store(false, Ordering::Relaxed),
    }
}
