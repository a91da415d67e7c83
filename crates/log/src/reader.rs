//! The tolerant reader: every readable message of an exo log back into frames, bit-exact, and
//! a plain statement of whatever could not be read.
//!
//! A log cut short (a killed process, a full disk) ends inside a record; a damaged one has a
//! chunk whose CRC or compression fails. Both are common enough in the field that a reader which
//! gives up on the whole file would lose hours of data, so this one reads record by record,
//! skips a damaged chunk whose framing is intact, stops at the first record it cannot frame, and
//! reports all of it in [`LogContents::truncated`]. Chunks are decompressed here with the
//! output bounded by the chunk header (at most 256 MiB), so damaged lengths cannot make the
//! reader allocate without limit, and a panic inside the MCAP library on damaged input is
//! caught and reported like any other damage.

use crate::error::LogError;
use crate::event::Event;
use crate::foxglove;
use crate::input::LoggedInput;
use crate::meta::{LOG_PROFILE, METADATA_NAME, RunMetadata, START_UNIX_NS};
use crate::schema::{
    DiagnosticsCodec, ENCODING, EventCodec, InputCodec, SensorCodec, TorqueCodec, TruthCodec,
};
use exo_frames::{DiagnosticsFrame, SensorFrame, TorqueFrame, TruthFrame};
use mcap::records::Record;
use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

/// Undecodable messages reported by name; the rest are only counted.
const MAX_REPORTED: usize = 5;

/// Largest record accepted outside a chunk (a chunk of compressed data, a metadata record):
/// a damaged length claiming more is not believed, so it cannot trigger a huge allocation.
const MAX_RECORD_BYTES: u64 = 256 << 20;

/// One decoded message, handed to the caller of [`stream`] as it is read.
#[derive(Clone, Debug, PartialEq)]
pub enum Message {
    /// `/sensor`.
    Sensor(SensorFrame),
    /// `/torque`.
    Torque(TorqueFrame),
    /// `/diagnostics`.
    Diagnostics(DiagnosticsFrame),
    /// `/truth`.
    Truth(TruthFrame),
    /// `/events`.
    Event(Event),
    /// `/robot_description`: the URDF text.
    RobotDescription(String),
    /// `/input`.
    Input(LoggedInput),
}

/// What [`stream`] found besides the messages it handed over.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StreamSummary {
    /// The run metadata, if the file has an `exo.run` record.
    pub metadata: Option<RunMetadata>,
    /// `start_unix_ns` from the metadata: wall-clock creation time, ns since the Unix epoch.
    pub start_unix_ns: Option<u64>,
    /// `log_profile` from the metadata (`full`, `compact`).
    pub profile: Option<String>,
    /// Messages on `/tf` and `/log` (Foxglove's channels, for viewers: counted, not decoded).
    pub viewer_messages: u64,
    /// Messages on channels that are not exo channels (another tool's), counted and skipped.
    pub other_messages: u64,
    /// `None` for a complete, intact file; otherwise what was wrong (see [`LogContents`]).
    pub truncated: Option<String>,
}

/// Everything read from a log, in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogContents {
    /// The run metadata, if the file has an `exo.run` record.
    pub metadata: Option<RunMetadata>,
    /// `start_unix_ns` from the metadata (wall clock; not part of `metadata`, so two runs of
    /// the same scenario and seed compare equal).
    pub start_unix_ns: Option<u64>,
    /// `log_profile` from the metadata.
    pub profile: Option<String>,
    /// `/sensor`.
    pub sensors: Vec<SensorFrame>,
    /// `/torque`.
    pub torques: Vec<TorqueFrame>,
    /// `/diagnostics`.
    pub diagnostics: Vec<DiagnosticsFrame>,
    /// `/truth`.
    pub truths: Vec<TruthFrame>,
    /// `/events`.
    pub events: Vec<Event>,
    /// `/input` (log format 4): the controller's inputs where they were not the tick's
    /// `/sensor` frame; `crate::input_sequence` rebuilds the whole sequence.
    pub inputs: Vec<LoggedInput>,
    /// `/robot_description`, the last one in the file.
    pub robot_description: Option<String>,
    /// Messages on `/tf` and `/log`, counted.
    pub viewer_messages: u64,
    /// Messages on channels that are not exo channels (another tool's), counted and skipped.
    pub other_messages: u64,
    /// `None` for a complete, intact file. Otherwise what was wrong (truncated, a damaged
    /// chunk, undecodable messages, no footer): everything before and around it was read.
    pub truncated: Option<String>,
}

