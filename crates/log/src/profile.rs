//! Logging profiles: what a log keeps at which rate.
//!
//! * [`LogProfile::Full`] (the default): every frame channel at 1 kHz, lossless (the frames'
//!   own `f32` bits), `/tf` at 50 Hz for viewing.
//! * [`LogProfile::Compact`]: for long trials and hardware, where the disk or the link is the
//!   limit. `/sensor` and `/torque` stay at 1 kHz and lossless, so a replay through the
//!   controller (`Controller::step` on the logged sensor frames with the logged profile TOML)
//!   still gives the logged torques bit for bit, and with them every controller internal:
//!   `/diagnostics` is therefore dropped, not thinned. `/truth` is thinned to 50 Hz (enough for
//!   plots and the effort metrics to within their sampling), `/tf` to 10 Hz. Events, `/log` and
//!   `/robot_description` are kept whole.
//!
//! The profile is recorded in the run metadata (`log_profile`), so a reader knows a missing
//! channel was left out on purpose.

/// What a log keeps (see the module documentation).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub enum LogProfile {
    /// Every frame channel at 1 kHz, `/tf` at 50 Hz.
    #[default]
    Full,
    /// `/sensor` and `/torque` at 1 kHz, `/truth` at 50 Hz, `/tf` at 10 Hz, no `/diagnostics`.
    Compact,
}

impl LogProfile {
    /// Every profile.
    pub const ALL: [LogProfile; 2] = [LogProfile::Full, LogProfile::Compact];

    /// Its name in the metadata and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            LogProfile::Full => "full",
            LogProfile::Compact => "compact",
        }
    }

    /// The profile of a name, if it is one.
    pub fn parse(name: &str) -> Option<LogProfile> {
        LogProfile::ALL.into_iter().find(|p| p.name() == name)
    }

    /// Ticks between two `/tf` messages (Foxglove's 3D view needs no more than 50 Hz).
    pub fn tf_period_ticks(self) -> u64 {
        match self {
            LogProfile::Full => 20,
            LogProfile::Compact => 100,
        }
    }

    /// Whether the diagnostics frame of `tick` is logged.
    pub fn keeps_diagnostics(self, _tick: u64) -> bool {
        self == LogProfile::Full
    }

    /// Whether the truth frame of `tick` is logged.
    pub fn keeps_truth(self, tick: u64) -> bool {
        match self {
            LogProfile::Full => true,
            LogProfile::Compact => tick.is_multiple_of(20),
        }
    }

    /// zstd level of the chunks. Full: 1, measured here 25 % less logger CPU than level 3 for
    /// a 7 % larger file, because the logger shares two cores with the simulator and the
    /// controller at up to 20× real time. Compact: 9, whose cost (a few MB/s of input) is far
    /// above the ≈ 0.2 MB/s the compact channels produce.
    pub fn zstd_level(self) -> u32 {
        match self {
            LogProfile::Full => 1,
            LogProfile::Compact => 9,
        }
    }
}

impl std::fmt::Display for LogProfile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_rates_are_the_documented_ones() {
        for p in LogProfile::ALL {
            assert_eq!(LogProfile::parse(p.name()), Some(p));
        }
        assert_eq!(LogProfile::parse("tiny"), None);
        // /tf: 50 Hz full, 10 Hz compact; truth: 1 kHz full, 50 Hz compact.
        assert_eq!(1000 / LogProfile::Full.tf_period_ticks(), 50);
        assert_eq!(1000 / LogProfile::Compact.tf_period_ticks(), 10);
        assert_eq!(
            (0..1000)
                .filter(|&k| LogProfile::Compact.keeps_truth(k))
                .count(),
            50
        );
        assert!((0..1000).all(|k| LogProfile::Full.keeps_truth(k)));
        assert!(!LogProfile::Compact.keeps_diagnostics(0));
    }
}
