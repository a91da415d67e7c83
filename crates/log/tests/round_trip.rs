//! Write → read round trips of every channel, bit-exact, and the reader's tolerance of
//! truncated, damaged and foreign files.

use exo_frames::{
    DiagnosticsFrame, Fault, FaultFlags, IntoBytes, Leg, Phase, SensorFrame, TorqueFrame,
    TruthFrame,
};
use exo_log::{
    Channels, Event, LogContents, LogError, LogWriter, Message, RunMetadata, read, read_bytes,
};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("exo-log-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Deterministic pseudo-random bits, so every byte pattern of the frames is exercised
/// (including NaNs with payloads, infinities, negative zero and subnormals).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }
    fn fill(&mut self, bytes: &mut [u8]) {
        for b in bytes {
            *b = (self.next() >> 56) as u8;
        }
    }
}

fn random<T: exo_frames::FromBytes + IntoBytes + Default>(rng: &mut Lcg) -> T {
    let mut f = T::default();
    rng.fill(f.as_mut_bytes());
    f
}

fn meta() -> RunMetadata {
    RunMetadata {
        scenario: "walk".into(),
        assist: true,
        seed: 42,
        profile_toml: "[safety]\ntorque_limit = 30.0\n".into(),
        extra: vec![
            ("build".into(), "test".into()),
            ("duration_s".into(), "1.0".into()),
        ],
    }
}

fn events() -> Vec<Event> {
    vec![
        Event::Message {
            tick: 0,
            text: "start".into(),
        },
        Event::PhaseTransition {
            tick: 3,
            leg: Leg::Left,
            from: Phase::P1,
            to: Phase::P2,
        },
        Event::Fault {
            tick: 4,
            faults: FaultFlags(Fault::SeqGap.bit() | Fault::LockstepMiss.bit()),
        },
        Event::LockstepMiss {
            tick: 5,
            expected_seq: 5,
            got_seq: None,
            reason: "timeout 50 ms".into(),
        },
        Event::LockstepMiss {
            tick: 6,
            expected_seq: 6,
            got_seq: Some(4),
            reason: "old".into(),
        },
    ]
}

struct Written {
    sensors: Vec<SensorFrame>,
    torques: Vec<TorqueFrame>,
    diagnostics: Vec<DiagnosticsFrame>,
    truths: Vec<TruthFrame>,
}

fn write_random(path: &Path, n: u64) -> Written {
    let mut rng = Lcg(7);
    let w = LogWriter::create(path, &meta()).unwrap();
    let mut out = Written {
        sensors: vec![],
        torques: vec![],
        diagnostics: vec![],
        truths: vec![],
    };
    for k in 0..n {
        let mut s: SensorFrame = random(&mut rng);
        let mut t: TorqueFrame = random(&mut rng);
        let mut d: DiagnosticsFrame = random(&mut rng);
        let mut x: TruthFrame = random(&mut rng);
        // Ticks drive the log time; keep them sane but leave every other bit random.
        s.tick = k;
        t.tick = k;
        d.tick = k;
        x.tick = k;
        w.sensor(&s);
        w.torque(&t);
        w.diagnostics(&d);
        w.truth(&x);
        out.sensors.push(s);
        out.torques.push(t);
        out.diagnostics.push(d);
        out.truths.push(x);
    }
    for e in events() {
        w.event(&e);
    }
    let stats = w.finish().unwrap();
    assert_eq!(stats.messages.sensor, n);
    assert_eq!(stats.messages.events, 5);
    assert!(stats.bytes > 0);
    out
}

fn bits<T: IntoBytes + zerocopy::Immutable>(v: &[T]) -> Vec<u8> {
    v.iter().flat_map(|f| f.as_bytes().to_vec()).collect()
}

#[test]
fn every_channel_round_trips_bit_exact() {
    let path = tmp("round_trip.mcap");
    let w = write_random(&path, 3000);
    let log = read(&path).unwrap();
    assert_eq!(log.truncated, None);
    // Compare bytes, not values: NaN != NaN, and -0.0 == 0.0, would hide differences.
    assert_eq!(bits(&log.sensors), bits(&w.sensors));
    assert_eq!(bits(&log.torques), bits(&w.torques));
    assert_eq!(bits(&log.diagnostics), bits(&w.diagnostics));
    assert_eq!(bits(&log.truths), bits(&w.truths));
    assert_eq!(log.events, events());
    let mut m = meta();
    m.extra.sort();
    assert_eq!(log.metadata, Some(m));
    assert_eq!(log.other_messages, 0);
}

