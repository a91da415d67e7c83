//! Replay scripts: the sensor frame of every tick of a scripted run, with faults planted in
//! the frames (NaN and out-of-range readings, bad task codes, repeated and skipped `seq`) and
//! faults injected into the run itself ([`Injection`]: an overrun, a lost frame).
//!
//! The QEMU image embeds a script (raw `SensorFrame` bytes plus the injection list) and acts
//! the injections out; xtask's host reference runs the same script through the same
//! [`crate::TickDriver`]. The injection codes and their byte format exist only here:
//! [`encode_injections`] writes them (host), [`check_injections`] validates them (the
//! firmware's build script), [`InjectionCursor`] reads them (the image, no heap).
//!
//! Byte format of the injection list: little-endian `u32` pairs `(tick, code)`, ticks strictly
//! ascending (at most one injection per tick).

use exo_frames::SensorFrame;

/// A fault injected into a run at one tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u32)]
pub enum Injection {
    /// The image burns 1.5 ms after commanding the torque: the tick overruns.
    Overrun = 1,
    /// The tick's sensor frame does not arrive (it is lost): `stale_tick` instead of `step`.
    Missing = 2,
}

impl Injection {
    /// Every injection.
    pub const ALL: [Injection; 2] = [Injection::Overrun, Injection::Missing];

    /// The code in the byte format.
    pub const fn code(self) -> u32 {
        self as u32
    }

    /// The injection of a code.
    pub const fn from_code(code: u32) -> Option<Self> {
        match code {
            1 => Some(Injection::Overrun),
            2 => Some(Injection::Missing),
            _ => None,
        }
    }

    /// Name in reports.
    pub const fn name(self) -> &'static str {
        match self {
            Injection::Overrun => "overrun",
            Injection::Missing => "missing",
        }
    }
}

/// Bytes of one injection.
pub const INJECTION_BYTES: usize = 8;

/// Why an injection list is malformed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum ScriptError {
    /// The length is not a whole number of 8-byte entries.
    Length {
        /// Bytes given.
        bytes: usize,
    } = 1,
    /// Entry `index` has a code that names no injection.
    UnknownCode {
        /// The entry.
        index: usize,
        /// Its code.
        code: u32,
    } = 2,
    /// Entry `index` does not come after the one before it.
    NotAscending {
        /// The entry.
        index: usize,
    } = 3,
}

impl core::fmt::Display for ScriptError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ScriptError::Length { bytes } => write!(
                f,
                "{bytes} bytes is not a whole number of {INJECTION_BYTES}-byte (tick, code) entries"
            ),
            ScriptError::UnknownCode { index, code } => write!(
                f,
                "entry {index}: code {code} is no injection (1 = overrun, 2 = missing)"
            ),
            ScriptError::NotAscending { index } => {
                write!(f, "entry {index}: ticks must be strictly ascending")
            }
        }
    }
}

fn word(b: &[u8], at: usize) -> u32 {
    let mut w = [0u8; 4];
    if let Some(s) = b.get(at..at + 4) {
        w.copy_from_slice(s);
    }
    u32::from_le_bytes(w)
}

/// Checks an injection list; returns the number of entries.
pub fn check_injections(bytes: &[u8]) -> Result<usize, ScriptError> {
    if !bytes.len().is_multiple_of(INJECTION_BYTES) {
        return Err(ScriptError::Length { bytes: bytes.len() });
    }
    let n = bytes.len() / INJECTION_BYTES;
    let mut last: Option<u32> = None;
    for index in 0..n {
        let tick = word(bytes, index * INJECTION_BYTES);
        let code = word(bytes, index * INJECTION_BYTES + 4);
        if Injection::from_code(code).is_none() {
            return Err(ScriptError::UnknownCode { index, code });
        }
        if last.is_some_and(|l| tick <= l) {
            return Err(ScriptError::NotAscending { index });
        }
        last = Some(tick);
    }
    Ok(n)
}

/// Reads a (checked) injection list tick by tick, in order, without allocating.
#[derive(Clone, Debug)]
pub struct InjectionCursor<'a> {
    bytes: &'a [u8],
    next: usize,
}

impl<'a> InjectionCursor<'a> {
    /// A cursor at the start of `bytes`.
    pub const fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, next: 0 }
    }

    /// True, and consumed, if the next entry is `kind` at `tick`. Each tick must be visited in
    /// ascending order, asking for each kind that could be due then.
    pub fn take(&mut self, tick: u64, kind: Injection) -> bool {
        let at = self.next * INJECTION_BYTES;
        if at + INJECTION_BYTES > self.bytes.len() {
            return false;
        }
        if u64::from(word(self.bytes, at)) == tick && word(self.bytes, at + 4) == kind.code() {
            self.next += 1;
            true
        } else {
            false
        }
    }
}

