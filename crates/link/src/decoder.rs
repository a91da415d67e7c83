//! The streaming receiver: bytes in, checked frames out, every failure counted.

use crate::VERSION;
use crate::frame::{CRC, FrameRef, HEADER_BYTES, MAX_ENCODED, TRAILER_BYTES};

/// What a receiver has seen. Counters saturate; none of them stops the link.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Frames received intact.
    pub frames: u32,
    /// Frames whose CRC did not match.
    pub bad_crc: u32,
    /// Frames that were not valid COBS, too short for header and CRC, or of another version.
    pub malformed: u32,
    /// Frames longer than the receive buffer (skipped to the next delimiter).
    pub overflows: u32,
    /// Resynchronisations: each time the receiver threw away bytes (a bad frame, an overflow)
    /// and started again at the next `0x00`.
    pub resyncs: u32,
    /// Frames lost: gaps in the sender's `link_seq` between intact frames.
    pub drops: u32,
}

impl LinkStats {
    /// All failures (bad CRC, malformed, overflows).
    pub fn errors(&self) -> u32 {
        self.bad_crc
            .saturating_add(self.malformed)
            .saturating_add(self.overflows)
    }
}

/// Bytes to frames. `N` is the receive buffer (at least the largest frame expected on the
/// wire; [`MAX_ENCODED`] holds every frame of this link).
#[derive(Clone, Debug)]
pub struct Decoder<const N: usize = MAX_ENCODED> {
    buf: [u8; N],
    len: usize,
    /// Skipping to the next delimiter after an overflow.
    skipping: bool,
    last_seq: Option<u16>,
    /// Type, link_seq and end of the payload of the last intact frame, while its bytes are
    /// still in the buffer.
    last: Option<(u8, u16, usize)>,
    stats: LinkStats,
}

impl<const N: usize> Default for Decoder<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Decoder<N> {
    /// A receiver that has seen nothing.
    pub const fn new() -> Self {
        Self {
            buf: [0; N],
            len: 0,
            skipping: false,
            last_seq: None,
            last: None,
            stats: LinkStats {
                frames: 0,
                bad_crc: 0,
                malformed: 0,
                overflows: 0,
                resyncs: 0,
                drops: 0,
            },
        }
    }

    /// The statistics so far.
    pub fn stats(&self) -> &LinkStats {
        &self.stats
    }

