//! The determinism definition of docs/determinism.md, tested as written: same messages and
//! metadata except the documented wall-clock keys; any other difference is named.

use exo_log::{LogWriter, RunMetadata, WALL_CLOCK_KEYS, same_run};
use std::path::PathBuf;

fn write(name: &str, extra: Vec<(String, String)>, flip: Option<u64>) -> exo_log::LogContents {
    let dir = std::env::temp_dir().join(format!("exo-determinism-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path: PathBuf = dir.join(name);
    let meta = RunMetadata {
        scenario: "synthetic".into(),
        seed: 3,
        extra,
        ..RunMetadata::default()
    };
    let w = LogWriter::create(&path, &meta).expect("create");
    for k in 0..500 {
        let (s, mut t, d, x) = exo_log::synthetic::frames(k, true);
        if flip == Some(k) {
            t.torque[2] = f32::from_bits(t.torque[2].to_bits() ^ 1);
        }
        w.sensor(&s);
        w.torque(&t);
        w.diagnostics(&d);
        w.truth(&x);
    }
    w.finish().expect("finish");
    exo_log::read(&path).expect("read")
}

fn kv(k: &str, v: &str) -> (String, String) {
    (k.to_owned(), v.to_owned())
}

#[test]
fn issue_11_the_same_run_differs_only_in_the_documented_wall_clock_keys() {
    assert_eq!(
        WALL_CLOCK_KEYS,
        ["start_unix_ns"],
        "docs/determinism.md lists these"
    );
    // The writer records the wall-clock start itself: two writes a few ms apart differ in it.
    let a = write("a.mcap", vec![kv("duration_s", "0.5")], None);
    std::thread::sleep(std::time::Duration::from_millis(2));
    let b = write("b.mcap", vec![kv("duration_s", "0.5")], None);
    assert_ne!(a.start_unix_ns, b.start_unix_ns);
    assert_eq!(same_run(&a, &b, WALL_CLOCK_KEYS), Ok(()));
    // Without the exclusion the wall-clock key is a difference, and it is named.
    let e = same_run(&a, &b, &[]).unwrap_err();
    assert!(e.contains("start_unix_ns"), "{e}");
    // Any other metadata difference counts.
    let c = write("c.mcap", vec![kv("duration_s", "0.6")], None);
    let e = same_run(&a, &c, WALL_CLOCK_KEYS).unwrap_err();
    assert!(e.contains("duration_s"), "{e}");
    // So does one bit of one message.
    let d = write("d.mcap", vec![kv("duration_s", "0.5")], Some(321));
    let e = same_run(&a, &d, WALL_CLOCK_KEYS).unwrap_err();
    assert_eq!(e, "/torque: message 321 differs");
}