impl LogContents {
    /// The run-time parameter changes' audit events, in log order.
    pub fn parameter_changes(&self) -> impl Iterator<Item = &crate::ParameterChange> {
        self.events.iter().filter_map(|e| match e {
            crate::Event::ParameterChange(c) => Some(c),
            _ => None,
        })
    }

    fn push(&mut self, m: Message) {
        match m {
            Message::Sensor(f) => self.sensors.push(f),
            Message::Torque(f) => self.torques.push(f),
            Message::Diagnostics(f) => self.diagnostics.push(f),
            Message::Truth(f) => self.truths.push(f),
            Message::Event(e) => self.events.push(e),
            Message::RobotDescription(u) => self.robot_description = Some(u),
            Message::Input(i) => self.inputs.push(i),
        }
    }
}

/// Which of exo's channels a read decodes: messages on the others are skipped undecoded (a
/// pass over an hour's log that needs the truth frames alone need not decode the other
/// channels' four million messages). Combine with `|`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Channels(u8);

impl Channels {
    /// `/sensor`.
    pub const SENSOR: Self = Self(1);
    /// `/torque`.
    pub const TORQUE: Self = Self(1 << 1);
    /// `/diagnostics`.
    pub const DIAGNOSTICS: Self = Self(1 << 2);
    /// `/truth`.
    pub const TRUTH: Self = Self(1 << 3);
    /// `/events`.
    pub const EVENTS: Self = Self(1 << 4);
    /// `/input`.
    pub const INPUTS: Self = Self(1 << 5);
    /// `/robot_description`.
    pub const ROBOT_DESCRIPTION: Self = Self(1 << 6);
    /// Every exo channel.
    pub const ALL: Self = Self(0x7f);
    /// None: only the metadata and the summary of what was read.
    pub const NONE: Self = Self(0);

    /// These and `other` (`|`, usable in a `const`).
    pub const fn union(self, other: Self) -> Self {
        Self(self.0 | other.0)
    }

    /// Whether every channel of `other` is one of these.
    pub fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// Whether messages of `kind` are decoded (the viewer's and other tools' channels are
    /// counted, never decoded).
    fn decodes(self, kind: Kind) -> bool {
        let bit = match kind {
            Kind::Sensor => Self::SENSOR,
            Kind::Torque => Self::TORQUE,
            Kind::Diagnostics => Self::DIAGNOSTICS,
            Kind::Truth => Self::TRUTH,
            Kind::Event => Self::EVENTS,
            Kind::Input => Self::INPUTS,
            Kind::RobotDescription => Self::ROBOT_DESCRIPTION,
            Kind::Viewer | Kind::Other => return true,
        };
        self.contains(bit)
    }
}

impl std::ops::BitOr for Channels {
    type Output = Self;
    fn bitor(self, other: Self) -> Self {
        self.union(other)
    }
}

impl std::ops::BitOrAssign for Channels {
    fn bitor_assign(&mut self, other: Self) {
        self.0 |= other.0;
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Sensor,
    Torque,
    Diagnostics,
    Truth,
    Event,
    RobotDescription,
    Input,
    Viewer,
    Other,
}

struct State<'f> {
    out: StreamSummary,
    channels_wanted: Channels,
    sink: &'f mut dyn FnMut(Message),
    schemas: HashMap<u16, (String, String)>,
    channels: HashMap<u16, (Kind, String)>,
    problems: Vec<String>,
    undecodable: u64,
    messages: u64,
    last_log_time: u64,
    past_data_end: bool,
    footer: bool,
}

/// Reads a log file into memory. See [`read_bytes`]; for long logs use [`stream`], whose
/// memory does not grow with the file.
pub fn read(path: &Path) -> Result<LogContents, LogError> {
    let mut out = LogContents::default();
    let s = stream(path, Channels::ALL, &mut |m| out.push(m))?;
    Ok(with_summary(out, s))
}

/// Reads a log held in memory. A truncated or damaged file gives what was readable, with
/// [`LogContents::truncated`] saying what was not; a file with nothing readable (not MCAP,
/// empty, or damaged before its first message) is [`LogError::Unreadable`].
pub fn read_bytes(buf: &[u8]) -> Result<LogContents, LogError> {
    let mut out = LogContents::default();
    let s = stream_from(
        std::io::Cursor::new(buf),
        Some(buf.len() as u64),
        Channels::ALL,
        &mut |m| out.push(m),
    )?;
    Ok(with_summary(out, s))
}

