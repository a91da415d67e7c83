//! The controller's input sequence: what the controller was actually given, step by step, so a
//! replay can give it the same again (`exo replay`, docs/replay.md).
//!
//! `/sensor` holds the frame the simulator's sensor model produced at each tick. The controller
//! usually steps on exactly that frame, once. The transport faults of `exo sim --fault
//! frames.sensor:…` make it differ: a dropped or delayed frame leaves a tick with no frame (the
//! controller's `stale_tick`), a duplicated or reordered one gives a tick two frames, a frozen
//! stream gives new sequence numbers with old readings. So the log keeps, on `/input`, the
//! inputs of every tick at which they were not exactly "that tick's `/sensor` frame, once"; a
//! tick with `/input` records has those records as its inputs, in order, and no other. A clean
//! run therefore has no `/input` message at all and costs nothing.
//!
//! [`input_sequence`] rebuilds the whole sequence as one ordered stream of [`ControllerInput`];
//! another kind of input (a run-time parameter change) is one more variant and one more
//! `exo.InputKind` code.

use crate::proto::DecodeError;
use crate::schema::{InputRecord, input_kind};
use exo_frames::SensorFrame;

/// One input the controller took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControllerInput {
    /// A sensor frame, as the controller received it: `Controller::step`.
    Frame(SensorFrame),
    /// A tick without a frame: `Controller::stale_tick`.
    StaleTick,
}

/// An input and the tick of the run (= log time) at which the controller took it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoggedInput {
    /// The run's tick.
    pub tick: u64,
    /// The input.
    pub input: ControllerInput,
}

impl LoggedInput {
    /// The wire form (`exo.ControllerInput`).
    pub fn to_record(&self) -> InputRecord {
        match &self.input {
            ControllerInput::Frame(f) => InputRecord {
                tick: self.tick,
                kind: input_kind::FRAME,
                seq: f.seq,
                frame_tick: f.tick,
                angle: f.angle,
                velocity: f.velocity,
                interaction_torque: f.interaction_torque,
                frf_heel: f.frf_heel,
                frf_toe: f.frf_toe,
                velocity_measured: f.velocity_measured,
                task: f.task,
                reserved: f.reserved,
            },
            ControllerInput::StaleTick => InputRecord {
                tick: self.tick,
                kind: input_kind::STALE_TICK,
                ..InputRecord::default()
            },
        }
    }

    pub(crate) fn from_record(r: InputRecord) -> Result<LoggedInput, DecodeError> {
        let input = match r.kind {
            input_kind::FRAME => ControllerInput::Frame(SensorFrame {
                seq: r.seq,
                tick: r.frame_tick,
                angle: r.angle,
                velocity: r.velocity,
                interaction_torque: r.interaction_torque,
                frf_heel: r.frf_heel,
                frf_toe: r.frf_toe,
                velocity_measured: r.velocity_measured,
                task: r.task,
                reserved: r.reserved,
            }),
            input_kind::STALE_TICK => ControllerInput::StaleTick,
            v => {
                return Err(DecodeError::OutOfRange {
                    field: "kind",
                    value: u64::from(v),
                });
            }
        };
        Ok(LoggedInput {
            tick: r.tick,
            input,
        })
    }
}

/// Whether the inputs of one tick need `/input` records: anything but exactly the tick's
/// `/sensor` frame, once (bit for bit).
pub fn needs_record(sensor: &SensorFrame, sent: &[SensorFrame]) -> bool {
    use exo_frames::IntoBytes;
    !matches!(sent, [one] if one.as_bytes() == sensor.as_bytes())
}

/// Why a log's input sequence cannot be rebuilt.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum InputGap {
    /// `/sensor` does not hold one frame per tick from tick 0.
    #[error(
        "/sensor has no frame for tick {tick} (the frames are not one per tick from 0: a \
         decimated, thinned or cut log); the controller's inputs cannot be rebuilt"
    )]
    Sensor {
        /// The first tick without its frame.
        tick: u64,
    },
    /// `/input` records are out of order or beyond the last `/sensor` tick.
    #[error("/input record {index} (tick {tick}) is out of order or after the last /sensor tick")]
    Input {
        /// The record.
        index: usize,
        /// Its tick.
        tick: u64,
    },
}

