//! One frame: header, payload, CRC, COBS-encoded and ended by `0x00`.

use crate::VERSION;
use crc::{CRC_32_ISCSI, Crc};

/// Header bytes: version, type, `link_seq` (u16 LE).
pub const HEADER_BYTES: usize = 4;
/// Trailer bytes: the CRC-32C (u32 LE).
pub const TRAILER_BYTES: usize = 4;
/// Largest payload (a whole postcard-encoded profile fits: ≈ 1.5 KB today).
pub const MAX_PAYLOAD: usize = 2048;
/// Largest decoded frame.
pub const MAX_RAW: usize = HEADER_BYTES + MAX_PAYLOAD + TRAILER_BYTES;
/// Largest frame on the wire: COBS adds one byte per 254, plus the `0x00` delimiter.
pub const MAX_ENCODED: usize = cobs::max_encoding_length(MAX_RAW) + 1;

/// CRC-32C (Castagnoli): Hamming distance 6 up to 655 bytes and 4 up to 2 KiB frames, better
/// than CRC-32 (ISO-HDLC) at these lengths.
pub(crate) const CRC: Crc<u32> = Crc::<u32>::new(&CRC_32_ISCSI);

/// Why a frame could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum EncodeError {
    /// The payload is longer than [`MAX_PAYLOAD`].
    PayloadTooLong = 1,
    /// The output buffer cannot hold the encoded frame.
    BufferTooSmall = 2,
}

/// A checked, decoded frame (borrowing the receiver's buffer).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRef<'a> {
    /// The message type code.
    pub msg_type: u8,
    /// The sender's frame counter (wraps at 2¹⁶); gaps are lost frames.
    pub link_seq: u16,
    /// The payload.
    pub payload: &'a [u8],
}

/// Encodes one frame into `out` (delimiter included); returns its length on the wire.
/// Streams header, payload and CRC through the COBS encoder: no copy of the frame is made,
/// so the stack cost does not grow with the payload.
pub fn encode(
    msg_type: u8,
    link_seq: u16,
    payload: &[u8],
    out: &mut [u8],
) -> Result<usize, EncodeError> {
    if payload.len() > MAX_PAYLOAD {
        return Err(EncodeError::PayloadTooLong);
    }
    let [s0, s1] = link_seq.to_le_bytes();
    let header = [VERSION, msg_type, s0, s1];
    let mut digest = CRC.digest();
    digest.update(&header);
    digest.update(payload);
    let crc = digest.finalize().to_le_bytes();
    let len = {
        let mut enc = cobs::CobsEncoder::new(&mut *out);
        enc.push(&header)
            .and_then(|()| enc.push(payload))
            .and_then(|()| enc.push(&crc))
            .map_err(|_| EncodeError::BufferTooSmall)?;
        enc.finalize()
    };
    let Some(end) = out.get_mut(len) else {
        return Err(EncodeError::BufferTooSmall);
    };
    *end = 0;
    Ok(len + 1)
}

/// The wire length of a frame with a payload of `payload_len` bytes (delimiter included).
pub const fn encoded_len_max(payload_len: usize) -> usize {
    cobs::max_encoding_length(HEADER_BYTES + payload_len + TRAILER_BYTES) + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_crc_is_crc32c_by_its_published_check_value() {
        // The catalogue check value of CRC-32C (RFC 3720, iSCSI) over "123456789".
        assert_eq!(CRC.checksum(b"123456789"), 0xE306_9283);
    }

    #[test]
    fn the_largest_payload_fits_max_encoded_and_one_more_byte_does_not() {
        let payload = [0xAAu8; MAX_PAYLOAD];
        let mut out = [0u8; MAX_ENCODED];
        let n = encode(1, 0, &payload, &mut out).expect("fits");
        assert!(n <= MAX_ENCODED && n <= encoded_len_max(MAX_PAYLOAD));
        let big = [0u8; MAX_PAYLOAD + 1];
        assert_eq!(
            encode(1, 0, &big, &mut out),
            Err(EncodeError::PayloadTooLong)
        );
        assert_eq!(
            encode(1, 0, &payload, &mut out[..100]),
            Err(EncodeError::BufferTooSmall)
        );
    }
}
