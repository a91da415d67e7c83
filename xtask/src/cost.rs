//! Cost of `Controller::step` per tick, in instructions, from the QEMU run.
//!
//! Under `-icount shift=0` QEMU's virtual clock advances exactly 1 ns per instruction, and the
//! AN386's SysTick counts the 25 MHz core clock of that virtual time: one count is 40
//! instructions. The image reads SysTick just before and after `step` and writes the count
//! difference of every tick. The ratio is not assumed: at boot the image times two loops that
//! differ by exactly 20,000 instructions, and the count difference must be 500. A tick's figure
//! is thus exact to one count (40 instructions).

use anyhow::{Result, bail};
use exo_frames::{Task, TorqueFrame};

/// Budget of the controller call's median over every tick of the proof, instructions. Issue 12's
/// target is 3,000; this is what the image achieves today (4,880 before this budget existed,
/// 4,680 after the firmware's copy routines, 4,960 with the plausibility checks of
/// docs/safety/hazards.md H-SENSOR-2/3 and H-STREAM-2, 4,440 with the diagnostics written in
/// place and one-sum finiteness checks, 4,360 without the low-pass of a disabled inertia
/// compensator, 4,160 with the envelope's and impedance's per-config constants computed once; 4,240 on main
/// at `c87b924`, whose proof latches the monitor from tick 16,600 to 41,099; 4,000 without the
/// checks and the envelope pass a latched monitor's safe state replaces, 3,880 with the
/// plausibility checks' change test one XOR a reading, 3,800 with one dispatch on the running
/// sequence for every joint's command and for both legs' phases, 3,600 with one body of the
/// joints' compensation inlined into its loop, 3,520 with the compensation's values stored in
/// the diagnostics frame directly; 3,640 once the envelope's rate limit no longer holds an
/// extension torque beyond its cap (H-EXT-1): the proof's monitor no longer latches M2 in the
/// stairs, so stairs and walking support run their full tick, not the cheaper safe state),
/// 3,520 after the third round (an `f32` tanh, the envelope's fractions decided by one compare,
/// the Kalman observer only where read, walking support's PD and intention per leg: the mean
/// over the proof fell from 3,759 to 3,544, the median by three counts), 3,080 after the fourth
/// round (sensor limits prepared once, the envelope joint by joint with constant indices, the
/// plausibility verdict, the input checks' and the monitor's bookkeeping only when something is
/// pending, a clamp's clip flagged by its own comparisons, the compensation's values put as soon
/// as known), kept as a ratchet so no change makes it worse unnoticed: raise it only for a stated
/// reason.
pub const MEDIAN_BUDGET: u64 = 3_120;
/// Budget of the most expensive controller call of the proof, instructions (issue 12's target:
/// 3,500; 6,320 before this budget existed, 6,120 after the copy routines, 6,400 with the
/// plausibility checks, 5,840 with the diagnostics written in place, 5,760 without the disabled
/// inertia low-pass, 5,560 with the per-config constants, 5,680 on main at `c87b924`, 5,120
/// without the latched monitor's replaced pass, 5,000 with the XOR change test, 4,920 with one
/// dispatch on the sequence, 4,720 with the joints' compensation inlined, 4,600 with its values stored in the
/// diagnostics directly, 4,800 with the monitor no longer latched in the proof, as above, 4,760
/// after the extension cap's shortcut past the band's edge: 16 instructions a tick by an exact
/// count, the rest the SysTick count's phase; 3,920 after the third round, with a task switch
/// that builds only the entered sequence, walking support from a constant: the maximum is now
/// walking support's own ticks, its entry costs 3,880; 3,480 after the fourth round, walking
/// support's swing ticks: the budget is now the target itself).
pub const MAX_BUDGET: u64 = 3_500;

/// Instructions in the longer calibration loop minus the shorter one.
const CALIBRATION_INSTRUCTIONS: u32 = 20_000;

/// Instructions per SysTick count, from the boot calibration.
pub fn instructions_per_count(calib_short: u32, calib_long: u32) -> Result<u32> {
    let counts = calib_long.saturating_sub(calib_short);
    if counts == 0 || !CALIBRATION_INSTRUCTIONS.is_multiple_of(counts) {
        bail!(
            "SysTick calibration gave {counts} counts for {CALIBRATION_INSTRUCTIONS} instructions: \
             is QEMU running with -icount shift=0?"
        );
    }
    Ok(CALIBRATION_INSTRUCTIONS / counts)
}

