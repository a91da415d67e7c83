//! The log writer: the caller hands frames to a bounded queue and a logger thread encodes them
//! and writes the MCAP file, so the control loop never waits on the disk.
//!
//! Nothing is ever dropped: when the queue is full the caller waits until the logger catches
//! up, and each such wait is counted ([`LogStats::blocked_sends`]). Both sides poll (the logger
//! sleeps 1 ms when the queue is empty), so queuing a frame is a lock-free copy with no system
//! call: a blocking receiver would turn every send into a futex wake-up. The queue holds
//! [`QUEUE_CAPACITY`] messages, about four seconds of simulated time, far more than the
//! longest chunk flush measured (7 ms, docs/architecture.md).

use crate::error::LogError;
use crate::event::Event;
use crate::foxglove::{self, FrameTransform};
use crate::input::LoggedInput;
use crate::meta::{METADATA_NAME, RunMetadata};
use crate::profile::LogProfile;
use crate::schema::{
    self, DiagnosticsCodec, ENCODING, EventCodec, InputCodec, SensorCodec, TorqueCodec, TruthCodec,
};
use crate::{TICK_NS, topic};
use exo_frames::{DiagnosticsFrame, SensorFrame, TorqueFrame, TruthFrame};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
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
    /// `/tf` (Foxglove frame transforms).
    pub tf: u64,
    /// `/log` (Foxglove log lines, one per event).
    pub log: u64,
    /// `/robot_description` (the URDF, once).
    pub robot_description: u64,
    /// `/input` (the controller's inputs where they were not the tick's `/sensor` frame).
    pub input: u64,
}

impl ChannelCounts {
    /// All channels together.
    pub fn total(&self) -> u64 {
        self.sensor
            + self.torque
            + self.diagnostics
            + self.truth
            + self.events
            + self.tf
            + self.log
            + self.robot_description
            + self.input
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
    Transforms(u64, Vec<FrameTransform>),
    RobotDescription(u64, Arc<str>),
    Input(LoggedInput),
    /// Failure injection: the disk is full from here on.
    DiskFull,
}

/// A tap on the logger thread: every message it writes, already encoded, is offered here too
/// (the live view, `crate::live`). Called from the logger thread, never from the control loop;
/// it must not block (a slow consumer drops and counts on its own side).
pub trait MessageTap: Send {
    /// The channels, once, before any message: `(topic, schema name, schema data)` by index.
    fn channels(&mut self, channels: &[(&'static str, &'static str, Arc<[u8]>)]);
    /// One message of channel `index` at log time `log_time_ns`.
    fn message(&mut self, index: usize, log_time_ns: u64, data: &[u8]);
}

/// How a log is written: which profile, and an optional tap (the live view).
#[derive(Default)]
pub struct LogOptions {
    /// What is kept at which rate.
    pub profile: LogProfile,
    /// Also offer every written message here.
    pub tap: Option<Box<dyn MessageTap>>,
}

impl std::fmt::Debug for LogOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LogOptions")
            .field("profile", &self.profile)
            .field("tap", &self.tap.is_some())
            .finish()
    }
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
    profile: LogProfile,
}

impl LogWriter {
    /// Creates (truncates) the file, writes the header, schemas, channels and the run metadata,
    /// and starts the logger thread. Errors here are immediate (a missing directory, no
    /// permission); later write errors are reported by [`LogWriter::finish`].
    pub fn create(path: &Path, meta: &RunMetadata) -> Result<LogWriter, LogError> {
        LogWriter::create_with(path, meta, LogOptions::default())
    }

