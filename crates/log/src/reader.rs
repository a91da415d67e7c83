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
use crate::meta::{METADATA_NAME, RunMetadata};
use crate::schema::{DiagnosticsCodec, ENCODING, EventCodec, SensorCodec, TorqueCodec, TruthCodec};
use exo_frames::{DiagnosticsFrame, SensorFrame, TorqueFrame, TruthFrame};
use mcap::records::Record;
use std::collections::HashMap;
use std::path::Path;

/// Undecodable messages reported by name; the rest are only counted.
const MAX_REPORTED: usize = 5;

/// Everything read from a log, in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogContents {
    /// The run metadata, if the file has an `exo.run` record.
    pub metadata: Option<RunMetadata>,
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
    /// Messages on channels that are not exo channels (another tool's), counted and skipped.
    pub other_messages: u64,
    /// `None` for a complete, intact file. Otherwise what was wrong (truncated, a damaged
    /// chunk, undecodable messages, no footer): everything before and around it was read.
    pub truncated: Option<String>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Sensor,
    Torque,
    Diagnostics,
    Truth,
    Event,
    Other,
}

#[derive(Debug, Default)]
struct State {
    out: LogContents,
    schemas: HashMap<u16, (String, String)>,
    channels: HashMap<u16, (Kind, String)>,
    problems: Vec<String>,
    undecodable: u64,
    messages: u64,
    last_log_time: u64,
    past_data_end: bool,
    footer: bool,
}

/// Reads a log file. See [`read_bytes`].
pub fn read(path: &Path) -> Result<LogContents, LogError> {
    let bytes = std::fs::read(path).map_err(|source| LogError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_bytes(&bytes).map_err(|e| match e {
        LogError::Unreadable { reason } => LogError::Unreadable {
            reason: format!("{}: {reason}", path.display()),
        },
        other => other,
    })
}

/// Reads a log held in memory. A truncated or damaged file gives what was readable, with
/// [`LogContents::truncated`] saying what was not; a file with nothing readable (not MCAP,
/// empty, or damaged before its first message) is [`LogError::Unreadable`].
pub fn read_bytes(buf: &[u8]) -> Result<LogContents, LogError> {
    if buf.is_empty() {
        return Err(unreadable("the file is empty"));
    }
    if !buf.starts_with(mcap::MAGIC) {
        return Err(unreadable(
            "not an MCAP file (it does not start with the MCAP magic bytes)",
        ));
    }
    let mut st = State::default();
    // Records whose length fields overrun them end the readable part (record_check.rs).
    let magic = mcap::MAGIC.len();
    let (good, damage) = crate::record_check::checked_prefix(&buf[magic..]);
    let buf = &buf[..magic + good];
    st.problems.extend(damage);
    let records =
        mcap::read::LinearReader::new_with_options(buf, mcap::read::Options::IgnoreEndMagic.into())
            .map_err(|e| unreadable(&format!("not a readable MCAP file: {e}")))?;
    let mut records = records;
    loop {
        let Ok(next) = guarded_next(&mut records) else {
            st.problems.push(panicked(st.messages));
            break;
        };
        match next {
            None => break,
            Some(Ok(Record::Chunk { header, data })) => read_chunk(&mut st, header, &data),
            Some(Ok(Record::Footer(_))) => st.footer = true,
            Some(Ok(r)) => handle(&mut st, r),
            Some(Err(e)) => {
                st.problems.push(format!(
                    "the file ends in the middle of a record or is damaged after {} messages \
                     (last log time {:.3} s): {e}; everything before was read",
                    st.messages,
                    st.last_log_time as f64 * 1e-9
                ));
                break;
            }
        }
    }
    if st.problems.is_empty() && !(st.footer && buf.ends_with(mcap::MAGIC)) {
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

fn read_chunk(st: &mut State, header: mcap::records::ChunkHeader, data: &[u8]) {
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

fn handle(st: &mut State, record: Record<'_>) {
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
        }
        Record::Message { header, data } => {
            st.messages += 1;
            st.last_log_time = header.log_time;
            let Some((kind, topic)) = st.channels.get(&header.channel_id) else {
                st.undecodable += 1;
                return;
            };
            if let Err(e) = decode_into(&mut st.out, *kind, &data) {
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

fn decode_into(out: &mut LogContents, kind: Kind, data: &[u8]) -> Result<(), crate::DecodeError> {
    match kind {
        Kind::Sensor => out.sensors.push(SensorCodec::decode(data)?),
        Kind::Torque => out.torques.push(TorqueCodec::decode(data)?),
        Kind::Diagnostics => out.diagnostics.push(DiagnosticsCodec::decode(data)?),
        Kind::Truth => out.truths.push(TruthCodec::decode(data)?),
        Kind::Event => out
            .events
            .push(Event::from_record(EventCodec::decode(data)?)?),
        Kind::Other => out.other_messages += 1,
    }
    Ok(())
}
