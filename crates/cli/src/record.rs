//! `exo record --serial PORT`: records a board's telemetry (the exo link, `docs/link.md`) into
//! an MCAP log with the simulator's channels (sensor, torque, diagnostics, events) and the
//! board's profile in the metadata, so `exo review`, Foxglove and Python's `mcap` read it like
//! a simulated run.
//!
//! On start it asks the board for the profile it runs (an empty `Profile` message) and, with
//! `--decimate N`, sets the telemetry rate; then it writes every frame that arrives until
//! Ctrl-C, `--duration`, or the port closing, and finalises the log in every case. Nothing is
//! dropped silently: the board reports records its queue could not hold (`TelemetryDropped`
//! events), the link's own losses (`link_seq` gaps, bad CRC) are counted, and both go into
//! the log as events and into the summary.

use crate::exit::Status;
use crate::out::outln;
use crate::output::Output;
use anyhow::{Context, bail};
use exo_frames::TorqueFrame;
use exo_link::message::{EventCode, Message, TelemetryRate, board};
use exo_link::{Decoder, MAX_ENCODED};
use exo_log::{Event, LogWriter, RunMetadata, derive_events};
use std::io::Read;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Arguments of `exo record`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The board's serial port (USB CDC: /dev/ttyACM0; a QEMU `-serial pty`: /dev/pts/N).
    #[arg(long)]
    pub serial: PathBuf,
    /// Baud rate of a UART (ignored by USB CDC and ptys, which run at their own speed).
    #[arg(long, default_value_t = 2_000_000)]
    pub baud: u32,
    /// The MCAP log (default: out/board-<unix time>.mcap). An existing file is refused unless
    /// `--force`; the log appears under this name only when the recording ends.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace an existing `--out` file.
    #[arg(long)]
    pub force: bool,
    /// Stop after this many seconds of the board's ticks (default: until Ctrl-C).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Telemetry of every N-th tick only (1 = all 1000 per second). The full rate needs
    /// ≈ 470 kB/s (USB full speed); see docs/link.md for the budget.
    #[arg(long)]
    pub decimate: Option<u16>,
    /// How long to wait for the board's profile, s.
    #[arg(long, default_value_t = 5.0)]
    pub wait: f64,
}

/// The port: a serial device (or pty) in raw mode, reads returning after at most 100 ms.
fn open(args: &Args) -> anyhow::Result<std::fs::File> {
    use std::os::fd::AsRawFd;
    let file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags_noctty()
        .open(&args.serial)
        .with_context(|| format!("opening the serial port {}", args.serial.display()))?;
    let fd = file.as_raw_fd();
    // SAFETY: `termios` is plain data, fully written by `tcgetattr` before it is read; `fd` is
    // the open descriptor owned by `file`, alive across these calls.
    let ok = unsafe {
        let mut t: libc::termios = std::mem::zeroed();
        if libc::tcgetattr(fd, &mut t) != 0 {
            false
        } else {
            // Raw: no echo, no line editing, no CR/LF translation, no XON/XOFF, 8N1.
            libc::cfmakeraw(&mut t);
            t.c_cflag |= libc::CLOCAL | libc::CREAD;
            t.c_cc[libc::VMIN] = 0;
            t.c_cc[libc::VTIME] = 1;
            let speed = baud_constant(args.baud);
            libc::cfsetispeed(&mut t, speed);
            libc::cfsetospeed(&mut t, speed);
            libc::tcsetattr(fd, libc::TCSANOW, &t) == 0
        }
    };
    if !ok {
        bail!(
            "{} is not a serial port (cannot set raw mode: {})",
            args.serial.display(),
            std::io::Error::last_os_error()
        );
    }
    Ok(file)
}

/// The termios speed of a baud rate (the nearest standard one at or below it).
fn baud_constant(baud: u32) -> libc::speed_t {
    const SPEEDS: [(u32, libc::speed_t); 8] = [
        (4_000_000, libc::B4000000),
        (3_000_000, libc::B3000000),
        (2_000_000, libc::B2000000),
        (1_000_000, libc::B1000000),
        (921_600, libc::B921600),
        (460_800, libc::B460800),
        (230_400, libc::B230400),
        (115_200, libc::B115200),
    ];
    SPEEDS
        .iter()
        .find(|(b, _)| baud >= *b)
        .map_or(libc::B115200, |(_, s)| *s)
}

