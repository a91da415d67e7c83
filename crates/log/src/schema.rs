//! The channel schemas: one field table per message, from which the encoder, the decoder and
//! the protobuf `FileDescriptorSet` embedded in the MCAP schema records are all generated.
//!
//! Field numbers are stable (a log written today stays readable): add fields with new numbers,
//! never renumber. Field names are the Rust field names of `exo-frames`, so a Foxglove plot path
//! such as `/sensor.angle[1]` reads like the code. `docs/log-format.md` describes every field.

use crate::proto::{FieldSpec, WT_LEN, WT_VARINT, proto_message, put_tag, put_varint};
use exo_frames::{
    DiagnosticsFrame, JointMode, MonitorCode, Phase, SensorFrame, Task, TorqueFrame, TruthFrame,
};
use std::sync::OnceLock;

/// MCAP schema and message encoding of every channel.
pub const ENCODING: &str = "protobuf";
/// Protobuf package of the messages.
pub const PACKAGE: &str = "exo";
/// Name of the one `.proto` file in the descriptor set.
pub const PROTO_FILE: &str = "exo/log.proto";

proto_message! {
    /// `exo.SensorFrame`: [`SensorFrame`], field for field.
    pub struct SensorCodec for SensorFrame = "exo.SensorFrame" {
        1 => seq: uint64,
        2 => tick: uint64,
        3 => angle: floats,
        4 => velocity: floats,
        5 => interaction_torque: floats,
        6 => frf_heel: floats,
        7 => frf_toe: floats,
        8 => velocity_measured: code,
        9 => task: code enum "exo.Task",
        15 => reserved: reserved,
    }
}

proto_message! {
    /// `exo.TorqueFrame`: [`TorqueFrame`], field for field.
    pub struct TorqueCodec for TorqueFrame = "exo.TorqueFrame" {
        1 => seq: uint64,
        2 => tick: uint64,
        3 => torque: floats,
        4 => faults: uint32,
        5 => task: code enum "exo.Task",
        6 => phase: codes enum "exo.Phase",
        7 => mode: codes enum "exo.JointMode",
        15 => reserved: reserved,
    }
}

proto_message! {
    /// `exo.DiagnosticsFrame`: [`DiagnosticsFrame`], field for field.
    pub struct DiagnosticsCodec for DiagnosticsFrame = "exo.DiagnosticsFrame" {
        1 => seq: uint64,
        2 => tick: uint64,
        3 => assist: floats,
        4 => tracking: floats,
        5 => impedance: floats,
        6 => admittance: floats,
        7 => inertia: floats,
        8 => requested: floats,
        9 => commanded: floats,
        10 => velocity: floats,
        11 => acceleration: floats,
        12 => acceleration_filtered: floats,
        13 => observer_angle: floats,
        14 => observer_velocity: floats,
        15 => reference_angle: floats,
        16 => reference_velocity: floats,
        17 => lq_integral: floats,
        18 => phase_ticks: uint32s,
        19 => stale_ticks: uint32,
        20 => seq_gaps: uint32,
        21 => faults: uint32,
        22 => invalid_fields: uint32,
        23 => safety: codes,
        24 => task: code enum "exo.Task",
        25 => requested_task: code enum "exo.Task",
        26 => phase: codes enum "exo.Phase",
        27 => mode: codes enum "exo.JointMode",
        28 => monitor: code enum "exo.MonitorCode",
        31 => reserved: reserved,
    }
}