    /// [`LogWriter::create`] with a profile and a tap.
    pub fn create_with(
        path: &Path,
        meta: &RunMetadata,
        options: LogOptions,
    ) -> Result<LogWriter, LogError> {
        let mut map = meta.to_map()?;
        map.insert(
            crate::meta::START_UNIX_NS.into(),
            crate::meta::unix_now_ns().to_string(),
        );
        map.insert(
            crate::meta::LOG_PROFILE.into(),
            options.profile.name().into(),
        );
        let profile = options.profile;
        let file = File::create(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let full = Arc::new(AtomicBool::new(false));
        let disk = Disk {
            file,
            full: full.clone(),
        };
        let mut sink =
            Sink::new(BufWriter::new(disk), profile, options.tap, full).map_err(with_path(path))?;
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
            profile,
        })
    }

    /// The profile this log is written with.
    pub fn profile(&self) -> LogProfile {
        self.profile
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

    /// Logs a diagnostics frame (if the profile keeps this tick's).
    pub fn diagnostics(&self, f: &DiagnosticsFrame) {
        if self.profile.keeps_diagnostics(f.tick) {
            self.send(Item::Diagnostics(*f));
        }
    }

    /// Logs a simulator-truth frame (if the profile keeps this tick's).
    pub fn truth(&self, f: &TruthFrame) {
        if self.profile.keeps_truth(f.tick) {
            self.send(Item::Truth(*f));
        }
    }

    /// Logs one input the controller took at a tick where its inputs were not that tick's
    /// `/sensor` frame, once (`crate::input`): every input of such a tick, in order.
    pub fn input(&self, i: &LoggedInput) {
        self.send(Item::Input(*i));
    }

    /// Logs an event, on `/events` and as a line on `/log`.
    pub fn event(&self, e: &Event) {
        self.send(Item::Event(e.clone()));
    }

    /// True when `/tf` takes a message at this tick (the profile's viewing rate): producers
    /// compute transforms only then.
    pub fn transforms_due(&self, tick: u64) -> bool {
        tick.is_multiple_of(self.profile.tf_period_ticks())
    }

    /// Logs the frame tree at `tick` on `/tf` (whatever the rate; see
    /// [`LogWriter::transforms_due`]).
    pub fn transforms(&self, tick: u64, transforms: Vec<FrameTransform>) {
        self.send(Item::Transforms(tick, transforms));
    }

    /// Logs the robot model (URDF text) on `/robot_description`, normally once at the start.
    pub fn robot_description(&self, tick: u64, urdf: &str) {
        self.send(Item::RobotDescription(tick, urdf.into()));
    }

    /// The log file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Failure injection (`exo sim --fault log:full@T`): every write to the file after the
    /// messages queued so far fails as on a full disk (`ENOSPC`). What reached the file
    /// before stays readable; [`LogWriter::finish`] reports the failure and counts the
    /// messages not written.
    pub fn inject_disk_full(&self) {
        self.send(Item::DiskFull);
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

/// The log's file, which can be made to fail as a full disk does (failure injection).
#[derive(Debug)]
struct Disk {
    file: File,
    full: Arc<AtomicBool>,
}

impl Disk {
    fn check(&self) -> std::io::Result<()> {
        if self.full.load(Ordering::Relaxed) {
            Err(std::io::Error::new(
                std::io::ErrorKind::StorageFull,
                "No space left on device (injected fault)",
            ))
        } else {
            Ok(())
        }
    }
}

impl std::io::Write for Disk {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.check()?;
        self.file.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.check()?;
        self.file.flush()
    }
}

impl std::io::Seek for Disk {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.file.seek(pos)
    }
}

/// The logger thread's side: the MCAP writer and the channel ids.
struct Sink {
    writer: mcap::Writer<BufWriter<Disk>>,
    disk_full: Arc<AtomicBool>,
    channels: [u16; CHANNELS],
    sequence: [u32; CHANNELS],
    counts: ChannelCounts,
    buf: Vec<u8>,
    tap: Option<Box<dyn MessageTap>>,
}

const SENSOR: usize = 0;
const TORQUE: usize = 1;
const DIAGNOSTICS: usize = 2;
const TRUTH: usize = 3;
const EVENTS: usize = 4;
const TF: usize = 5;
const LOG: usize = 6;
const ROBOT_DESCRIPTION: usize = 7;
const INPUT: usize = 8;
const CHANNELS: usize = 9;

