//! The log writer: the caller hands frames to a bounded queue and a logger thread encodes them
//! and writes the MCAP file, so the control loop never waits on the disk.
//!
//! Nothing is ever dropped: when the queue is full the caller waits until the logger catches
//! up, and each such wait is counted ([`LogStats::blocked_sends`]). Both sides poll (the logger
//! sleeps 1 ms when the queue is empty), so queuing a frame is a lock-free copy with no system
//! call: a blocking receiver would turn every send into a futex wake-up. The queue holds
//! [`QUEUE_CAPACITY`] messages, about four seconds of simulated time, far more than the
//! longest chunk flush measured here (7 ms, DESIGN.md).

use crate::error::LogError;
use crate::event::Event;
use crate::meta::{METADATA_NAME, RunMetadata};
use crate::schema::{
    self, DiagnosticsCodec, ENCODING, EventCodec, SensorCodec, TorqueCodec, TruthCodec,
};
use crate::{TICK_NS, topic};
use exo_frames::{DiagnosticsFrame, SensorFrame, TorqueFrame, TruthFrame};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, SyncSender, TryRecvError, TrySendError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Messages the queue between the caller and the logger thread holds (≈ 4 s of simulated time
/// at four frames a tick; about 5 MB).
pub const QUEUE_CAPACITY: usize = 16 * 1024;

/// How long the logger sleeps when the queue is empty. The queue holds seconds of data, so
/// this only bounds the logger's wake-ups (≤ 1000 a second), never the caller.
const POLL_INTERVAL: Duration = Duration::from_millis(1);

/// Uncompressed bytes per MCAP chunk (about 1.3 s of simulated time at ≈ 800 B a tick): the
/// most a process killed without warning loses of a fast run (a real-time run loses at most
/// one second, when the logger closes the chunk anyway).
pub const CHUNK_SIZE: u64 = 1 << 20;

/// The logger closes the current chunk at least this often (wall clock), so a process killed
/// without warning loses at most about this much of a real-time run.
const FLUSH_INTERVAL: Duration = Duration::from_secs(1);

/// Messages per channel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ChannelCounts {
    /// `/sensor`.
    pub sensor: u64,
    /// `/torque`.
    pub torque: u64,
    /// `/diagnostics`.
    pub diagnostics: u64,
    /// `/truth`.
    pub truth: u64,
    /// `/events`.
    pub events: u64,
}

impl ChannelCounts {
    /// All channels together.
    pub fn total(&self) -> u64 {
        self.sensor + self.torque + self.diagnostics + self.truth + self.events
    }
}

/// What a finished log holds.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize)]
pub struct LogStats {
    /// The file.
    pub path: PathBuf,
    /// Messages written per channel.
    pub messages: ChannelCounts,
    /// File size, bytes.
    pub bytes: u64,
    /// Times the caller found the queue full and waited for the logger (0 in a healthy run).
    pub blocked_sends: u64,
}

/// One queued item. Frames are copied by value: boxing the large diagnostics frame would put an
/// allocation on every tick of the control loop.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
enum Item {
    Sensor(SensorFrame),
    Torque(TorqueFrame),
    Diagnostics(DiagnosticsFrame),
    Truth(TruthFrame),
    Event(Event),
}

/// Writes an exo MCAP log from a logger thread. `Send`, so it can be moved to whichever thread
/// runs the loop. Finalise it with [`LogWriter::finish`]; dropping it (normal exit, `?` on an
/// error, unwinding from a panic) finalises it too, so the file always ends with its summary and
/// footer. On Ctrl-C, have the handler set a flag the loop checks, and let the loop return:
/// the writer is then finished or dropped like on any other exit.
#[derive(Debug)]
pub struct LogWriter {
    tx: Option<SyncSender<Item>>,
    thread: Option<JoinHandle<Result<ChannelCounts, LogError>>>,
    path: PathBuf,
    blocked: AtomicU64,
    lost: AtomicU64,
}