fn with_summary(mut out: LogContents, s: StreamSummary) -> LogContents {
    out.metadata = s.metadata;
    out.start_unix_ns = s.start_unix_ns;
    out.profile = s.profile;
    out.viewer_messages = s.viewer_messages;
    out.other_messages = s.other_messages;
    out.truncated = s.truncated;
    out
}

/// Reads a log file record by record, handing each decoded message of `channels` to `sink` in
/// file order, and returns the metadata and what could not be read (damage is found in every
/// channel, decoded or not; an undecodable message only on a channel that is decoded). Memory
/// stays flat with the file's length: one chunk (≈ 1 MiB) is held at a time. The magic is
/// checked before anything else, so a file that is not MCAP (`/dev/zero`, a text file) is
/// refused after 8 bytes.
pub fn stream(
    path: &Path,
    channels: Channels,
    sink: &mut dyn FnMut(Message),
) -> Result<StreamSummary, LogError> {
    let file = std::fs::File::open(path).map_err(|source| LogError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    // A regular file's length bounds every record length; a device or a pipe has none.
    let len = file
        .metadata()
        .ok()
        .filter(|m| m.is_file())
        .map(|m| m.len());
    let r = std::io::BufReader::with_capacity(1 << 16, file);
    stream_from(r, len, channels, sink).map_err(|e| match e {
        LogError::Unreadable { reason } => LogError::Unreadable {
            reason: format!("{}: {reason}", path.display()),
        },
        other => other,
    })
}

/// Reads as many bytes as the source has, up to `buf.len()`; returns how many.
fn read_full(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// [`stream`] over any reader; `len` is the source's length when known.
pub fn stream_from(
    mut r: impl Read,
    len: Option<u64>,
    channels: Channels,
    sink: &mut dyn FnMut(Message),
) -> Result<StreamSummary, LogError> {
    let io = |e: std::io::Error| unreadable(&format!("cannot read the file: {e}"));
    let mut magic = [0u8; 8];
    let got = read_full(&mut r, &mut magic).map_err(io)?;
    if got == 0 {
        return Err(unreadable("the file is empty"));
    }
    if got < magic.len() || magic != *mcap::MAGIC {
        return Err(unreadable(
            "not an MCAP file (it does not start with the MCAP magic bytes)",
        ));
    }
    let mut st = State {
        out: StreamSummary::default(),
        channels_wanted: channels,
        sink,
        schemas: HashMap::new(),
        channels: HashMap::new(),
        problems: Vec::new(),
        undecodable: 0,
        messages: 0,
        last_log_time: 0,
        past_data_end: false,
        footer: false,
    };
    let mut at: u64 = 8;
    let mut body = Vec::new();
    let mut end_magic = false;
    loop {
        let mut head = [0u8; 9];
        let n = read_full(&mut r, &mut head).map_err(io)?;
        if n == 0 {
            break;
        }
        if st.footer {
            // After the footer only the closing magic may follow.
            end_magic = n == 8 && head[..8] == *mcap::MAGIC;
            if !end_magic {
                st.problems
                    .push("the file does not end with the MCAP magic after its footer".into());
            }
            break;
        }
        if n < head.len() {
            st.problems.push(cut_short(&st, "a record header"));
            break;
        }
        let op = head[0];
        let size = u64::from_le_bytes([
            head[1], head[2], head[3], head[4], head[5], head[6], head[7], head[8],
        ]);
        at += 9;
        let left = len.map(|l| l.saturating_sub(at));
        if size > MAX_RECORD_BYTES || left.is_some_and(|l| size > l) {
            st.problems.push(format!(
                "{} (a record at byte {} claims {size} bytes{})",
                cut_short(&st, "a record"),
                at - 9,
                left.map_or(String::new(), |l| format!(", {l} are left"))
            ));
            break;
        }
        body.resize(size as usize, 0);
        let n = read_full(&mut r, &mut body).map_err(io)?;
        at += n as u64;
        if n < body.len() {
            st.problems.push(cut_short(&st, "a record"));
            break;
        }
        if !crate::record_check::record_fits(op, &body) {
            st.problems.push(format!(
                "record {op:#04x} at byte {} has a field longer than the record (a damaged \
                 length) after {} messages; reading stopped there",
                at - 9 - size,
                st.messages
            ));
            break;
        }
        let Ok(parsed) =
            std::panic::catch_unwind(|| mcap::parse_record(op, &body).map(Record::into_owned))
        else {
            st.problems.push(panicked(st.messages));
            break;
        };
        match parsed {
            Ok(Record::Chunk { header, data }) => read_chunk(&mut st, header, &data),
            Ok(Record::Footer(_)) => st.footer = true,
            Ok(rec) => handle(&mut st, rec),
            Err(e) => {
                st.problems.push(format!(
                    "a record is damaged after {} messages (last log time {:.3} s): {e}; \
                     everything before was read",
                    st.messages,
                    st.last_log_time as f64 * 1e-9
                ));
                break;
            }
        }
    }
    if st.problems.is_empty() && !(st.footer && end_magic) {
        st.problems.push(
            "the file has no complete footer (the writer did not finish): all its messages were read"
                .into(),
        );
    }
    if st.undecodable > 0 {
        st.problems.push(format!(
            "{} messages could not be decoded and were skipped",
            st.undecodable
        ));
    }
    let nothing = st.messages == 0 && st.out.metadata.is_none() && st.channels.is_empty();
    if nothing && !st.problems.is_empty() {
        return Err(unreadable(&format!(
            "nothing readable: {}",
            st.problems.join("; ")
        )));
    }
    if !st.problems.is_empty() {
        st.out.truncated = Some(st.problems.join("; "));
    }
    Ok(st.out)
}

fn cut_short(st: &State<'_>, what: &str) -> String {
    format!(
        "the file ends in the middle of {what} after {} messages (last log time {:.3} s); \
         everything before was read",
        st.messages,
        st.last_log_time as f64 * 1e-9
    )
}

fn unreadable(reason: &str) -> LogError {
    LogError::Unreadable {
        reason: reason.to_string(),
    }
}

/// The next item, or `Err` if the MCAP library panicked on damaged input. Damage is expected
/// input here: the reader must end with what it has, not take the program down. (The bounds
/// checks above make this a backstop, not the rule.)
fn guarded_next<I: Iterator>(it: &mut I) -> Result<Option<I::Item>, ()> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| it.next())).map_err(drop)
}