/// min / median / max over a set of ticks.
#[derive(Clone, Debug)]
pub struct Stats {
    /// Task name (or `all`).
    pub task: String,
    /// Ticks counted.
    pub ticks: usize,
    /// Fewest instructions.
    pub min: u64,
    /// Median.
    pub median: u64,
    /// Most.
    pub max: u64,
}

fn stats(task: &str, mut v: Vec<u64>) -> Option<Stats> {
    if v.is_empty() {
        return None;
    }
    v.sort_unstable();
    Some(Stats {
        task: task.to_owned(),
        ticks: v.len(),
        min: v[0],
        median: v[v.len() / 2],
        max: v[v.len() - 1],
    })
}

/// Groups the per-tick counts by the task active in that tick's torque frame.
pub fn per_task(counts: &[u32], torques: &[TorqueFrame], per_count: u32) -> Vec<Stats> {
    let insns = |c: u32| u64::from(c) * u64::from(per_count);
    let mut out = Vec::new();
    for task in Task::ALL {
        let v: Vec<u64> = counts
            .iter()
            .zip(torques)
            .filter(|(_, t)| t.task == task.code())
            .map(|(c, _)| insns(*c))
            .collect();
        out.extend(stats(task.name(), v));
    }
    out.extend(stats("all", counts.iter().map(|c| insns(*c)).collect()));
    out
}

/// An error naming the figure if the whole proof's median or maximum is over its budget.
pub fn check_budget(all: &Stats) -> Result<()> {
    if all.median > MEDIAN_BUDGET || all.max > MAX_BUDGET {
        bail!(
            "step cost over budget: median {} (budget {MEDIAN_BUDGET}), max {} (budget \
             {MAX_BUDGET}) instructions",
            all.median,
            all.max
        );
    }
    Ok(())
}

/// The cost table as text (also written to `cost.txt`).
pub fn table(stats: &[Stats], per_count: u32) -> String {
    let mut s = format!(
        "step cost under QEMU (-icount shift=0; instructions, resolution {per_count}):\n\
         {:<14} {:>7} {:>8} {:>8} {:>8} {:>9}\n",
        "task", "ticks", "min", "median", "max", "max/168k"
    );
    for st in stats {
        s.push_str(&format!(
            "{:<14} {:>7} {:>8} {:>8} {:>8} {:>8.1}%\n",
            st.task,
            st.ticks,
            st.min,
            st.median,
            st.max,
            st.max as f64 / 168_000.0 * 100.0
        ));
    }
    s
}

/// The tick's start latency (SysTick counts from the tick's due time to the first instruction
/// of the tick, with the link's telemetry interrupts running), as instructions: min, median,
/// max and the jitter (max − min).
pub fn jitter_line(latency_counts: &[u32], per_count: u32) -> String {
    let Some(st) = stats(
        "latency",
        latency_counts
            .iter()
            .map(|c| u64::from(*c) * u64::from(per_count))
            .collect(),
    ) else {
        return String::new();
    };
    format!(
        "tick start latency with link telemetry ({} ticks, instructions): min {} median {} max {}; \
         jitter {} instructions = {:.2} µs at 168 MHz, {:.2} µs of QEMU's 1 instruction/ns\n",
        st.ticks,
        st.min,
        st.median,
        st.max,
        st.max - st.min,
        (st.max - st.min) as f64 / 168.0,
        (st.max - st.min) as f64 / 1000.0
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibration_must_be_exact() {
        assert_eq!(instructions_per_count(500, 1000).unwrap(), 40);
        assert!(instructions_per_count(500, 500).is_err());
        assert!(instructions_per_count(500, 1003).is_err());
    }

    #[test]
    fn stats_group_by_task() {
        let torques: Vec<TorqueFrame> = [0u8, 1, 1, 1]
            .iter()
            .map(|t| TorqueFrame {
                task: *t,
                ..TorqueFrame::default()
            })
            .collect();
        let s = per_task(&[1, 3, 2, 9], &torques, 40);
        let walk = s.iter().find(|s| s.task == "walk").unwrap();
        assert_eq!(
            (walk.ticks, walk.min, walk.median, walk.max),
            (3, 80, 120, 360)
        );
        assert_eq!(s.last().unwrap().ticks, 4);
    }
}