impl LogWriter {
    /// Creates (truncates) the file, writes the header, schemas, channels and the run metadata,
    /// and starts the logger thread. Errors here are immediate (a missing directory, no
    /// permission); later write errors are reported by [`LogWriter::finish`].
    pub fn create(path: &Path, meta: &RunMetadata) -> Result<LogWriter, LogError> {
        let map = meta.to_map()?;
        let file = File::create(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut sink = Sink::new(BufWriter::new(file)).map_err(with_path(path))?;
        sink.writer
            .write_metadata(&mcap::records::Metadata {
                name: METADATA_NAME.into(),
                metadata: map,
            })
            .map_err(mcap_err("writing the run metadata"))
            .map_err(with_path(path))?;
        let (tx, rx) = mpsc::sync_channel(QUEUE_CAPACITY);
        let thread = std::thread::Builder::new()
            .name("exo-log".into())
            .spawn(move || sink.run(rx))
            .map_err(|source| LogError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(LogWriter {
            tx: Some(tx),
            thread: Some(thread),
            path: path.to_path_buf(),
            blocked: AtomicU64::new(0),
            lost: AtomicU64::new(0),
        })
    }

    /// Queues an item without a system call: the logger polls (see [`POLL_INTERVAL`]), so a
    /// send never has to wake it. On a full queue the caller sleeps in short steps until the
    /// logger has made room (polling too, so the two threads never ping-pong wake-ups).
    fn send(&self, item: Item) {
        let Some(tx) = &self.tx else { return };
        let mut item = item;
        let mut counted = false;
        loop {
            match tx.try_send(item) {
                Ok(()) => return,
                Err(TrySendError::Full(back)) => {
                    if !counted {
                        self.blocked.fetch_add(1, Ordering::Relaxed);
                        counted = true;
                    }
                    item = back;
                    std::thread::sleep(POLL_INTERVAL / 4);
                }
                // Only if the logger thread died (a bug): counted and reported by `finish`.
                Err(TrySendError::Disconnected(_)) => {
                    self.lost.fetch_add(1, Ordering::Relaxed);
                    return;
                }
            }
        }
    }

    /// Logs a sensor frame (log time = `f.tick` ms).
    pub fn sensor(&self, f: &SensorFrame) {
        self.send(Item::Sensor(*f));
    }

    /// Logs a torque frame.
    pub fn torque(&self, f: &TorqueFrame) {
        self.send(Item::Torque(*f));
    }

    /// Logs a diagnostics frame.
    pub fn diagnostics(&self, f: &DiagnosticsFrame) {
        self.send(Item::Diagnostics(*f));
    }

    /// Logs a simulator-truth frame.
    pub fn truth(&self, f: &TruthFrame) {
        self.send(Item::Truth(*f));
    }

    /// Logs an event.
    pub fn event(&self, e: &Event) {
        self.send(Item::Event(e.clone()));
    }

    /// The log file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Waits for the logger to write everything queued, writes the summary and footer and
    /// closes the file.
    pub fn finish(mut self) -> Result<LogStats, LogError> {
        self.close()
    }

    fn close(&mut self) -> Result<LogStats, LogError> {
        // Dropping the sender ends the logger's loop once the queue is drained.
        self.tx = None;
        let thread = self.thread.take().ok_or_else(|| LogError::WriteFailed {
            first: "the log was already finished".into(),
            unwritten: 0,
        })?;
        let counts = thread.join().map_err(|_| LogError::WriteFailed {
            first: "the logger thread panicked".into(),
            unwritten: self.lost.load(Ordering::Relaxed),
        })??;
        let lost = self.lost.load(Ordering::Relaxed);
        if lost > 0 {
            return Err(LogError::WriteFailed {
                first: "the logger thread stopped early".into(),
                unwritten: lost,
            });
        }
        let bytes = std::fs::metadata(&self.path)
            .map_err(|source| LogError::Io {
                path: self.path.clone(),
                source,
            })?
            .len();
        Ok(LogStats {
            path: self.path.clone(),
            messages: counts,
            bytes,
            blocked_sends: self.blocked.load(Ordering::Relaxed),
        })
    }
}

impl Drop for LogWriter {
    fn drop(&mut self) {
        if self.thread.is_some()
            && let Err(e) = self.close()
        {
            // Nobody is left to return the error to; say it rather than lose it.
            eprintln!("exo-log: finalising {}: {e}", self.path.display());
        }
    }
}

fn mcap_err(context: &'static str) -> impl Fn(mcap::McapError) -> LogError {
    move |source| {
        // The MCAP error's text hides the operating system's reason (e.g. "No space left on
        // device"); put it in the context.
        let context = match &source {
            mcap::McapError::Io(e) => format!("{context} ({e})"),
            _ => context.to_string(),
        };
        LogError::Mcap { context, source }
    }
}

/// Prefixes the file name, for errors returned to the caller of [`LogWriter::create`].
fn with_path(path: &Path) -> impl Fn(LogError) -> LogError {
    move |e| match e {
        LogError::Mcap { context, source } => LogError::Mcap {
            context: format!("{}: {context}", path.display()),
            source,
        },
        other => other,
    }
}

/// The logger thread's side: the MCAP writer and the channel ids.
struct Sink {
    writer: mcap::Writer<BufWriter<File>>,
    channels: [u16; 5],
    sequence: [u32; 5],
    counts: ChannelCounts,
    buf: Vec<u8>,
}

const SENSOR: usize = 0;
const TORQUE: usize = 1;
const DIAGNOSTICS: usize = 2;
const TRUTH: usize = 3;
const EVENTS: usize = 4;

impl Sink {
    fn new(out: BufWriter<File>) -> Result<Sink, LogError> {
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // One compression thread is faster than the default pool on these 2-core machines.
            .compression_threads(0)
            // zstd level 1: measured here 25 % less logger CPU than the default level 3 for a
            // 7 % larger file (simulated minute: 12.3 MB vs 11.5 MB); the logger shares the two
            // cores with the simulator and the controller.
            .compression_level(1)
            .chunk_size(Some(CHUNK_SIZE))
            .profile("")
            .library(concat!("exo-log ", env!("CARGO_PKG_VERSION")))
            .create(out)
            .map_err(mcap_err("writing the MCAP header"))?;
        let set = schema::file_descriptor_set();
        let mut channels = [0u16; 5];
        for (slot, (name, topic)) in [
            (SensorCodec::NAME, topic::SENSOR),
            (TorqueCodec::NAME, topic::TORQUE),
            (DiagnosticsCodec::NAME, topic::DIAGNOSTICS),
            (TruthCodec::NAME, topic::TRUTH),
            (EventCodec::NAME, topic::EVENTS),
        ]
        .into_iter()
        .enumerate()
        {
            let schema = writer
                .add_schema(name, ENCODING, set)
                .map_err(mcap_err("writing a schema"))?;
            channels[slot] = writer
                .add_channel(schema, topic, ENCODING, &BTreeMap::new())
                .map_err(mcap_err("writing a channel"))?;
        }
        Ok(Sink {
            writer,
            channels,
            sequence: [0; 5],
            counts: ChannelCounts::default(),
            buf: Vec::with_capacity(512),
        })
    }

    fn write(&mut self, item: &Item) -> Result<(), LogError> {
        self.buf.clear();
        let (slot, tick) = match item {
            Item::Sensor(f) => {
                SensorCodec::encode(f, &mut self.buf);
                self.counts.sensor += 1;
                (SENSOR, f.tick)
            }
            Item::Torque(f) => {
                TorqueCodec::encode(f, &mut self.buf);
                self.counts.torque += 1;
                (TORQUE, f.tick)
            }
            Item::Diagnostics(f) => {
                DiagnosticsCodec::encode(f, &mut self.buf);
                self.counts.diagnostics += 1;
                (DIAGNOSTICS, f.tick)
            }
            Item::Truth(f) => {
                TruthCodec::encode(f, &mut self.buf);
                self.counts.truth += 1;
                (TRUTH, f.tick)
            }
            Item::Event(e) => {
                EventCodec::encode(&e.to_record(), &mut self.buf);
                self.counts.events += 1;
                (EVENTS, e.tick())
            }
        };
        let time = tick.saturating_mul(TICK_NS);
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[slot],
            sequence: self.sequence[slot],
            log_time: time,
            publish_time: time,
        };
        self.sequence[slot] = self.sequence[slot].wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, &self.buf)
            .map_err(mcap_err("writing a message"))
    }