/// `O_NOCTTY`: opening the port must not make it our controlling terminal.
trait NoCtty {
    fn custom_flags_noctty(&mut self) -> &mut Self;
}

impl NoCtty for std::fs::OpenOptions {
    fn custom_flags_noctty(&mut self) -> &mut Self {
        use std::os::unix::fs::OpenOptionsExt;
        self.custom_flags(libc::O_NOCTTY)
    }
}

fn send(port: &mut std::fs::File, msg: &Message<'_>, seq: u16) -> anyhow::Result<()> {
    use std::io::Write;
    let mut buf = vec![0u8; MAX_ENCODED];
    let n = msg
        .encode(seq, &mut buf)
        .map_err(|e| anyhow::anyhow!("encoding {}: {e:?}", msg.msg_type().name()))?;
    port.write_all(&buf[..n]).context("writing to the board")?;
    Ok(())
}

/// One read: `Ok(0)` is "nothing within 100 ms" (VTIME), not the end; the end is an error
/// (EIO when a pty's other side closes) or `read` failing.
fn read_some(port: &mut std::fs::File, buf: &mut [u8]) -> std::io::Result<usize> {
    port.read(buf)
}

/// Runs `exo record`.
pub fn run(args: Args) -> anyhow::Result<ExitCode> {
    if args.decimate == Some(0) {
        bail!("--decimate must be at least 1");
    }
    let mut port = open(&args)?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst))
            .context("installing the Ctrl-C handler")?;
    }
    let mut seq = 0u16;
    if let Some(n) = args.decimate {
        send(
            &mut port,
            &Message::TelemetryRate(TelemetryRate {
                decimation: n,
                reserved: 0,
            }),
            seq,
        )?;
        seq += 1;
    }
    send(&mut port, &Message::Profile(&[]), seq)?;

    // The board's profile first: it goes into the log's metadata.
    let mut decoder: Box<Decoder> = Box::new(Decoder::new());
    let mut buf = vec![0u8; 4096];
    let deadline = Instant::now() + Duration::from_secs_f64(args.wait.max(0.1));
    let mut pending: Vec<Vec<u8>> = Vec::new();
    let profile_toml = loop {
        if Instant::now() >= deadline || stop.load(Ordering::SeqCst) {
            bail!(
                "no profile from the board on {} within {} s: is it running the exo firmware, \
                 and is this its telemetry port?",
                args.serial.display(),
                args.wait
            );
        }
        let n = match read_some(&mut port, &mut buf) {
            Ok(0) => continue,
            Ok(n) => n,
            Err(e) => return Err(e).context("reading the board"),
        };
        let mut found = None;
        for b in &buf[..n] {
            if let Some(f) = decoder.push(*b) {
                match Message::decode(&f) {
                    Ok(Message::Profile(p)) if !p.is_empty() => {
                        let config: exo_control::Config = postcard::from_bytes(p)
                            .context("the board's profile does not decode as exo's Config")?;
                        found = Some(exo_profile::to_toml_string(&config));
                    }
                    // Frames before the profile are kept and logged after it.
                    _ => pending.push(f.payload.to_vec_with_type(f.msg_type)),
                }
            }
        }
        if let Some(t) = found {
            break t;
        }
    };

    let out = args.out.clone().unwrap_or_else(|| {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        PathBuf::from(format!("out/board-{now}.mcap"))
    });
    let output = Output::prepare(&out, args.force, &[args.serial.as_path()])?;
    let meta = RunMetadata {
        scenario: "board".into(),
        assist: true,
        seed: 0,
        profile_toml,
        extra: vec![
            ("controller".into(), "board (exo record)".into()),
            ("serial_port".into(), args.serial.display().to_string()),
            (
                "decimation".into(),
                args.decimate
                    .map_or("as set on the board".into(), |n| n.to_string()),
            ),
        ],
    };
    let log = LogWriter::create(output.temp(), &meta)
        .with_context(|| format!("creating {}", out.display()))?;
    let mut rec = Recorder {
        log: &log,
        prev: None,
        first_tick: None,
        last_tick: 0,
        frames: [0; 3],
        dropped_reported: 0,
    };
    for p in &pending {
        rec.message(p[0], &p[1..]);
    }
    let limit = args.duration.map(|s| (s * 1000.0).round() as u64);
    let why = loop {
        if stop.load(Ordering::SeqCst) {
            break "Ctrl-C".to_owned();
        }
        if let (Some(limit), Some(first)) = (limit, rec.first_tick)
            && rec.last_tick.saturating_sub(first) >= limit
        {
            break "--duration reached".to_owned();
        }
        let n = match read_some(&mut port, &mut buf) {
            Ok(0) => continue,
            Ok(n) => n,
            // A pty whose other side closed (the QEMU image exited) reads EIO.
            Err(e) if e.raw_os_error() == Some(libc::EIO) => break "the port closed".to_owned(),
            Err(e) => break format!("the port failed: {e}"),
        };
        for b in &buf[..n] {
            if let Some(f) = decoder.push(*b) {
                rec.message(f.msg_type, f.payload);
            }
        }
    };
    let stats = *decoder.stats();
    log.event(&Event::Message {
        tick: rec.last_tick,
        text: format!("recording ended ({why}); link from the board: {stats:?}"),
    });
    let (frames, dropped) = (rec.frames, rec.dropped_reported);
    let _ = rec;
    log.finish().context("finalising the log")?;
    let path = output.publish()?;
    outln!(
        "exo record: {} sensor, {} torque, {} diagnostics frames from {} into {} ({why})",
        frames[0],
        frames[1],
        frames[2],
        args.serial.display(),
        path.display()
    );
    outln!(
        "  link: {} frames, {} lost (link_seq gaps), {} bad CRC, {} malformed, {} resyncs; \
         board dropped {} telemetry records",
        stats.frames,
        stats.drops,
        stats.bad_crc,
        stats.malformed,
        stats.resyncs,
        dropped
    );
    Ok(Status::Success.into())
}

