//! exo's fuzz targets, in one place for both engines that run them:
//!
//! - [`targets`]: each target takes arbitrary bytes and must not panic, hang or allocate
//!   without bound, and checks the invariants a successful parse promises (a profile that
//!   loads builds a controller and round-trips; a decoded frame re-encodes to the same frame).
//! - [`seeds`]: valid inputs of each target, the starting corpus.
//! - [`mutator`]: a seeded byte mutator (bit flips, interesting values, insertions, deletions,
//!   splices, dictionary tokens), so the targets run on stable Rust and in CI. Where a nightly
//!   toolchain and cargo-fuzz exist, `cargo xtask fuzz` runs the same targets under libFuzzer
//!   (`fuzz/fuzz_targets/`), coverage-guided.
//!
//! Results and findings: docs/reliability.md.

pub mod mutator;
pub mod seeds;
pub mod targets;

/// A fuzz target: its name, its function, and the tokens its inputs are made of.
#[derive(Clone, Copy, Debug)]
pub struct Target {
    /// Name (also the cargo-fuzz target's).
    pub name: &'static str,
    /// Runs one input; panics on a finding.
    pub run: fn(&[u8]),
    /// Tokens the mutator inserts (keywords, separators, special numbers).
    pub dictionary: &'static [&'static [u8]],
}

/// Every target.
pub const TARGETS: [Target; 4] = [
    Target {
        name: "mcap_reader",
        run: targets::mcap_reader,
        dictionary: &[
            b"\x89MCAP0\r\n",
            b"zstd",
            b"lz4",
            b"protobuf",
            b"exo.run",
            b"/sensor",
        ],
    },
    Target {
        name: "profile_toml",
        run: targets::profile_toml,
        dictionary: &[
            b"[safety]\n",
            b"[walk]\n",
            b"[wearer]\n",
            b"[compensation.left_knee.admittance]\n",
            b"torque_limit = ",
            b"rate_limit = ",
            b"body_mass = ",
            b"enabled = true\n",
            b"nan",
            b"inf",
            b"-inf",
            b"1e30",
            b"-1e-45",
            b"[1.0, 2.0, 3.0, 4.0]",
            b"\"x\"",
        ],
    },
    Target {
        name: "identify_csv",
        run: targets::identify_csv,
        dictionary: &[
            b"t,angle,torque\n",
            b",",
            b";",
            b"\n",
            b"\xef\xbb\xbf",
            b"NaN",
            b"inf",
            b"1e-203",
            b"1e-12",
            b"-0",
            b"#",
        ],
    },
    Target {
        name: "frame_decode",
        run: targets::frame_decode,
        dictionary: &[
            b"\x08",
            b"\x1a\x10",
            b"\x0d",
            b"\xff\xff\xff\xff\x0f",
            b"\x80\x80\x80",
        ],
    },
];

/// The target named `name`.
pub fn target(name: &str) -> Option<&'static Target> {
    TARGETS.iter().find(|t| t.name == name)
}