/// A fault planted in one frame of a script (or, for `Lost`, injected at its tick).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Plant {
    /// The left heel FRF reads NaN.
    NanFrf,
    /// The left hip angle reads NaN.
    NanAngle,
    /// The right toe FRF reads −100 N (below the sensor's −5 N floor).
    NegativeFrf,
    /// This and the next `n − 1` frames repeat the previous frame's `seq`.
    RepeatSeq(u64),
    /// `n` sequence numbers are skipped before this frame.
    SeqGap(u64),
    /// The task byte names no task (200).
    BadTask,
    /// This and the next `n − 1` frames do not arrive ([`Injection::Missing`]), so the next
    /// frame that does shows a sequence gap.
    Lost(u32),
}

#[cfg(feature = "std")]
pub use host::{ReplayScript, ScriptBuilder, encode_injections};

#[cfg(feature = "std")]
mod host {
    use super::{Injection, Plant};
    use crate::synthetic::{Noise, Pose};
    use core::ops::Range;
    use exo_frames::{LEGS, SensorFrame};
    use std::vec::Vec;

    /// Writes an injection list in the byte format of the module.
    pub fn encode_injections(injections: &[(u32, Injection)]) -> Vec<u8> {
        injections
            .iter()
            .flat_map(|(t, k)| {
                let mut e = [0u8; super::INJECTION_BYTES];
                e[..4].copy_from_slice(&t.to_le_bytes());
                e[4..].copy_from_slice(&k.code().to_le_bytes());
                e
            })
            .collect()
    }

    /// A scripted run: one frame per tick and the injections by tick, ascending.
    #[derive(Clone, Debug, Default, PartialEq)]
    pub struct ReplayScript {
        /// One frame per tick.
        pub frames: Vec<SensorFrame>,
        /// Injections by tick, strictly ascending.
        pub injections: Vec<(u32, Injection)>,
    }

    impl ReplayScript {
        /// The injection at tick `i`, if any.
        pub fn injection_at(&self, i: usize) -> Option<Injection> {
            let i = u32::try_from(i).ok()?;
            self.injections
                .binary_search_by_key(&i, |e| e.0)
                .ok()
                .map(|k| self.injections[k].1)
        }

        /// How many injections of `kind`.
        pub fn count(&self, kind: Injection) -> usize {
            self.injections.iter().filter(|e| e.1 == kind).count()
        }

        /// The injection list's bytes.
        pub fn injection_bytes(&self) -> Vec<u8> {
            encode_injections(&self.injections)
        }
    }

    /// Builds a script segment by segment, numbering frames (`seq` from 1, `tick` from 0) and
    /// adding ±2 N of deterministic noise to every FRF reading (clamped at 0).
    #[derive(Debug)]
    pub struct ScriptBuilder {
        script: ReplayScript,
        next_seq: u64,
        repeat_left: u64,
        noise: Noise,
    }

    impl Default for ScriptBuilder {
        fn default() -> Self {
            Self::new()
        }
    }

    impl ScriptBuilder {
        /// An empty script.
        pub fn new() -> Self {
            Self {
                script: ReplayScript::default(),
                next_seq: 1,
                repeat_left: 0,
                noise: Noise::standard(),
            }
        }

        /// Frames so far.
        pub fn len(&self) -> usize {
            self.script.frames.len()
        }

        /// True before the first segment.
        pub fn is_empty(&self) -> bool {
            self.script.frames.is_empty()
        }

        /// Appends `len` ticks: `pose(t)` gives the readings at local tick `t`, `task(t)` the
        /// task byte, `plants` the faults at local ticks. Returns the frames' index range.
        pub fn segment(
            &mut self,
            len: usize,
            task: impl Fn(usize) -> u8,
            pose: impl Fn(usize) -> Pose,
            plants: &[(usize, Plant)],
        ) -> Range<usize> {
            let start = self.len();
            for t in 0..len {
                let tick = self.len() as u64;
                let mut f = pose(t).frame(task(t), 0, tick);
                for k in 0..LEGS {
                    f.frf_heel[k] = (f.frf_heel[k] + self.noise.next(2.0)).max(0.0);
                    f.frf_toe[k] = (f.frf_toe[k] + self.noise.next(2.0)).max(0.0);
                }
                for (_, p) in plants.iter().filter(|(at, _)| *at == t) {
                    match *p {
                        Plant::NanFrf => f.frf_heel[0] = f32::NAN,
                        Plant::NanAngle => f.angle[0] = f32::NAN,
                        Plant::NegativeFrf => f.frf_toe[1] = -100.0,
                        Plant::RepeatSeq(n) => self.repeat_left = n,
                        Plant::SeqGap(n) => self.next_seq += n,
                        Plant::BadTask => f.task = 200,
                        Plant::Lost(n) => {
                            let at = tick as u32;
                            self.script
                                .injections
                                .extend((at..at + n).map(|k| (k, Injection::Missing)));
                        }
                    }
                }
                if self.repeat_left > 0 {
                    self.repeat_left -= 1;
                    f.seq = self.next_seq - 1;
                } else {
                    f.seq = self.next_seq;
                    self.next_seq += 1;
                }
                self.script.frames.push(f);
            }
            start..self.len()
        }

