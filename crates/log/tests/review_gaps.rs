//! Issue 11: a damaged chunk skipped by the reader leaves a gap in the ticks; the review must
//! say how much time was lost and must not bridge phases across it (before: a 1.887 s segment
//! where the real one was 0.786 s, and a transition that never happened).

use exo_log::review::review;
use exo_log::synthetic::{CYCLE_TICKS, P1_TICKS};

#[test]
fn issue_11_review_reports_a_lost_chunk_and_does_not_bridge_phases_across_it() {
    let dir = std::env::temp_dir().join(format!("exo-review-gaps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("damaged.mcap");
    exo_log::synthetic::write(&path, 40_000, false).expect("write");
    let mut bytes = std::fs::read(&path).expect("read");
    let summary = mcap::Summary::read(&bytes)
        .expect("summary")
        .expect("a summary section");
    let chunks = &summary.chunk_indexes;
    assert!(chunks.len() >= 3, "{} chunks", chunks.len());
    // Damage the compressed data of a middle chunk: its CRC fails, the reader skips it.
    let c = &chunks[chunks.len() / 2];
    let at = (c.chunk_start_offset + c.chunk_length / 2) as usize;
    bytes[at] ^= 0xff;
    bytes[at + 1] ^= 0x55;
    let lost_from = c.message_start_time / exo_log::TICK_NS;
    let lost_to = c.message_end_time / exo_log::TICK_NS;

    let log = exo_log::read_bytes(&bytes).expect("readable");
    assert!(log.truncated.is_some());
    let r = review(&log);
    assert_eq!(r.gaps.len(), 1, "{:?}", r.gaps);
    let g = &r.gaps[0];
    // The gap is the damaged chunk's ticks (a tick's messages may straddle its edges).
    assert!(
        g.after_tick + 1 >= lost_from.saturating_sub(1) && g.next_tick <= lost_to + 2,
        "gap {g:?}, chunk ticks {lost_from}..={lost_to}"
    );
    assert!((g.seconds_lost - g.ticks_lost as f64 / 1000.0).abs() < 1e-12);
    assert!((r.lost_s - g.seconds_lost).abs() < 1e-12);
    assert!(r.to_string().contains("ticks are missing") || r.to_string().contains("missing ("));

    // No segment spans the gap, and no segment is longer than the synthetic phases are.
    for (leg, segs) in &r.phase_timeline {
        for s in segs {
            assert!(
                !(s.start_tick <= g.after_tick && s.end_tick >= g.next_tick),
                "{leg}: {s:?} bridges {g:?}"
            );
            let longest = (CYCLE_TICKS - P1_TICKS) as f64 / 1000.0;
            assert!(s.duration_s <= longest + 1e-9, "{leg}: {s:?}");
        }
    }
    // Every reported transition is one the synthetic run made, at its tick.
    for t in &r.phase_transitions {
        let offset = if t.leg == "left" { 0 } else { CYCLE_TICKS / 2 };
        let k = (t.tick + offset) % CYCLE_TICKS;
        assert!(k == 0 || k == P1_TICKS, "invented transition {t:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