    /// The last intact frame again, until the next byte arrives (for a caller that must keep
    /// the payload beyond the borrow of [`Decoder::push`]).
    pub fn last_frame(&self) -> Option<FrameRef<'_>> {
        let (msg_type, link_seq, end) = self.last?;
        Some(FrameRef {
            msg_type,
            link_seq,
            payload: self.buf.get(HEADER_BYTES..end)?,
        })
    }

    /// Feeds one byte; returns a frame when this byte completed an intact one. The frame
    /// borrows the receiver until the next call.
    pub fn push(&mut self, byte: u8) -> Option<FrameRef<'_>> {
        if byte != 0 {
            self.last = None;
            if self.skipping {
                return None;
            }
            if self.len == N {
                self.stats.overflows = self.stats.overflows.saturating_add(1);
                self.stats.resyncs = self.stats.resyncs.saturating_add(1);
                self.skipping = true;
                self.len = 0;
                return None;
            }
            self.buf[self.len] = byte;
            self.len += 1;
            return None;
        }
        // A delimiter: the end of a frame (or of the junk being skipped).
        let len = core::mem::take(&mut self.len);
        if core::mem::take(&mut self.skipping) || len == 0 {
            return None;
        }
        self.check(len)
    }

    fn bad(&mut self, crc: bool) -> Option<FrameRef<'_>> {
        if crc {
            self.stats.bad_crc = self.stats.bad_crc.saturating_add(1);
        } else {
            self.stats.malformed = self.stats.malformed.saturating_add(1);
        }
        self.stats.resyncs = self.stats.resyncs.saturating_add(1);
        None
    }

    fn check(&mut self, len: usize) -> Option<FrameRef<'_>> {
        let Ok(n) = cobs::decode_in_place(&mut self.buf[..len]) else {
            return self.bad(false);
        };
        if n < HEADER_BYTES + TRAILER_BYTES || self.buf[0] != VERSION {
            return self.bad(false);
        }
        let body = n - TRAILER_BYTES;
        let mut crc = [0u8; 4];
        crc.copy_from_slice(&self.buf[body..n]);
        if CRC.checksum(&self.buf[..body]) != u32::from_le_bytes(crc) {
            return self.bad(true);
        }
        let link_seq = u16::from_le_bytes([self.buf[2], self.buf[3]]);
        if let Some(last) = self.last_seq {
            let gap = link_seq.wrapping_sub(last).wrapping_sub(1);
            // A gap of more than half the counter is a restarted sender, not 32 k losses.
            if gap < 0x8000 {
                self.stats.drops = self.stats.drops.saturating_add(u32::from(gap));
            }
        }
        self.last_seq = Some(link_seq);
        self.last = Some((self.buf[1], link_seq, body));
        self.stats.frames = self.stats.frames.saturating_add(1);
        Some(FrameRef {
            msg_type: self.buf[1],
            link_seq,
            payload: &self.buf[HEADER_BYTES..body],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::frame::encode;

    fn wire(t: u8, seq: u16, payload: &[u8]) -> ([u8; 64], usize) {
        let mut out = [0u8; 64];
        let n = encode(t, seq, payload, &mut out).expect("fits");
        (out, n)
    }

    fn feed<const N: usize>(d: &mut Decoder<N>, bytes: &[u8]) -> usize {
        let mut frames = 0;
        for b in bytes {
            if d.push(*b).is_some() {
                frames += 1;
            }
        }
        frames
    }

    #[test]
    fn a_frame_round_trips_with_zero_bytes_in_its_payload() {
        let (w, n) = wire(7, 300, &[0, 1, 0, 0, 255]);
        assert!(!w[..n - 1].contains(&0), "COBS leaves no zero inside");
        assert_eq!(w[n - 1], 0);
        let mut d: Decoder = Decoder::new();
        let mut got = None;
        for b in &w[..n] {
            if let Some(f) = d.push(*b) {
                got = Some((f.msg_type, f.link_seq, f.payload.to_owned_array()));
            }
        }
        assert_eq!(got, Some((7, 300, ([0, 1, 0, 0, 255], 5))));
    }

    trait ToOwnedArray {
        fn to_owned_array(&self) -> ([u8; 5], usize);
    }
    impl ToOwnedArray for [u8] {
        fn to_owned_array(&self) -> ([u8; 5], usize) {
            let mut a = [0u8; 5];
            a[..self.len()].copy_from_slice(self);
            (a, self.len())
        }
    }

    #[test]
    fn a_corrupted_frame_is_counted_and_the_next_one_is_received() {
        let (mut w, n) = wire(1, 0, b"hello");
        w[3] ^= 0x10;
        let (w2, n2) = wire(1, 1, b"world");
        let mut d: Decoder = Decoder::new();
        assert_eq!(feed(&mut d, &w[..n]), 0);
        assert_eq!(feed(&mut d, &w2[..n2]), 1);
        let s = d.stats();
        assert_eq!(s.bad_crc + s.malformed, 1);
        assert_eq!(s.resyncs, 1);
        assert_eq!(s.frames, 1);
    }

    #[test]
    fn junk_before_a_frame_and_an_overlong_frame_resynchronise() {
        let mut d: Decoder<32> = Decoder::new();
        assert_eq!(feed(&mut d, &[0x55; 100]), 0);
        assert_eq!(d.stats().overflows, 1);
        // The junk ends at the next delimiter, which the frame's own end provides here: the
        // frame right after junk without a delimiter between them is lost with the junk.
        let (w, n) = wire(2, 5, b"ok");
        assert_eq!(feed(&mut d, &w[..n]), 0);
        assert_eq!(feed(&mut d, &w[..n]), 1);
        assert_eq!(d.stats().resyncs, 1);
    }

    #[test]
    fn gaps_in_link_seq_count_as_drops_and_a_wrap_does_not() {
        let mut d: Decoder = Decoder::new();
        for seq in [65534u16, 65535, 0, 3, 4] {
            let (w, n) = wire(1, seq, b"x");
            assert_eq!(feed(&mut d, &w[..n]), 1);
        }
        assert_eq!(d.stats().drops, 2);
        assert_eq!(d.stats().frames, 5);
    }

    #[test]
    fn another_version_is_malformed() {
        let (w, n) = wire(1, 0, b"abc");
        // Rebuild the frame with version 2 and a valid CRC.
        let mut raw = [0u8; 16];
        let dec = cobs::decode(&w[..n - 1], &mut raw).expect("cobs");
        raw[0] = 2;
        let crc = CRC.checksum(&raw[..dec - 4]).to_le_bytes();
        raw[dec - 4..dec].copy_from_slice(&crc);
        let mut enc = [0u8; 32];
        let m = cobs::try_encode(&raw[..dec], &mut enc).expect("fits");
        enc[m] = 0;
        let mut d: Decoder = Decoder::new();
        assert_eq!(feed(&mut d, &enc[..m + 1]), 0);
        assert_eq!(d.stats().malformed, 1);
    }
}

#[cfg(test)]
mod fuzz {
    use super::*;

    proptest::proptest! {
        /// Whatever arrives, the receiver neither panics nor stalls, and a good frame sent
        /// after a delimiter is always received.
        #[test]
        fn garbage_then_a_good_frame(junk in proptest::collection::vec(proptest::num::u8::ANY, 0..3000)) {
            let mut d: Decoder = Decoder::new();
            for b in &junk {
                let _ = d.push(*b);
            }
            let mut out = [0u8; 64];
            let n = crate::frame::encode(3, 77, b"payload", &mut out).expect("fits");
            let _ = d.push(0);
            let mut got = false;
            for b in &out[..n] {
                if let Some(f) = d.push(*b) {
                    got = f.link_seq == 77 && f.payload == b"payload";
                }
            }
            proptest::prop_assert!(got);
        }
    }
}