fn panicked(messages: u64) -> String {
    format!(
        "the MCAP library failed on a damaged record after {messages} messages; reading stopped \
         there"
    )
}

/// Largest uncompressed chunk accepted (exo writes 1 MiB chunks; other writers use a few MiB).
/// A damaged header claiming more is not believed, so it cannot trigger a huge allocation.
const MAX_CHUNK_BYTES: u64 = 256 << 20;

fn read_chunk(st: &mut State<'_>, header: mcap::records::ChunkHeader, data: &[u8]) {
    let at = header.message_start_time as f64 * 1e-9;
    match decompress_chunk(&header, data) {
        Ok(records) => {
            // `sans_magic` bounds every record length by the decompressed buffer, and
            // record_check every length field inside a record.
            let (good, damage) = crate::record_check::checked_prefix(&records);
            if let Some(d) = damage {
                st.problems
                    .push(format!("a chunk starting at log time {at:.3} s: {d}"));
            }
            let mut it = mcap::read::LinearReader::sans_magic(&records[..good]);
            loop {
                let Ok(next) = guarded_next(&mut it) else {
                    st.problems.push(panicked(st.messages));
                    return;
                };
                match next {
                    None => return,
                    Some(Ok(r)) => handle(st, r),
                    Some(Err(e)) => {
                        st.problems.push(format!(
                            "a chunk starting at log time {at:.3} s is damaged ({e}); its \
                             messages from there on were skipped"
                        ));
                        return;
                    }
                }
            }
        }
        Err(why) => st.problems.push(format!(
            "a chunk starting at log time {at:.3} s cannot be read ({why}); its messages were \
             skipped"
        )),
    }
}