#[test]
fn a_stream_of_some_channels_hands_over_exactly_those() {
    let path = tmp("some_channels.mcap");
    let w = write_random(&path, 500);
    let mut truths = Vec::new();
    let mut torques = Vec::new();
    let mut others = 0;
    let summary = exo_log::stream(
        &path,
        Channels::TRUTH | Channels::TORQUE,
        &mut |m| match m {
            Message::Truth(f) => truths.push(f),
            Message::Torque(f) => torques.push(f),
            _ => others += 1,
        },
    )
    .unwrap();
    assert_eq!(bits(&truths), bits(&w.truths));
    assert_eq!(bits(&torques), bits(&w.torques));
    assert_eq!(others, 0);
    // The metadata and the file's state come whatever is decoded.
    assert!(summary.metadata.is_some());
    assert_eq!(summary.truncated, None);
    let none = exo_log::stream(&path, Channels::NONE, &mut |_| others += 1).unwrap();
    assert_eq!(others, 0);
    assert_eq!(none.metadata, summary.metadata);
}

#[test]
fn reserved_metadata_keys_are_refused() {
    let mut m = meta();
    m.extra.push(("seed".into(), "1".into()));
    let err = LogWriter::create(&tmp("reserved.mcap"), &m).unwrap_err();
    assert!(matches!(err, LogError::Metadata(_)), "{err}");
}

#[test]
fn a_missing_directory_is_an_immediate_error() {
    let err = LogWriter::create(&tmp("no/such/dir/x.mcap"), &meta()).unwrap_err();
    assert!(err.to_string().contains("no/such/dir"), "{err}");
}

#[test]
fn dropping_the_writer_finalises_the_file() {
    let path = tmp("dropped.mcap");
    {
        let w = LogWriter::create(&path, &meta()).unwrap();
        for k in 0..100 {
            w.sensor(&SensorFrame {
                seq: k,
                tick: k,
                ..SensorFrame::default()
            });
        }
    }
    let log = read(&path).unwrap();
    assert_eq!(log.truncated, None);
    assert_eq!(log.sensors.len(), 100);
}

#[test]
fn the_writer_is_send() {
    fn send<T: Send>() {}
    send::<LogWriter>();
}

fn cut_and_read(full: &[u8], at: usize) -> Result<LogContents, LogError> {
    read_bytes(&full[..at])
}

#[test]
fn a_truncated_file_yields_its_readable_prefix() {
    let path = tmp("truncate.mcap");
    let w = write_random(&path, 6000);
    let full = std::fs::read(&path).unwrap();
    let mut some_prefix = false;
    // Cut at many offsets: inside the header, the first chunk, between chunks, in the summary.
    let mut offsets: Vec<usize> = (1..40).map(|i| full.len() * i / 40).collect();
    offsets.extend([
        1,
        7,
        8,
        9,
        20,
        100,
        full.len() - 1,
        full.len() - 8,
        full.len() - 30,
    ]);
    for at in offsets {
        match cut_and_read(&full, at) {
            Ok(log) => {
                let why = log
                    .truncated
                    .as_deref()
                    .unwrap_or_else(|| panic!("cut at {at}: no truncated message"));
                assert!(!why.is_empty());
                // What was read is a prefix of what was written, bit-exact.
                let n = log.sensors.len();
                assert_eq!(bits(&log.sensors), bits(&w.sensors[..n]), "cut at {at}");
                let n = log.truths.len();
                assert_eq!(bits(&log.truths), bits(&w.truths[..n]), "cut at {at}");
                if n > 0 {
                    some_prefix = true;
                }
            }
            Err(e) => {
                // Only allowed when nothing could be read at all.
                assert!(matches!(e, LogError::Unreadable { .. }), "cut at {at}: {e}");
                assert!(!e.to_string().is_empty());
            }
        }
    }
    assert!(some_prefix, "no cut yielded any frames");
    // Cut after the last chunk but before the summary: everything is there, still flagged.
    let log = cut_and_read(&full, full.len() - 30).unwrap();
    assert_eq!(log.sensors.len(), 6000);
    assert!(log.truncated.is_some());
}

