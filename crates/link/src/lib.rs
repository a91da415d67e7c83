//! exo-link: the serial link between the controller image and a host (the simulator under
//! processor-in-the-loop, `exo record` beside a board).
//!
//! One frame on the byte stream (see `docs/link.md`):
//!
//! ```text
//! COBS( version:u8 | type:u8 | link_seq:u16 LE | payload | crc32c:u32 LE ) 0x00
//! ```
//!
//! - [`frame`]: framing with the `cobs` crate (no zero byte inside a frame, `0x00` ends it,
//!   so a receiver resynchronises at the next `0x00` whatever came before) and a CRC-32C
//!   (Castagnoli, the `crc` crate) over header and payload.
//! - [`decoder`]: the streaming receiver: bytes in, checked frames out, and [`LinkStats`]
//!   (bad CRC, malformed frames, overflows, resynchronisations, frames lost by `link_seq`).
//!   A bad frame is counted and skipped; nothing here panics or blocks.
//! - [`message`]: the message types and their payloads: sensor frames in; torque,
//!   diagnostics, events and link statistics out; parameter sets, profile upload, telemetry
//!   rate and stop in.
//! - [`params`]: the byte format of a parameter set (`path = value` pairs).
//!
//! `no_std`, no heap: every buffer is the caller's.
#![no_std]
#![forbid(unsafe_code)]

pub mod decoder;
pub mod frame;
pub mod message;
pub mod params;

pub use decoder::{Decoder, LinkStats};
pub use frame::{EncodeError, FrameRef, HEADER_BYTES, MAX_ENCODED, MAX_PAYLOAD, TRAILER_BYTES};
pub use message::{Message, MessageError, MessageType};

/// The link's format version, the first byte of every frame. A receiver rejects (and counts)
/// frames of another version.
pub const VERSION: u8 = 1;
