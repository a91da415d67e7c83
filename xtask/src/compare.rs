//! Bit-for-bit comparison of frames, reported by tick and field name.

use exo_frames::{DiagnosticsFrame, TorqueFrame};
use std::mem::offset_of;

/// How a field's bytes read.
#[derive(Clone, Copy, Debug)]
enum Kind {
    U8,
    U32,
    U64,
    F32,
}

impl Kind {
    const fn size(self) -> usize {
        match self {
            Kind::U8 => 1,
            Kind::U32 | Kind::F32 => 4,
            Kind::U64 => 8,
        }
    }

    fn show(self, b: &[u8]) -> String {
        let mut w = [0u8; 8];
        w[..b.len()].copy_from_slice(b);
        match self {
            Kind::U8 => format!("{}", b[0]),
            Kind::U32 => format!("{:#x}", u32::from_le_bytes([w[0], w[1], w[2], w[3]])),
            Kind::U64 => format!("{}", u64::from_le_bytes(w)),
            Kind::F32 => {
                let bits = u32::from_le_bytes([w[0], w[1], w[2], w[3]]);
                format!("{:e} ({bits:#010x})", f32::from_bits(bits))
            }
        }
    }
}

/// A field: name, byte offset, element count, element kind.
type Field = (&'static str, usize, usize, Kind);

const TORQUE_FIELDS: &[Field] = &[
    ("seq", offset_of!(TorqueFrame, seq), 1, Kind::U64),
    ("tick", offset_of!(TorqueFrame, tick), 1, Kind::U64),
    ("torque", offset_of!(TorqueFrame, torque), 4, Kind::F32),
    ("faults", offset_of!(TorqueFrame, faults), 1, Kind::U32),
    ("task", offset_of!(TorqueFrame, task), 1, Kind::U8),
    ("phase", offset_of!(TorqueFrame, phase), 2, Kind::U8),
    ("mode", offset_of!(TorqueFrame, mode), 4, Kind::U8),
    ("reserved", offset_of!(TorqueFrame, reserved), 5, Kind::U8),
];

const DIAGNOSTICS_FIELDS: &[Field] = &[
    ("seq", offset_of!(DiagnosticsFrame, seq), 1, Kind::U64),
    ("tick", offset_of!(DiagnosticsFrame, tick), 1, Kind::U64),
    ("assist", offset_of!(DiagnosticsFrame, assist), 4, Kind::F32),
    (
        "tracking",
        offset_of!(DiagnosticsFrame, tracking),
        4,
        Kind::F32,
    ),
    (
        "impedance",
        offset_of!(DiagnosticsFrame, impedance),
        4,
        Kind::F32,
    ),
    (
        "admittance",
        offset_of!(DiagnosticsFrame, admittance),
        4,
        Kind::F32,
    ),
    (
        "inertia",
        offset_of!(DiagnosticsFrame, inertia),
        4,
        Kind::F32,
    ),
    (
        "requested",
        offset_of!(DiagnosticsFrame, requested),
        4,
        Kind::F32,
    ),
    (
        "commanded",
        offset_of!(DiagnosticsFrame, commanded),
        4,
        Kind::F32,
    ),
    (
        "velocity",
        offset_of!(DiagnosticsFrame, velocity),
        4,
        Kind::F32,
    ),
    (
        "acceleration",
        offset_of!(DiagnosticsFrame, acceleration),
        4,
        Kind::F32,
    ),
    (
        "acceleration_filtered",
        offset_of!(DiagnosticsFrame, acceleration_filtered),
        4,
        Kind::F32,
    ),
    (
        "observer_angle",
        offset_of!(DiagnosticsFrame, observer_angle),
        4,
        Kind::F32,
    ),
    (
        "observer_velocity",
        offset_of!(DiagnosticsFrame, observer_velocity),
        4,
        Kind::F32,
    ),
    (
        "reference_angle",
        offset_of!(DiagnosticsFrame, reference_angle),
        4,
        Kind::F32,
    ),
    (
        "reference_velocity",
        offset_of!(DiagnosticsFrame, reference_velocity),
        4,
        Kind::F32,
    ),
    (
        "lq_integral",
        offset_of!(DiagnosticsFrame, lq_integral),
        4,
        Kind::F32,
    ),
    (
        "phase_ticks",
        offset_of!(DiagnosticsFrame, phase_ticks),
        2,
        Kind::U32,
    ),
    (
        "stale_ticks",
        offset_of!(DiagnosticsFrame, stale_ticks),
        1,
        Kind::U32,
    ),
    (
        "seq_gaps",
        offset_of!(DiagnosticsFrame, seq_gaps),
        1,
        Kind::U32,
    ),
    ("faults", offset_of!(DiagnosticsFrame, faults), 1, Kind::U32),
    (
        "invalid_fields",
        offset_of!(DiagnosticsFrame, invalid_fields),
        1,
        Kind::U32,
    ),
    ("safety", offset_of!(DiagnosticsFrame, safety), 4, Kind::U8),
    ("task", offset_of!(DiagnosticsFrame, task), 1, Kind::U8),
    (
        "requested_task",
        offset_of!(DiagnosticsFrame, requested_task),
        1,
        Kind::U8,
    ),
    ("phase", offset_of!(DiagnosticsFrame, phase), 2, Kind::U8),
    ("mode", offset_of!(DiagnosticsFrame, mode), 4, Kind::U8),
    (
        "monitor",
        offset_of!(DiagnosticsFrame, monitor),
        1,
        Kind::U8,
    ),
    (
        "reserved",
        offset_of!(DiagnosticsFrame, reserved),
        3,
        Kind::U8,
    ),
];

/// Ok if the comparison found no difference; otherwise prints every differing field of the
/// first differing frame (`DIFFERENCE what tick N field F: <first> X host Y`) and fails.
/// `first` names the side compared with the host (the firmware, the image under QEMU).
pub fn require_identical(
    what: &str,
    r: Result<Vec<Difference>, String>,
    first: &str,
) -> anyhow::Result<()> {
    match r {
        Err(e) => anyhow::bail!("{what} frames: {e}"),
        Ok(d) if d.is_empty() => Ok(()),
        Ok(d) => {
            for x in &d {
                eprintln!(
                    "DIFFERENCE {what} tick {} field {}: {first} {} host {}",
                    x.tick, x.field, x.firmware, x.host
                );
            }
            anyhow::bail!(
                "{what} frame of tick {} differs from the host build ({} field(s))",
                d[0].tick,
                d.len()
            )
        }
    }
}

/// A field that differs.
#[derive(Debug)]
pub struct Difference {
    /// Frame index (tick of the scenario).
    pub tick: usize,
    /// `field` or `field[i]`.
    pub field: String,
    /// The firmware's value.
    pub firmware: String,
    /// The host's value.
    pub host: String,
}

/// The differing fields of two encodings of one frame.
fn diff_frame(fields: &[Field], tick: usize, fw: &[u8], host: &[u8]) -> Vec<Difference> {
    let mut out = Vec::new();
    for &(name, offset, count, kind) in fields {
        for i in 0..count {
            let at = offset + i * kind.size();
            let (a, b) = (&fw[at..at + kind.size()], &host[at..at + kind.size()]);
            if a != b {
                out.push(Difference {
                    tick,
                    field: if count > 1 {
                        format!("{name}[{i}]")
                    } else {
                        name.to_owned()
                    },
                    firmware: kind.show(a),
                    host: kind.show(b),
                });
            }
        }
    }
    out
}

/// Compares two streams of frames of `size` bytes. Returns the differences of the first
/// differing frame (empty if all match), or an error text if the lengths differ.
fn compare_stream(
    fields: &[Field],
    size: usize,
    fw: &[u8],
    host: &[u8],
) -> Result<Vec<Difference>, String> {
    for (tick, (a, b)) in fw.chunks(size).zip(host.chunks(size)).enumerate() {
        if a.len() != size {
            return Err(format!("the firmware's frame {tick} is truncated"));
        }
        if a != b {
            return Ok(diff_frame(fields, tick, a, b));
        }
    }
    if fw.len() != host.len() {
        return Err(format!(
            "the firmware wrote {} frames, the host computed {}",
            fw.len() / size,
            host.len() / size
        ));
    }
    Ok(Vec::new())
}

/// Compares torque frame streams.
pub fn torques(fw: &[u8], host: &[u8]) -> Result<Vec<Difference>, String> {
    compare_stream(TORQUE_FIELDS, size_of::<TorqueFrame>(), fw, host)
}

/// Compares diagnostics frame streams.
pub fn diagnostics(fw: &[u8], host: &[u8]) -> Result<Vec<Difference>, String> {
    compare_stream(DIAGNOSTICS_FIELDS, size_of::<DiagnosticsFrame>(), fw, host)
}

#[cfg(test)]
mod tests {
    use super::*;
    use exo_frames::IntoBytes;

    fn covers(fields: &[Field], size: usize) {
        let mut bytes = vec![false; size];
        for &(_, offset, count, kind) in fields {
            for b in &mut bytes[offset..offset + count * kind.size()] {
                assert!(!*b, "overlapping field tables");
                *b = true;
            }
        }
        assert!(
            bytes.iter().all(|b| *b),
            "a byte of the frame is in no field"
        );
    }

    #[test]
    fn field_tables_cover_every_byte_once() {
        covers(TORQUE_FIELDS, size_of::<TorqueFrame>());
        covers(DIAGNOSTICS_FIELDS, size_of::<DiagnosticsFrame>());
    }

    #[test]
    fn a_one_bit_difference_is_named_by_tick_and_field() {
        let host = vec![TorqueFrame::default(); 3];
        let mut fw = host.clone();
        fw[2].torque[1] = f32::from_bits(1);
        let d = torques(fw.as_slice().as_bytes(), host.as_slice().as_bytes()).unwrap();
        assert_eq!(d.len(), 1);
        assert_eq!((d[0].tick, d[0].field.as_str()), (2, "torque[1]"));
        assert!(
            torques(host.as_slice().as_bytes(), host.as_slice().as_bytes())
                .unwrap()
                .is_empty()
        );
        assert!(
            torques(
                &host.as_slice().as_bytes()[..96],
                host.as_slice().as_bytes()
            )
            .is_err()
        );
    }
}