proto_message! {
    /// `exo.TruthFrame`: [`TruthFrame`], field for field.
    pub struct TruthCodec for TruthFrame = "exo.TruthFrame" {
        1 => seq: uint64,
        2 => tick: uint64,
        3 => angle: floats,
        4 => velocity: floats,
        5 => muscle_torque: floats,
        6 => applied_torque: floats,
        7 => exo_passive_torque: floats,
        8 => contact_heel: floats,
        9 => contact_toe: floats,
        10 => stabiliser_force: floats,
        11 => pelvis_position: floats,
        12 => trunk_pitch: float,
        13 => stabiliser_torque: float,
        // log format 2: the wearer's ankles and muscle activations
        14 => ankle_angle: floats,
        15 => ankle_velocity: floats,
        16 => ankle_torque: floats,
        17 => activation_flexor: floats,
        18 => activation_extensor: floats,
        19 => ankle_activation_dorsiflexor: floats,
        20 => ankle_activation_plantarflexor: floats,
        21 => passive_torque: floats,
        22 => ankle_passive_torque: floats,
    }
}

/// The wire form of an [`crate::Event`]: one flat message whose `kind` says which fields are
/// meaningful (a flat message plots and filters more easily in Foxglove than a `oneof`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EventRecord {
    /// Tick at which the event happened.
    pub tick: u64,
    /// An `exo.EventKind` code.
    pub kind: u8,
    /// Phase transition: the leg, an `exo.Leg` code.
    pub leg: u8,
    /// Phase transition: the phase left.
    pub from_phase: u8,
    /// Phase transition: the phase entered.
    pub to_phase: u8,
    /// Fault: the fault bits that became set at this tick.
    pub faults: u32,
    /// Lockstep miss: the sequence number expected.
    pub expected_seq: u64,
    /// Lockstep miss: the sequence number received, if any (see `has_got_seq`).
    pub got_seq: u64,
    /// Lockstep miss: true if a frame was received at all.
    pub has_got_seq: bool,
    /// Lockstep miss: the reason; message: the text.
    pub text: String,
    /// A one-line human-readable description, for Foxglove; ignored when read back.
    pub description: String,
    /// Parameter change: the tick at which it was requested.
    pub requested_tick: u64,
    /// Parameter change: the first tick computed with the new values (see `applied`).
    pub applied_tick: u64,
    /// Parameter change: true if applied, false if refused (the reason is in `text`).
    pub applied: bool,
    /// Parameter change: who asked (`script` for `exo sim --set`, `link` for the serial link).
    pub source: String,
    /// Parameter change: the interlock it was asked under (`safe-phase` or `any`).
    pub interlock: String,
    /// Parameter change: the profile paths of the fields.
    pub paths: Vec<String>,
    /// Parameter change: each field's value before (switches 0/1, counts exact).
    pub old_values: Vec<f64>,
    /// Parameter change: each field's value asked for.
    pub new_values: Vec<f64>,
}

proto_message! {
    /// `exo.Event`: an [`EventRecord`].
    pub struct EventCodec for EventRecord = "exo.Event" {
        1 => tick: uint64,
        2 => kind: code enum "exo.EventKind",
        3 => leg: code enum "exo.Leg",
        4 => from_phase: code enum "exo.Phase",
        5 => to_phase: code enum "exo.Phase",
        6 => faults: uint32,
        7 => expected_seq: uint64,
        8 => got_seq: uint64,
        9 => has_got_seq: boolean,
        10 => text: string,
        11 => description: string,
        12 => requested_tick: uint64,
        13 => applied_tick: uint64,
        14 => applied: boolean,
        15 => source: string,
        16 => interlock: string,
        17 => paths: strings,
        18 => old_values: doubles,
        19 => new_values: doubles,
    }
}

/// The wire form of a [`crate::LoggedInput`]: one flat message, the frame's fields meaningful
/// when `kind` is `INPUT_FRAME` (log format 4).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InputRecord {
    /// Tick (of the run, = log time) at which the controller took this input.
    pub tick: u64,
    /// An `exo.InputKind` code.
    pub kind: u8,
    /// Frame: its sequence number.
    pub seq: u64,
    /// Frame: the sender's tick it carries (`SensorFrame::tick`).
    pub frame_tick: u64,
    /// Frame: the joint angles.
    pub angle: [f32; exo_frames::JOINTS],
    /// Frame: the joint velocities.
    pub velocity: [f32; exo_frames::JOINTS],
    /// Frame: the interaction torques.
    pub interaction_torque: [f32; exo_frames::JOINTS],
    /// Frame: the heel FRFs.
    pub frf_heel: [f32; exo_frames::LEGS],
    /// Frame: the toe FRFs.
    pub frf_toe: [f32; exo_frames::LEGS],
    /// Frame: the measured-velocity bits.
    pub velocity_measured: u8,
    /// Frame: the task code.
    pub task: u8,
    /// Frame: its reserved bytes.
    pub reserved: [u8; 6],
}