#[test]
fn a_damaged_chunk_is_skipped_and_reported() {
    let path = tmp("damaged.mcap");
    let w = write_random(&path, 6000);
    let mut bytes = std::fs::read(&path).unwrap();
    // Flip bytes in the middle of the second chunk's compressed data (found via the summary).
    let summary = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let chunk = &summary.chunk_indexes[1];
    let mid = (chunk.chunk_start_offset + chunk.chunk_length / 2) as usize;
    for b in &mut bytes[mid..mid + 16] {
        *b ^= 0x5a;
    }
    let log = read_bytes(&bytes).unwrap();
    let why = log.truncated.clone().unwrap();
    assert!(why.contains("chunk") || why.contains("record"), "{why}");
    assert!(log.sensors.len() < w.sensors.len());
    assert!(!log.sensors.is_empty());
    // Reading went on past the damaged chunk to the end of the file.
    assert_eq!(log.sensors.last().map(|f| f.tick), Some(5999));
}

#[test]
fn garbage_and_empty_files_are_clear_errors() {
    let e = read_bytes(b"").unwrap_err();
    assert!(e.to_string().contains("empty"), "{e}");
    let e = read_bytes(b"this is not an mcap file at all, just text\n").unwrap_err();
    assert!(e.to_string().contains("not an MCAP file"), "{e}");
    let mut junk = mcap::MAGIC.to_vec();
    junk.extend((0..5000u32).map(|i| (i.wrapping_mul(2654435761) >> 24) as u8));
    let e = read_bytes(&junk).unwrap_err();
    assert!(e.to_string().contains("nothing readable"), "{e}");
    let path = tmp("missing.mcap");
    let _ = std::fs::remove_file(&path);
    let e = read(&path).unwrap_err();
    assert!(e.to_string().contains("missing.mcap"), "{e}");
}

#[test]
fn a_producer_faster_than_the_disk_loses_nothing() {
    // 80 000 messages through a 16 384-message queue: the producer has to wait, never drop.
    let path = tmp("pressure.mcap");
    let w = LogWriter::create(&path, &meta()).unwrap();
    for k in 0..20_000u64 {
        let (s, t, d, x) = exo_log::synthetic::frames(k, false);
        w.sensor(&s);
        w.torque(&t);
        w.diagnostics(&d);
        w.truth(&x);
    }
    let stats = w.finish().unwrap();
    eprintln!("blocked sends: {}", stats.blocked_sends);
    assert_eq!(stats.messages.total(), 80_000);
    let log = read(&path).unwrap();
    assert_eq!(log.truncated, None);
    assert_eq!(
        (
            log.sensors.len(),
            log.torques.len(),
            log.diagnostics.len(),
            log.truths.len()
        ),
        (20_000, 20_000, 20_000, 20_000)
    );
    assert!(log.truths.windows(2).all(|w| w[1].tick == w[0].tick + 1));
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_is_reported_by_finish_without_hanging_the_caller() {
    // /dev/full accepts the open and fails every write with ENOSPC.
    let w = match LogWriter::create(std::path::Path::new("/dev/full"), &meta()) {
        Ok(w) => w,
        // Failing already at creation is just as good: a clear, immediate error.
        Err(e) => {
            assert!(
                e.to_string().contains("/dev/full") || e.to_string().contains("space"),
                "{e}"
            );
            return;
        }
    };
    for k in 0..30_000u64 {
        w.sensor(&SensorFrame {
            seq: k,
            tick: k,
            ..SensorFrame::default()
        });
    }
    let err = w.finish().unwrap_err();
    assert!(matches!(err, LogError::WriteFailed { .. }), "{err}");
}

#[test]
fn random_damage_never_panics_the_reader() {
    let path = tmp("fuzz.mcap");
    exo_log::synthetic::write(&path, 1500, false).unwrap();
    let clean = std::fs::read(&path).unwrap();
    let mut rng = Lcg(99);
    for round in 0..500 {
        let mut bytes = clean.clone();
        // Flip 1..8 bytes anywhere, sometimes in the header and record framing.
        for _ in 0..1 + rng.next() % 8 {
            let at = (rng.next() % bytes.len() as u64) as usize;
            bytes[at] = (rng.next() >> 56) as u8;
        }
        if round % 3 == 0 {
            let keep = (rng.next() % bytes.len() as u64) as usize;
            bytes.truncate(keep);
        }
        // Ok or a clear error; a panic fails the test.
        match read_bytes(&bytes) {
            Ok(log) => {
                let _ = exo_log::review::review(&log);
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}
