//! Old logs stay readable (issue 9): `tests/data/log_format_1_walk.mcap` is 100 ticks of
//! `exo sim walk` written by a format-1 build (its `/truth` has fields 1–13 only). Read with
//! today's reader, every frame is there, the fields format 3 added read as zero, and the run
//! metadata is read.

use std::path::PathBuf;

#[test]
fn a_format_1_log_reads_with_todays_reader() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/log_format_1_walk.mcap");
    let log = exo_log::read(&path).expect("a format-1 log reads");
    assert!(log.truncated.is_none(), "{:?}", log.truncated);
    let meta = log.metadata.as_ref().expect("metadata");
    assert_eq!(meta.scenario, "walk");
    assert_eq!(log.sensors.len(), 100);
    assert_eq!(log.truths.len(), 100);
    // Format-1 fields are there: the body comes down onto its feet, the pelvis stays up.
    let feet = log
        .truths
        .iter()
        .map(|t| t.contact_heel.iter().chain(&t.contact_toe).sum::<f32>())
        .fold(0.0, f32::max);
    assert!(feet > 100.0, "{feet} N");
    for t in &log.truths {
        assert!(t.pelvis_position[1] > 0.5);
        // Format-3 fields read as zero.
        assert_eq!(t.ankle_angle, [0.0; 2]);
        assert_eq!(t.activation_flexor, [0.0; 4]);
        assert_eq!(t.activation_extensor, [0.0; 4]);
        assert_eq!(t.ankle_torque, [0.0; 2]);
    }
}
