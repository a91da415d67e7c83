//! The fuzz targets. Each must return normally for every input; a panic is a finding.

use exo_control::{Config, Controller};
use exo_frames::{DiagnosticsFrame, FromBytes, SensorFrame, SensorLimits, TorqueFrame, TruthFrame};
use exo_log::schema::{DiagnosticsCodec, EventCodec, SensorCodec, TorqueCodec, TruthCodec};

/// The MCAP reader on arbitrary bytes, then the review of whatever it read.
pub fn mcap_reader(data: &[u8]) {
    if let Ok(log) = exo_log::read_bytes(data) {
        let review = exo_log::review::review(&log);
        // The text form must render too (it is what `exo review` prints).
        let _ = review.to_string();
        let _ = exo_log::review::compare(&review, &review);
    }
}

/// A profile's TOML: an accepted profile must build a controller and round-trip.
pub fn profile_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(config) = exo_profile::from_toml_str(text, "<fuzz>") else {
        return;
    };
    if let Err(e) = Controller::new(&config) {
        panic!("a loaded profile is refused by the controller: {e}");
    }
    let again = exo_profile::to_toml_string(&config);
    match exo_profile::from_toml_str(&again, "<round trip>") {
        Ok(back) => assert!(same(&back, &config), "the profile changed on a round trip"),
        Err(e) => panic!("a written profile does not load: {e}"),
    }
}

/// Equal, with NaN equal to NaN (a profile cannot hold NaN, but compare exactly anyway).
fn same(a: &Config, b: &Config) -> bool {
    a == b || format!("{a:?}") == format!("{b:?}")
}

/// An identification (and calibration) CSV: the table reader, identification by eq (8), and
/// the calibration series; every result that is `Ok` must be finite.
pub fn identify_csv(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(table) = exo_design::csv::Table::parse(text, "<fuzz>") else {
        return;
    };
    if let Ok(traj) = exo_design::identify::Trajectory::from_table(&table)
        && let Ok(x) = exo_design::identify::identify(&traj)
    {
        for v in [x.inertia, x.viscous, x.gravity, x.coulomb, x.residual_rms] {
            assert!(v.is_finite(), "identification gave {x:?}");
        }
    }
    let _ = exo_design::calibrate::SensorSeries::from_table(&table);
}

/// Frame decoding: the wire's raw `#[repr(C)]` frames (any bytes are a frame, and the input
/// check must classify them without panicking) and the log's protobuf codecs (a decoded
/// message must re-encode to the same frame).
pub fn frame_decode(data: &[u8]) {
    if let Ok((frame, _)) = SensorFrame::read_from_prefix(data) {
        let _ = exo_frames::validate(&frame, &SensorLimits::default());
    }
    let _ = TorqueFrame::read_from_prefix(data);
    let _ = DiagnosticsFrame::read_from_prefix(data);
    let _ = TruthFrame::read_from_prefix(data);
    macro_rules! round_trip {
        ($codec:ty) => {
            if let Ok(f) = <$codec>::decode(data) {
                let mut out = Vec::new();
                <$codec>::encode(&f, &mut out);
                let back = <$codec>::decode(&out).expect("a re-encoded frame decodes");
                assert!(
                    format!("{back:?}") == format!("{f:?}"),
                    "{} changed on a round trip",
                    stringify!($codec)
                );
            }
        };
    }
    round_trip!(SensorCodec);
    round_trip!(TorqueCodec);
    round_trip!(DiagnosticsCodec);
    round_trip!(TruthCodec);
    round_trip!(EventCodec);
}