/// The chunk's records, decompressed with the output bounded by the header's
/// `uncompressed_size`, and checked against its CRC.
fn decompress_chunk(header: &mcap::records::ChunkHeader, data: &[u8]) -> Result<Vec<u8>, String> {
    let size = header.uncompressed_size;
    if size > MAX_CHUNK_BYTES {
        return Err(format!("its header claims {size} bytes uncompressed"));
    }
    let size = size as usize;
    let out = match header.compression.as_str() {
        "" => data.to_vec(),
        "zstd" => zstd::bulk::decompress(data, size).map_err(|e| format!("zstd: {e}"))?,
        "lz4" => {
            use std::io::Read;
            let mut out = Vec::with_capacity(size);
            lz4::Decoder::new(data)
                .and_then(|d| d.take(size as u64 + 1).read_to_end(&mut out))
                .map_err(|e| format!("lz4: {e}"))?;
            out
        }
        other => return Err(format!("unsupported compression {other:?}")),
    };
    if out.len() != size {
        return Err(format!(
            "{} bytes decompressed where the header says {size}",
            out.len()
        ));
    }
    if header.uncompressed_crc != 0 {
        let crc = crc32fast::hash(&out);
        if crc != header.uncompressed_crc {
            return Err(format!(
                "CRC {crc:#010x} where the header says {:#010x}",
                header.uncompressed_crc
            ));
        }
    }
    Ok(out)
}

fn handle(st: &mut State<'_>, record: Record<'_>) {
    match record {
        Record::Schema { header, .. } if !st.past_data_end => {
            st.schemas
                .insert(header.id, (header.name.clone(), header.encoding.clone()));
        }
        Record::Channel(ch) if !st.past_data_end => {
            let kind = match st.schemas.get(&ch.schema_id) {
                Some((name, enc)) if enc == ENCODING && ch.message_encoding == ENCODING => {
                    match name.as_str() {
                        SensorCodec::NAME => Kind::Sensor,
                        TorqueCodec::NAME => Kind::Torque,
                        DiagnosticsCodec::NAME => Kind::Diagnostics,
                        TruthCodec::NAME => Kind::Truth,
                        EventCodec::NAME => Kind::Event,
                        InputCodec::NAME => Kind::Input,
                        foxglove::ROBOT_DESCRIPTION => Kind::RobotDescription,
                        foxglove::FRAME_TRANSFORMS | foxglove::LOG => Kind::Viewer,
                        _ => Kind::Other,
                    }
                }
                _ => Kind::Other,
            };
            st.channels.insert(ch.id, (kind, ch.topic.clone()));
        }
        Record::Metadata(m) if m.name == METADATA_NAME => {
            let (meta, notes) = RunMetadata::from_map(&m.metadata);
            st.problems.extend(notes);
            st.out.metadata = Some(meta);
            st.out.start_unix_ns = m.metadata.get(START_UNIX_NS).and_then(|v| v.parse().ok());
            st.out.profile = m.metadata.get(LOG_PROFILE).cloned();
        }
        Record::Message { header, data } => {
            st.messages += 1;
            st.last_log_time = header.log_time;
            let Some((kind, topic)) = st.channels.get(&header.channel_id) else {
                st.undecodable += 1;
                return;
            };
            if !st.channels_wanted.decodes(*kind) {
                return;
            }
            let decoded = match kind {
                Kind::Viewer => {
                    st.out.viewer_messages += 1;
                    return;
                }
                Kind::Other => {
                    st.out.other_messages += 1;
                    return;
                }
                Kind::Sensor => SensorCodec::decode(&data).map(Message::Sensor),
                Kind::Torque => TorqueCodec::decode(&data).map(Message::Torque),
                Kind::Diagnostics => DiagnosticsCodec::decode(&data).map(Message::Diagnostics),
                Kind::Truth => TruthCodec::decode(&data).map(Message::Truth),
                Kind::Event => EventCodec::decode(&data)
                    .and_then(Event::from_record)
                    .map(Message::Event),
                Kind::Input => InputCodec::decode(&data)
                    .and_then(LoggedInput::from_record)
                    .map(Message::Input),
                Kind::RobotDescription => {
                    foxglove::decode_robot_description(&data).map(Message::RobotDescription)
                }
            };
            if let Err(e) = decoded.map(|m| (st.sink)(m)) {
                if st.undecodable < MAX_REPORTED as u64 {
                    st.problems.push(format!(
                        "message {} on {topic} at log time {:.3} s: {e}",
                        header.sequence,
                        header.log_time as f64 * 1e-9
                    ));
                }
                st.undecodable += 1;
            }
        }
        Record::DataEnd(_) => st.past_data_end = true,
        _ => {}
    }
}
