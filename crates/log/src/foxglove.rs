//! The Foxglove-native channels: `/tf` (`foxglove.FrameTransforms`), `/log` (`foxglove.Log`)
//! and `/robot_description` (the URDF text), so a log opened in Foxglove shows the body moving
//! in the 3D panel and the run's events in the Log panel with nothing configured.
//!
//! The two Foxglove schemas are Foxglove's own: their `FileDescriptorSet`s in `schemas/` are
//! serialized from the published `foxglove-schemas-protobuf` package (regenerate with
//! `python/tools/foxglove_descriptors.py`; a Python test checks they still match it). The
//! encoders below write the same wire format by hand, and the Python tests decode what they
//! write with that package's classes, not with ours.

use crate::event::Event;
use crate::proto::{DecodeError, Reader, WT_I64, WT_LEN, WT_VARINT, put_tag, put_varint};
use crate::schema::event_kind;
use crate::{TICK_NS, topic};
use std::sync::Arc;

/// `foxglove.FrameTransforms`: schema name of `/tf`.
pub const FRAME_TRANSFORMS: &str = "foxglove.FrameTransforms";
/// `foxglove.Log`: schema name of `/log`.
pub const LOG: &str = "foxglove.Log";
/// Schema of `/robot_description`: one string field `data` holding the URDF, the shape
/// Foxglove's URDF layer reads from a topic of that name.
pub const ROBOT_DESCRIPTION: &str = "exo.RobotDescription";

/// The `FileDescriptorSet` of `foxglove.FrameTransforms` and its dependencies.
pub const FRAME_TRANSFORMS_FDS: &[u8] = include_bytes!("../schemas/foxglove.FrameTransforms.fds");
/// The `FileDescriptorSet` of `foxglove.Log` and its dependencies.
pub const LOG_FDS: &[u8] = include_bytes!("../schemas/foxglove.Log.fds");

/// The name of the world frame every tree hangs from.
pub const WORLD_FRAME: &str = "world";

/// One rigid transform of a frame tree: the pose of `child` in `parent`. The frame names are
/// shared (`Arc`), so a transform costs no allocation per message.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameTransform {
    /// Parent frame (a URDF link name, or [`WORLD_FRAME`]).
    pub parent: Arc<str>,
    /// Child frame (a URDF link name).
    pub child: Arc<str>,
    /// Translation of the child's origin in the parent frame, m.
    pub translation: [f64; 3],
    /// Rotation of the child in the parent frame, unit quaternion `[x, y, z, w]`.
    pub rotation: [f64; 4],
}

fn put_len(out: &mut Vec<u8>, field: u32, bytes: &[u8]) {
    put_tag(out, field, WT_LEN);
    put_varint(out, bytes.len() as u64);
    out.extend_from_slice(bytes);
}