/// Writes received messages into the log.
struct Recorder<'a> {
    log: &'a LogWriter,
    prev: Option<TorqueFrame>,
    first_tick: Option<u64>,
    last_tick: u64,
    /// Sensor, torque, diagnostics frames written.
    frames: [u64; 3],
    dropped_reported: u32,
}

impl Recorder<'_> {
    fn message(&mut self, msg_type: u8, payload: &[u8]) {
        let frame = exo_link::FrameRef {
            msg_type,
            link_seq: 0,
            payload,
        };
        match Message::decode(&frame) {
            Ok(Message::Sensor(f)) => {
                self.log.sensor(&f);
                self.frames[0] += 1;
            }
            Ok(Message::Torque(t)) => {
                self.first_tick.get_or_insert(t.tick);
                self.last_tick = self.last_tick.max(t.tick);
                self.log.torque(&t);
                for e in derive_events(self.prev.as_ref(), &t) {
                    self.log.event(&e);
                }
                self.prev = Some(t);
                self.frames[1] += 1;
            }
            Ok(Message::Diagnostics(d)) => {
                self.log.diagnostics(&d);
                self.frames[2] += 1;
            }
            Ok(Message::Event(e)) => {
                let name = EventCode::from_code(e.code).map_or("unknown event", |c| c.name());
                if e.code == EventCode::TelemetryDropped as u16 {
                    self.dropped_reported = e.value;
                }
                self.log.event(&Event::Message {
                    tick: e.tick,
                    text: format!("board: {name} (value {})", e.value),
                });
            }
            Ok(Message::Hello(h)) => {
                let b = match h.board {
                    board::STM32F407 => "STM32F407",
                    board::QEMU_AN386 => "QEMU mps2-an386",
                    _ => "unknown board",
                };
                self.log.event(&Event::Message {
                    tick: self.last_tick,
                    text: format!("board: {b} booted, core clock {} Hz", h.core_clock_hz),
                });
            }
            Ok(Message::Stats(s)) => self.log.event(&Event::Message {
                tick: s.tick,
                text: format!("board link statistics: {s:?}"),
            }),
            Ok(_) => {}
            Err(e) => self.log.event(&Event::Message {
                tick: self.last_tick,
                text: format!("undecodable link message type {msg_type:#04x}: {e:?}"),
            }),
        }
    }
}

/// A payload with its type byte in front (frames kept before the log exists).
trait WithType {
    fn to_vec_with_type(&self, t: u8) -> Vec<u8>;
}

impl WithType for [u8] {
    fn to_vec_with_type(&self, t: u8) -> Vec<u8> {
        let mut v = Vec::with_capacity(self.len() + 1);
        v.push(t);
        v.extend_from_slice(self);
        v
    }
}