proto_message! {
    /// `exo.ControllerInput`: an [`InputRecord`].
    pub struct InputCodec for InputRecord = "exo.ControllerInput" {
        1 => tick: uint64,
        2 => kind: code enum "exo.InputKind",
        3 => seq: uint64,
        4 => frame_tick: uint64,
        5 => angle: floats,
        6 => velocity: floats,
        7 => interaction_torque: floats,
        8 => frf_heel: floats,
        9 => frf_toe: floats,
        10 => velocity_measured: code,
        11 => task: code enum "exo.Task",
        15 => reserved: reserved,
    }
}

/// `exo.InputKind` codes: what the controller was given at one step. New kinds of input (a
/// parameter change) get new codes in the same stream, so the inputs stay one ordered sequence.
pub mod input_kind {
    /// Not an input (proto3's zero value; never written).
    pub const NONE: u8 = 0;
    /// A sensor frame: `Controller::step`.
    pub const FRAME: u8 = 1;
    /// A tick without a frame: `Controller::stale_tick`.
    pub const STALE_TICK: u8 = 2;
}

/// `exo.EventKind` codes.
pub mod event_kind {
    /// A free-text message.
    pub const MESSAGE: u8 = 0;
    /// A leg changed phase.
    pub const PHASE_TRANSITION: u8 = 1;
    /// Faults became set.
    pub const FAULT: u8 = 2;
    /// The lockstep transport missed a frame.
    pub const LOCKSTEP_MISS: u8 = 3;
    /// A run-time parameter change, applied or refused (the audit trail).
    pub const PARAMETER_CHANGE: u8 = 4;
}