/// A `double` field; proto3 leaves zeros out, as every protobuf encoder does.
fn put_double(out: &mut Vec<u8>, field: u32, v: f64) {
    if v.to_bits() != 0 {
        put_tag(out, field, WT_I64);
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// `google.protobuf.Timestamp` of a tick (seconds = 1, nanos = 2).
fn timestamp(tick: u64) -> Vec<u8> {
    let ns = tick.saturating_mul(TICK_NS);
    let mut t = Vec::with_capacity(12);
    let (s, n) = (ns / 1_000_000_000, ns % 1_000_000_000);
    if s != 0 {
        put_tag(&mut t, 1, WT_VARINT);
        put_varint(&mut t, s);
    }
    if n != 0 {
        put_tag(&mut t, 2, WT_VARINT);
        put_varint(&mut t, n);
    }
    t
}

/// Appends a `foxglove.FrameTransforms` holding `transforms`, all stamped with `tick`.
pub fn encode_frame_transforms(tick: u64, transforms: &[FrameTransform], out: &mut Vec<u8>) {
    let stamp = timestamp(tick);
    let mut one = Vec::with_capacity(128);
    let mut v = Vec::with_capacity(40);
    for t in transforms {
        one.clear();
        put_len(&mut one, 1, &stamp);
        put_len(&mut one, 2, t.parent.as_bytes());
        put_len(&mut one, 3, t.child.as_bytes());
        v.clear();
        for (i, x) in t.translation.iter().enumerate() {
            put_double(&mut v, i as u32 + 1, *x);
        }
        put_len(&mut one, 4, &v);
        v.clear();
        for (i, x) in t.rotation.iter().enumerate() {
            put_double(&mut v, i as u32 + 1, *x);
        }
        put_len(&mut one, 5, &v);
        put_len(out, 1, &one);
    }
}

/// `foxglove.Log.Level` values.
pub mod level {
    /// `INFO`.
    pub const INFO: u8 = 2;
    /// `WARNING`.
    pub const WARNING: u8 = 3;
    /// `ERROR`.
    pub const ERROR: u8 = 4;
}

/// The `/log` line of an event: level, source name and text. Faults and lockstep misses are
/// warnings (the envelope acted, a frame was lost), an aborted run an error, the rest info.
pub fn log_line(e: &Event) -> (u8, &'static str, String) {
    let r = e.to_record();
    let (lvl, name) = match r.kind {
        event_kind::PHASE_TRANSITION => (level::INFO, "phase"),
        event_kind::FAULT => (level::WARNING, "fault"),
        event_kind::LOCKSTEP_MISS => (level::WARNING, "lockstep"),
        _ if r.text.starts_with("run aborted") => (level::ERROR, "run"),
        _ => (level::INFO, "message"),
    };
    (lvl, name, r.description)
}

/// Appends the `foxglove.Log` of an event (timestamp 1, level 2, message 3, name 4).
pub fn encode_log(e: &Event, out: &mut Vec<u8>) {
    let (lvl, name, text) = log_line(e);
    put_len(out, 1, &timestamp(e.tick()));
    put_tag(out, 2, WT_VARINT);
    put_varint(out, u64::from(lvl));
    put_len(out, 3, text.as_bytes());
    put_len(out, 4, name.as_bytes());
    // `file` (5) and `line` (6, fixed32) say where in the source a line was logged; an event
    // has no source line, so both stay empty (proto3 defaults).
}

/// Appends an `exo.RobotDescription` (`data` = 1, the URDF XML text).
pub fn encode_robot_description(urdf: &str, out: &mut Vec<u8>) {
    put_len(out, 1, urdf.as_bytes());
}

/// Decodes an `exo.RobotDescription` back to the URDF text (unknown fields skipped).
pub fn decode_robot_description(data: &[u8]) -> Result<String, DecodeError> {
    let mut r = Reader::new(data);
    let mut text = String::new();
    while let Some((field, wt)) = r.tag()? {
        if field == 1 && wt == WT_LEN {
            text = String::from_utf8(r.len_delimited()?.to_vec())
                .map_err(|_| DecodeError::Utf8("data"))?;
        } else {
            r.skip(wt)?;
        }
    }
    Ok(text)
}

/// The `FileDescriptorSet` of `exo.RobotDescription`: file `exo/robot_description.proto`,
/// `message RobotDescription { string data = 1; }`.
pub fn robot_description_fds() -> Vec<u8> {
    // FieldDescriptorProto: name 1, number 3, label 4 (1 = optional), type 5 (9 = string),
    // json_name 10. DescriptorProto: name 1, field 2. FileDescriptorProto: name 1, package 2,
    // message_type 4, syntax 12.
    let mut field = Vec::new();
    put_len(&mut field, 1, b"data");
    for (n, v) in [(3u32, 1u64), (4, 1), (5, 9)] {
        put_tag(&mut field, n, WT_VARINT);
        put_varint(&mut field, v);
    }
    put_len(&mut field, 10, b"data");
    let mut msg = Vec::new();
    put_len(&mut msg, 1, b"RobotDescription");
    put_len(&mut msg, 2, &field);
    let mut file = Vec::new();
    put_len(&mut file, 1, b"exo/robot_description.proto");
    put_len(&mut file, 2, b"exo");
    put_len(&mut file, 4, &msg);
    put_len(&mut file, 12, b"proto3");
    let mut set = Vec::new();
    put_len(&mut set, 1, &file);
    set
}

/// The Foxglove-native topics, with their schema names.
pub const TOPICS: [(&str, &str); 3] = [
    (topic::TF, FRAME_TRANSFORMS),
    (topic::LOG, LOG),
    (topic::ROBOT_DESCRIPTION, ROBOT_DESCRIPTION),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_descriptors_name_the_foxglove_messages() {
        let has = |set: &[u8], s: &str| set.windows(s.len()).any(|w| w == s.as_bytes());
        assert!(has(FRAME_TRANSFORMS_FDS, "foxglove/FrameTransforms.proto"));
        assert!(has(FRAME_TRANSFORMS_FDS, "google/protobuf/timestamp.proto"));
        assert!(has(LOG_FDS, "foxglove/Log.proto"));
    }

    #[test]
    fn timestamps_split_seconds_and_nanoseconds() {
        // 1234 ticks = 1.234 s: seconds 1 (08 01), nanos 234 000 000.
        let t = timestamp(1234);
        assert_eq!(&t[..2], &[0x08, 0x01]);
        assert_eq!(t[2], 0x10);
        assert!(timestamp(0).is_empty());
    }
}