/// Every channel: topic, schema name and schema data, in slot order.
pub(crate) fn channel_table() -> [(&'static str, &'static str, Arc<[u8]>); CHANNELS] {
    let exo: Arc<[u8]> = schema::file_descriptor_set().into();
    [
        (topic::SENSOR, SensorCodec::NAME, exo.clone()),
        (topic::TORQUE, TorqueCodec::NAME, exo.clone()),
        (topic::DIAGNOSTICS, DiagnosticsCodec::NAME, exo.clone()),
        (topic::TRUTH, TruthCodec::NAME, exo.clone()),
        (topic::EVENTS, EventCodec::NAME, exo.clone()),
        (
            topic::TF,
            foxglove::FRAME_TRANSFORMS,
            foxglove::FRAME_TRANSFORMS_FDS.into(),
        ),
        (topic::LOG, foxglove::LOG, foxglove::LOG_FDS.into()),
        (
            topic::ROBOT_DESCRIPTION,
            foxglove::ROBOT_DESCRIPTION,
            foxglove::robot_description_fds().into(),
        ),
        (topic::INPUT, InputCodec::NAME, exo),
    ]
}

impl Sink {
    fn new(
        out: BufWriter<Disk>,
        profile: LogProfile,
        mut tap: Option<Box<dyn MessageTap>>,
        disk_full: Arc<AtomicBool>,
    ) -> Result<Sink, LogError> {
        let mut writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // One compression thread is faster than the default pool on these 2-core machines.
            .compression_threads(0)
            // zstd level 1: measured here 25 % less logger CPU than the default level 3 for a
            // 7 % larger file (simulated minute: 12.3 MB vs 11.5 MB); the logger shares the two
            // cores with the simulator and the controller.
            .compression_level(profile.zstd_level())
            .chunk_size(Some(CHUNK_SIZE))
            .profile("")
            .library(concat!("exo-log ", env!("CARGO_PKG_VERSION")))
            .create(out)
            .map_err(mcap_err("writing the MCAP header"))?;
        let table = channel_table();
        let mut channels = [0u16; CHANNELS];
        for (slot, (topic, name, set)) in table.iter().enumerate() {
            let schema = writer
                .add_schema(name, ENCODING, set)
                .map_err(mcap_err("writing a schema"))?;
            channels[slot] = writer
                .add_channel(schema, topic, ENCODING, &BTreeMap::new())
                .map_err(mcap_err("writing a channel"))?;
        }
        if let Some(t) = tap.as_mut() {
            t.channels(&table);
        }
        Ok(Sink {
            writer,
            disk_full,
            channels,
            sequence: [0; CHANNELS],
            counts: ChannelCounts::default(),
            buf: Vec::with_capacity(512),
            tap,
        })
    }

    fn write(&mut self, item: &Item) -> Result<(), LogError> {
        if let Item::DiskFull = item {
            self.disk_full.store(true, Ordering::Relaxed);
            return Ok(());
        }
        if let Item::Event(e) = item {
            // Every event is also a Foxglove log line.
            self.buf.clear();
            foxglove::encode_log(e, &mut self.buf);
            self.counts.log += 1;
            self.emit(LOG, e.tick())?;
        }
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
            Item::Transforms(tick, t) => {
                foxglove::encode_frame_transforms(*tick, t, &mut self.buf);
                self.counts.tf += 1;
                (TF, *tick)
            }
            Item::RobotDescription(tick, urdf) => {
                foxglove::encode_robot_description(urdf, &mut self.buf);
                self.counts.robot_description += 1;
                (ROBOT_DESCRIPTION, *tick)
            }
            Item::Input(i) => {
                InputCodec::encode(&i.to_record(), &mut self.buf);
                self.counts.input += 1;
                (INPUT, i.tick)
            }
            Item::DiskFull => return Ok(()),
        };
        self.emit(slot, tick)
    }

    /// Writes `self.buf` as the next message of channel `slot` and offers it to the tap.
    fn emit(&mut self, slot: usize, tick: u64) -> Result<(), LogError> {
        let time = tick.saturating_mul(TICK_NS);
        let header = mcap::records::MessageHeader {
            channel_id: self.channels[slot],
            sequence: self.sequence[slot],
            log_time: time,
            publish_time: time,
        };
        self.sequence[slot] = self.sequence[slot].wrapping_add(1);
        if let Some(t) = self.tap.as_mut() {
            t.message(slot, time, &self.buf);
        }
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