        /// Injects `kind` at each of `ticks` (absolute).
        pub fn inject(&mut self, kind: Injection, ticks: impl IntoIterator<Item = u32>) {
            self.script
                .injections
                .extend(ticks.into_iter().map(|t| (t, kind)));
        }

        /// The script, injections sorted by tick.
        pub fn finish(mut self) -> ReplayScript {
            self.script.injections.sort_by_key(|e| e.0);
            self.script
        }
    }
}

/// A script's frames read from their raw bytes (the QEMU image's embedded replay), one per
/// tick, without allocating.
#[derive(Clone, Debug)]
pub struct FrameCursor<'a> {
    bytes: &'a [u8],
    next: usize,
}

impl<'a> FrameCursor<'a> {
    /// A cursor at the first frame of `bytes` (whole frames; a trailing partial one is never
    /// yielded).
    pub const fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, next: 0 }
    }

    /// Frames in the script.
    pub const fn len(&self) -> usize {
        self.bytes.len() / core::mem::size_of::<SensorFrame>()
    }

    /// True for an empty script.
    pub const fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The next frame, `None` at the end.
    pub fn next_frame(&mut self) -> Option<SensorFrame> {
        use exo_frames::FromBytes;
        let size = core::mem::size_of::<SensorFrame>();
        let start = self.next.checked_mul(size)?;
        let bytes = self.bytes.get(start..start.checked_add(size)?)?;
        self.next += 1;
        SensorFrame::read_from_bytes(bytes).ok()
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    #[test]
    fn the_injection_codec_round_trips_and_rejects_bad_lists() {
        let list = [(3, Injection::Missing), (7, Injection::Overrun)];
        let bytes = encode_injections(&list);
        assert_eq!(check_injections(&bytes), Ok(2));
        let mut c = InjectionCursor::new(&bytes);
        assert!(!c.take(3, Injection::Overrun));
        assert!(c.take(3, Injection::Missing));
        assert!(!c.take(7, Injection::Missing));
        assert!(c.take(7, Injection::Overrun));
        assert!(!c.take(8, Injection::Overrun));

        assert_eq!(
            check_injections(&bytes[..5]),
            Err(ScriptError::Length { bytes: 5 })
        );
        let mut bad = bytes.clone();
        bad[12] = 9;
        assert_eq!(
            check_injections(&bad),
            Err(ScriptError::UnknownCode { index: 1, code: 9 })
        );
        let backwards = encode_injections(&[(7, Injection::Missing), (7, Injection::Overrun)]);
        assert_eq!(
            check_injections(&backwards),
            Err(ScriptError::NotAscending { index: 1 })
        );
    }

    #[test]
    fn the_builder_plants_sequence_faults_and_lost_frames() {
        use crate::synthetic::Pose;
        let mut b = ScriptBuilder::new();
        b.segment(
            10,
            |_| 0,
            |_| Pose::standing(),
            &[
                (2, Plant::RepeatSeq(2)),
                (5, Plant::SeqGap(3)),
                (7, Plant::Lost(2)),
            ],
        );
        let s = b.finish();
        let seqs: std::vec::Vec<u64> = s.frames.iter().map(|f| f.seq).collect();
        assert_eq!(seqs, [1, 2, 2, 2, 3, 7, 8, 9, 10, 11]);
        assert_eq!(s.injection_at(7), Some(Injection::Missing));
        assert_eq!(s.injection_at(8), Some(Injection::Missing));
        assert_eq!(s.count(Injection::Missing), 2);
        let bytes = exo_frames::IntoBytes::as_bytes(s.frames.as_slice()).to_vec();
        let mut c = FrameCursor::new(&bytes);
        assert_eq!(c.len(), 10);
        assert_eq!(c.next_frame().map(|f| f.seq), Some(1));
    }
}