/// One enum of the descriptor: name and `(value name, number)` pairs.
fn enums() -> Vec<(&'static str, Vec<(String, u8)>)> {
    fn values(prefix: &str, items: impl Iterator<Item = (&'static str, u8)>) -> Vec<(String, u8)> {
        // `phase1` in enum `Phase` becomes `PHASE1`, `swing` becomes `PHASE_SWING`: protobuf
        // enum values share the package scope, so each carries its enum's prefix once.
        items
            .map(|(n, c)| {
                let upper = n.to_uppercase();
                let name = if upper.starts_with(prefix) {
                    upper
                } else {
                    format!("{prefix}_{upper}")
                };
                (name, c)
            })
            .collect()
    }
    vec![
        (
            "Task",
            values("TASK", Task::ALL.iter().map(|t| (t.name(), t.code()))),
        ),
        (
            "Phase",
            values("PHASE", Phase::ALL.iter().map(|p| (p.name(), p.code()))),
        ),
        (
            "JointMode",
            values("MODE", JointMode::ALL.iter().map(|m| (m.name(), m.code()))),
        ),
        (
            "MonitorCode",
            values(
                "MONITOR",
                MonitorCode::ALL.iter().map(|m| (m.name(), m.code())),
            ),
        ),
        (
            "Leg",
            values(
                "LEG",
                exo_frames::Leg::ALL.iter().map(|l| (l.name(), *l as u8)),
            ),
        ),
        (
            "EventKind",
            values(
                "EVENT",
                [
                    ("message", event_kind::MESSAGE),
                    ("phase_transition", event_kind::PHASE_TRANSITION),
                    ("fault", event_kind::FAULT),
                    ("lockstep_miss", event_kind::LOCKSTEP_MISS),
                    ("parameter_change", event_kind::PARAMETER_CHANGE),
                ]
                .into_iter(),
            ),
        ),
        (
            "InputKind",
            values(
                "INPUT",
                [
                    ("none", input_kind::NONE),
                    ("frame", input_kind::FRAME),
                    ("stale_tick", input_kind::STALE_TICK),
                ]
                .into_iter(),
            ),
        ),
    ]
}

/// The messages of the descriptor: unqualified name and field table.
pub fn messages() -> Vec<(&'static str, Vec<FieldSpec>)> {
    fn short(full: &'static str) -> &'static str {
        full.rsplit('.').next().unwrap_or(full)
    }
    vec![
        (short(SensorCodec::NAME), SensorCodec::fields()),
        (short(TorqueCodec::NAME), TorqueCodec::fields()),
        (short(DiagnosticsCodec::NAME), DiagnosticsCodec::fields()),
        (short(TruthCodec::NAME), TruthCodec::fields()),
        (short(EventCodec::NAME), EventCodec::fields()),
        (short(InputCodec::NAME), InputCodec::fields()),
    ]
}

fn put_bytes(out: &mut Vec<u8>, field: u32, b: &[u8]) {
    put_tag(out, field, WT_LEN);
    put_varint(out, b.len() as u64);
    out.extend_from_slice(b);
}

fn put_uint(out: &mut Vec<u8>, field: u32, v: u64) {
    put_tag(out, field, WT_VARINT);
    put_varint(out, v);
}

/// The serialized `google.protobuf.FileDescriptorSet` holding every exo log message and enum:
/// the data of each MCAP schema record (schema encoding `protobuf`, as Foxglove expects).
pub fn file_descriptor_set() -> &'static [u8] {
    static SET: OnceLock<Vec<u8>> = OnceLock::new();
    SET.get_or_init(|| {
        // FileDescriptorProto: name = 1, package = 2, message_type = 4, enum_type = 5,
        // syntax = 12. DescriptorProto: name = 1, field = 2. FieldDescriptorProto: name = 1,
        // number = 3, label = 4, type = 5, type_name = 6, json_name = 10.
        // EnumDescriptorProto: name = 1, value = 2; EnumValueDescriptorProto: name = 1, number = 2.
        let mut file = Vec::new();
        put_bytes(&mut file, 1, PROTO_FILE.as_bytes());
        put_bytes(&mut file, 2, PACKAGE.as_bytes());
        for (name, fields) in messages() {
            let mut msg = Vec::new();
            put_bytes(&mut msg, 1, name.as_bytes());
            for f in fields {
                let mut fd = Vec::new();
                put_bytes(&mut fd, 1, f.name.as_bytes());
                put_uint(&mut fd, 3, u64::from(f.number));
                put_uint(&mut fd, 4, if f.repeated { 3 } else { 1 });
                put_uint(&mut fd, 5, f.proto_type as u64);
                if let Some(e) = f.enum_name {
                    put_bytes(&mut fd, 6, format!(".{e}").as_bytes());
                }
                put_bytes(&mut fd, 10, json_name(f.name).as_bytes());
                put_bytes(&mut msg, 2, &fd);
            }
            put_bytes(&mut file, 4, &msg);
        }
        for (name, values) in enums() {
            let mut e = Vec::new();
            put_bytes(&mut e, 1, name.as_bytes());
            for (vname, number) in values {
                let mut v = Vec::new();
                put_bytes(&mut v, 1, vname.as_bytes());
                put_uint(&mut v, 2, u64::from(number));
                put_bytes(&mut e, 2, &v);
            }
            put_bytes(&mut file, 5, &e);
        }
        put_bytes(&mut file, 12, b"proto3");
        let mut set = Vec::new();
        put_bytes(&mut set, 1, &file);
        set
    })
}

/// protoc's `json_name`: lowerCamelCase of the field name.
fn json_name(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    let mut upper = false;
    for c in name.chars() {
        if c == '_' {
            upper = true;
        } else if upper {
            out.extend(c.to_uppercase());
            upper = false;
        } else {
            out.push(c);
        }
    }
    out
}