/// The controller's inputs, in order, rebuilt from `/sensor` (one frame per tick from 0) and
/// the `/input` records (see the module documentation).
pub fn input_sequence(
    sensors: &[SensorFrame],
    inputs: &[LoggedInput],
) -> Result<Vec<LoggedInput>, InputGap> {
    if let Some(k) = sensors
        .iter()
        .enumerate()
        .position(|(k, f)| f.tick != k as u64)
    {
        return Err(InputGap::Sensor { tick: k as u64 });
    }
    let mut out = Vec::with_capacity(sensors.len() + inputs.len());
    let mut next = 0usize;
    for (k, f) in sensors.iter().enumerate() {
        let k = k as u64;
        if let Some(r) = inputs.get(next)
            && r.tick < k
        {
            return Err(InputGap::Input {
                index: next,
                tick: r.tick,
            });
        }
        let start = next;
        while inputs.get(next).is_some_and(|r| r.tick == k) {
            out.push(inputs[next]);
            next += 1;
        }
        if next == start {
            out.push(LoggedInput {
                tick: k,
                input: ControllerInput::Frame(*f),
            });
        }
    }
    if let Some(r) = inputs.get(next) {
        return Err(InputGap::Input {
            index: next,
            tick: r.tick,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(k: u64) -> SensorFrame {
        SensorFrame {
            seq: k,
            tick: k,
            angle: [k as f32; 4],
            ..SensorFrame::default()
        }
    }

    #[test]
    fn records_round_trip_bit_exact() {
        let mut f = frame(3);
        f.angle[2] = f32::from_bits(0x7fc0_1234);
        f.reserved[1] = 9;
        for input in [ControllerInput::Frame(f), ControllerInput::StaleTick] {
            let l = LoggedInput { tick: 7, input };
            let back = LoggedInput::from_record(l.to_record()).expect("decodes");
            assert_eq!(
                format!("{:?}", back.to_record()),
                format!("{:?}", l.to_record())
            );
        }
        let bad = InputRecord {
            kind: 9,
            ..InputRecord::default()
        };
        assert!(LoggedInput::from_record(bad).is_err());
    }

    #[test]
    fn the_sequence_takes_records_in_place_of_the_ticks_frame() {
        let sensors: Vec<SensorFrame> = (0..4).map(frame).collect();
        assert!(!needs_record(&sensors[0], &[sensors[0]]));
        assert!(needs_record(&sensors[0], &[]));
        assert!(needs_record(&sensors[0], &[sensors[0], sensors[0]]));
        let rec = |tick, input| LoggedInput { tick, input };
        // Tick 1 dropped (stale), tick 2 carries tick 1's frame late and its own.
        let inputs = [
            rec(1, ControllerInput::StaleTick),
            rec(2, ControllerInput::Frame(sensors[1])),
            rec(2, ControllerInput::Frame(sensors[2])),
        ];
        let seq = input_sequence(&sensors, &inputs).expect("rebuilds");
        let ticks: Vec<u64> = seq.iter().map(|i| i.tick).collect();
        assert_eq!(ticks, [0, 1, 2, 2, 3]);
        assert_eq!(seq[1].input, ControllerInput::StaleTick);
        assert_eq!(seq[2].input, ControllerInput::Frame(sensors[1]));

        let thinned = [sensors[0], sensors[2]];
        assert_eq!(
            input_sequence(&thinned, &[]),
            Err(InputGap::Sensor { tick: 1 })
        );
        let late = [rec(9, ControllerInput::StaleTick)];
        assert_eq!(
            input_sequence(&sensors, &late),
            Err(InputGap::Input { index: 0, tick: 9 })
        );
        let backwards = [inputs[1], inputs[0]];
        assert!(input_sequence(&sensors, &backwards).is_err());
    }
}
