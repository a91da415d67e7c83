//! MCAP writer and reader throughput on a simulated minute (60 000 ticks × 4 frame channels
//! plus events) of the deterministic synthetic run (`exo_log::synthetic`), and the file size.
//!
//! The frames are generated before timing, so the numbers are the logger's: enqueue, protobuf
//! encoding, zstd chunking and file writes (write), or file read, decompression and decoding
//! (read); and the control loop's own cost per tick, queuing four frames
//! (enqueue_one_tick). Run: `cargo bench -p exo-bench --bench log`; with
//! `EXO_BENCH_LOG=walk.mcap` the frames of a recorded run are also written in each profile and
//! their size printed.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use exo_frames::{DiagnosticsFrame, SensorFrame, TorqueFrame, TruthFrame};
use exo_log::{LogWriter, RunMetadata, derive_events};
use std::path::Path;

const TICKS: u64 = 60_000;

type Tick = (SensorFrame, TorqueFrame, DiagnosticsFrame, TruthFrame);

fn minute() -> Vec<Tick> {
    (0..TICKS)
        .map(|k| exo_log::synthetic::frames(k, true))
        .collect()
}

fn write(path: &Path, frames: &[Tick]) -> exo_log::LogStats {
    write_with(path, frames, exo_log::LogProfile::Full)
}

fn write_with(path: &Path, frames: &[Tick], profile: exo_log::LogProfile) -> exo_log::LogStats {
    let options = exo_log::LogOptions { profile, tap: None };
    let w = LogWriter::create_with(path, &RunMetadata::default(), options).unwrap();
    let mut prev: Option<&TorqueFrame> = None;
    for (s, t, d, x) in frames {
        w.sensor(s);
        w.torque(t);
        w.diagnostics(d);
        w.truth(x);
        for e in derive_events(prev, t) {
            w.event(&e);
        }
        prev = Some(t);
    }
    w.finish().unwrap()
}

/// The frames of a recorded log (`EXO_BENCH_LOG=walk.mcap`, e.g. from `exo sim walk --duration
/// 60`) written again in each profile: MB per simulated minute of its frame channels, events and
/// `/log` (`/tf` and `/robot_description` need the simulator and are left out; `exo sim` adds
/// them).
fn relog(recorded: &Path, tmp: &Path) {
    let log = exo_log::read(recorded).unwrap();
    let minutes = log.sensors.len() as f64 / 60_000.0;
    let frames: Vec<Tick> = log
        .sensors
        .iter()
        .zip(&log.torques)
        .zip(&log.diagnostics)
        .zip(&log.truths)
        .map(|(((s, t), d), x)| (*s, *t, *d, *x))
        .collect();
    for profile in exo_log::LogProfile::ALL {
        let p = tmp.with_extension(format!("relog.{profile}.mcap"));
        let s = write_with(&p, &frames, profile);
        eprintln!(
            "{}: profile {profile}: {:.2} MB per simulated minute (frame channels, events, /log)",
            recorded.display(),
            s.bytes as f64 / 1e6 / minutes
        );
        let _ = std::fs::remove_file(&p);
    }
}

fn bench_log(c: &mut Criterion) {
    let frames = minute();
    let path = std::env::temp_dir().join(format!("exo-bench-log-{}.mcap", std::process::id()));
    let stats = write(&path, &frames);
    let messages = stats.messages.total();
    eprintln!(
        "simulated minute: {messages} messages, {} bytes ({:.2} MB, {:.1} B/message), {} blocked sends",
        stats.bytes,
        stats.bytes as f64 / 1e6,
        stats.bytes as f64 / messages as f64,
        stats.blocked_sends
    );

    // The size of a simulated minute in each profile (docs/log-format.md "Profiles and size").
    for profile in exo_log::LogProfile::ALL {
        let p = path.with_extension(format!("{profile}.mcap"));
        let s = write_with(&p, &frames, profile);
        eprintln!(
            "profile {profile}: {:.2} MB per simulated minute",
            s.bytes as f64 / 1e6
        );
        let _ = std::fs::remove_file(&p);
    }

    if let Ok(recorded) = std::env::var("EXO_BENCH_LOG") {
        relog(Path::new(&recorded), &path);
    }

    let mut g = c.benchmark_group("log");
    g.sample_size(10);
    g.throughput(Throughput::Elements(messages));
    g.bench_function("write_simulated_minute", |b| {
        b.iter(|| write(&path, &frames))
    });
    g.bench_function("read_simulated_minute", |b| {
        b.iter(|| exo_log::read(&path).unwrap().sensors.len())
    });
    g.finish();

    // What the control loop pays per tick: queuing its four frames, with the loop's own work
    // (here a 20 µs spin, not timed) between ticks so the logger keeps up, as in a closed loop.
    let mut g = c.benchmark_group("log");
    g.throughput(Throughput::Elements(4));
    let loop_path = path.with_extension("loop.mcap");
    let w = LogWriter::create(&loop_path, &RunMetadata::default()).unwrap();
    let mut k = 0usize;
    g.bench_function("enqueue_one_tick", |b| {
        b.iter_custom(|iters| {
            let mut total = std::time::Duration::ZERO;
            for _ in 0..iters {
                let spin = std::time::Instant::now();
                while spin.elapsed() < std::time::Duration::from_micros(20) {
                    std::hint::spin_loop();
                }
                let (s, t, d, x) = &frames[k % frames.len()];
                k += 1;
                let t0 = std::time::Instant::now();
                w.sensor(s);
                w.torque(t);
                w.diagnostics(d);
                w.truth(x);
                total += t0.elapsed();
            }
            total
        })
    });
    g.finish();
    let stats = w.finish().unwrap();
    eprintln!("enqueue bench: {} blocked sends", stats.blocked_sends);
    let _ = std::fs::remove_file(&loop_path);
    let _ = std::fs::remove_file(&path);
}

criterion_group!(benches, bench_log);
criterion_main!(benches);
