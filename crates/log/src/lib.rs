//! exo MCAP logs: what one run of the controller (simulated or real) leaves behind, and the
//! review that turns it into the papers' metrics.
//!
//! * [`LogWriter`] writes the four frame channels and the event channel to an MCAP file from a
//!   logger thread, so the 1 ms loop never waits on the disk (an inline zstd chunk flush can take
//!   1–7 ms, docs/architecture.md "Measured on the development machine").
//! * [`read`] reads a log back into frames, bit-exact, and tolerates a truncated or corrupt file:
//!   it returns what was readable and says what was not.
//! * [`review`] computes the papers' metrics (wearer effort Lee & Sankai 2005 eq (12), activation level per
//!   phase Kawamoto & Sankai 2005 eq (1), RMS angular velocity Aguirre-Ollinger et al. 2010 eq (23), steady-state swing frequency
//!   Aguirre-Ollinger et al. 2010 §8–9) and compares two runs.
//!
//! Messages are protobuf, with the schemas generated from one table per frame ([`schema`]), so
//! Foxglove and the Python `mcap` library read the files natively. Every channel and field is
//! described in `docs/log-format.md`.

pub mod determinism;
mod error;
mod event;
pub mod foxglove;
pub mod input;
pub mod live;
mod meta;
pub mod normative;
pub mod profile;
mod proto;
mod reader;
mod record_check;
pub mod review;
pub mod schema;
pub mod synthetic;
mod writer;

pub use determinism::{WALL_CLOCK_KEYS, same_run};
pub use error::LogError;
pub use event::{ChangedField, Event, ParameterChange, derive_events};
pub use input::{ControllerInput, InputGap, LoggedInput, input_sequence};
pub use meta::{
    CONTROLLER_INPUTS, INPUTS_REALTIME, INPUTS_RECORDED, INPUTS_REPORTED, LOG_FORMAT_VERSION,
    RunMetadata,
};
pub use profile::LogProfile;
pub use proto::{Cell, DecodeError, ToCells};
pub use reader::{
    Channels, LogContents, Message, StreamSummary, read, read_bytes, stream, stream_from,
};
pub use writer::{
    CHUNK_SIZE, ChannelCounts, LogOptions, LogStats, LogWriter, MessageTap, QUEUE_CAPACITY,
};

/// Duration of one controller tick in nanoseconds: the log time of a message is `tick × TICK_NS`
/// (simulated time, so two runs of the same scenario give the same file).
pub const TICK_NS: u64 = 1_000_000;

/// The MCAP topics, one per channel.
pub mod topic {
    /// [`exo_frames::SensorFrame`]s.
    pub const SENSOR: &str = "/sensor";
    /// [`exo_frames::TorqueFrame`]s.
    pub const TORQUE: &str = "/torque";
    /// [`exo_frames::DiagnosticsFrame`]s.
    pub const DIAGNOSTICS: &str = "/diagnostics";
    /// [`exo_frames::TruthFrame`]s (simulator only).
    pub const TRUTH: &str = "/truth";
    /// [`crate::Event`]s.
    pub const EVENTS: &str = "/events";
    /// [`crate::LoggedInput`]s: the controller's inputs where they were not the tick's
    /// `/sensor` frame (log format 4; [`crate::input`]).
    pub const INPUT: &str = "/input";
    /// `foxglove.FrameTransforms`: the pose of every link, for the 3D panel.
    pub const TF: &str = "/tf";
    /// `foxglove.Log`: one line per event, for the Log panel.
    pub const LOG: &str = "/log";
    /// The URDF text, once, so the log alone shows the model.
    pub const ROBOT_DESCRIPTION: &str = "/robot_description";
}