    /// The logger loop: write until every sender is gone, then finalise. After a write error
    /// the queue is still drained (so the caller never blocks on a dead logger) and the unwritten
    /// messages are counted.
    fn run(mut self, rx: Receiver<Item>) -> Result<ChannelCounts, LogError> {
        let mut failed: Option<LogError> = None;
        let mut unwritten = 0u64;
        let mut last_flush = Instant::now();
        let mut dirty = false;
        let mut idle_since: Option<Instant> = None;
        loop {
            let item = match rx.try_recv() {
                Ok(item) => item,
                Err(TryRecvError::Empty) => {
                    // Poll rather than block: a blocked receiver would make every send a
                    // futex wake-up (a system call and a context switch, 4 per tick).
                    std::thread::sleep(POLL_INTERVAL);
                    let idle = *idle_since.get_or_insert_with(Instant::now);
                    if dirty && failed.is_none() && idle.elapsed() >= FLUSH_INTERVAL {
                        // The producer paused: close the chunk so the file is readable up to
                        // here.
                        dirty = false;
                        last_flush = Instant::now();
                        if let Err(e) = self.writer.flush() {
                            failed = Some(mcap_err("flushing a chunk")(e));
                        }
                    }
                    continue;
                }
                Err(TryRecvError::Disconnected) => break,
            };
            idle_since = None;
            if failed.is_some() {
                unwritten += 1;
                continue;
            }
            if let Err(e) = self.write(&item) {
                failed = Some(e);
                continue;
            }
            dirty = true;
            // Instant::now() costs ~25 ns; look at the clock every 256 messages only.
            if self.counts.total().is_multiple_of(256) && last_flush.elapsed() >= FLUSH_INTERVAL {
                dirty = false;
                last_flush = Instant::now();
                if let Err(e) = self.writer.flush() {
                    failed = Some(mcap_err("flushing a chunk")(e));
                }
            }
        }
        // Finalise even after a failure: whatever was written becomes a readable file if the
        // disk allows.
        let finished = self
            .writer
            .finish()
            .map_err(mcap_err("writing the summary and footer"));
        if let Some(e) = failed {
            return Err(LogError::WriteFailed {
                first: e.to_string(),
                unwritten,
            });
        }
        finished?;
        let counts = self.counts;
        let mut out = self.writer.into_inner();
        std::io::Write::flush(&mut out).map_err(|source| LogError::Mcap {
            context: "flushing the file".into(),
            source: mcap::McapError::Io(source),
        })?;
        Ok(counts)
    }
}
