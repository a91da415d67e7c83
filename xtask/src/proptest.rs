//! `cargo xtask proptest`: a property-test campaign with fresh random cases.
//!
//! ```text
//! cargo xtask proptest [--rounds N] [--cases N] [--seed N]
//! ```
//!
//! `cargo test` draws the same property-test cases on every run (`PROPTEST_RNG_SEED` is fixed in
//! `.cargo/config.toml`), so the test command and CI are repeatable. This campaign runs the
//! property tests of the control and link crates (release build) for `--rounds` rounds (default
//! 10), each with a new seed and `--cases` cases per property (default 1000), and stops at the
//! first failure with the seed that reproduces it (`PROPTEST_RNG_SEED=S PROPTEST_CASES=N
//! cargo test --release -p …`). A failure's shrunk case is also saved by proptest in the
//! test's `.proptest-regressions` file: check it in with the fix.

use crate::paths;
use anyhow::{Context, Result, bail};
use std::process::Command;

/// Usage line of `cargo xtask proptest`.
pub const USAGE: &str = "cargo xtask proptest [--rounds N] [--cases N] [--seed N]";

/// The crates whose tests hold property tests.
const CRATES: [&str; 2] = ["exo-control", "exo-link"];

/// Runs `cargo xtask proptest`.
pub fn run(args: &[String]) -> Result<()> {
    let (mut rounds, mut cases, mut seed) = (10u32, 1000u32, None::<u64>);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let value = it
            .next()
            .with_context(|| format!("{a} needs a number\nusage: {USAGE}"))?;
        let bad = || format!("{a} {value:?}: not a whole number\nusage: {USAGE}");
        match a.as_str() {
            "--rounds" => rounds = value.parse().with_context(bad)?,
            "--cases" => cases = value.parse().with_context(bad)?,
            "--seed" => seed = Some(value.parse().with_context(bad)?),
            other => bail!("unknown option {other:?}\nusage: {USAGE}"),
        }
    }
    if rounds == 0 || cases == 0 {
        bail!("--rounds and --cases must be at least 1");
    }
    // Without --seed, a seed from the clock: each campaign explores new cases.
    let first = seed.unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64)
    });
    for round in 0..rounds {
        let s = first.wrapping_add(u64::from(round));
        println!(
            "proptest: round {} of {rounds}, seed {s}, {cases} cases",
            round + 1
        );
        let mut cmd = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
        cmd.current_dir(paths::root())
            .args(["test", "--release", "--quiet"])
            .env("PROPTEST_RNG_SEED", s.to_string())
            .env("PROPTEST_CASES", cases.to_string());
        for c in CRATES {
            cmd.args(["-p", c]);
        }
        let status = cmd.status().context("running cargo test")?;
        if !status.success() {
            bail!(
                "a property failed in round {}: reproduce with PROPTEST_RNG_SEED={s} \
                 PROPTEST_CASES={cases} cargo test --release -p {}",
                round + 1,
                CRATES.join(" -p ")
            );
        }
    }
    println!("proptest: {rounds} round(s) of {cases} cases passed, seeds {first}..");
    Ok(())
}
