//! `cargo xtask fuzz`: runs exo's fuzz targets (crates/fuzz) for a given time.
//!
//! ```text
//! cargo xtask fuzz [--for DURATION] [--target NAME|all] [--engine auto|libfuzzer|mutator]
//!                  [--seed N] [--dev]
//! ```
//!
//! - `libfuzzer`: cargo-fuzz on a nightly toolchain, coverage-guided, corpus kept in
//!   `target/fuzz/corpus/TARGET` (seeded from `exo-fuzz seeds`), findings in
//!   `target/fuzz/findings/TARGET/`.
//! - `mutator`: the seeded byte mutator of exo-fuzz on the pinned stable toolchain (the CI
//!   slice; `--dev` uses the debug build CI already has).
//! - `auto` (default): libFuzzer where `cargo +nightly fuzz` works, else the mutator (and it
//!   says so). Install the former with `rustup toolchain install nightly` and
//!   `cargo install cargo-fuzz`.
//!
//! DURATION is seconds, or a number with `s`, `m` or `h` (default `60s`), split evenly over the
//! targets. Exit status 1 if any target has a finding. Results: docs/reliability.md.

use crate::paths;
use anyhow::{Context, Result, bail};
use std::process::Command;

/// The targets (the names of crates/fuzz's `TARGETS` and of fuzz/fuzz_targets/*.rs).
const TARGETS: [&str; 4] = [
    "mcap_reader",
    "profile_toml",
    "identify_csv",
    "frame_decode",
];

/// Usage line of `cargo xtask fuzz`.
pub const USAGE: &str = "cargo xtask fuzz [--for DURATION] [--target NAME|all] \
                         [--engine auto|libfuzzer|mutator] [--seed N] [--dev]";

#[derive(Debug)]
struct Options {
    seconds: f64,
    targets: Vec<&'static str>,
    engine: String,
    seed: u64,
    dev: bool,
}

fn parse_duration(s: &str) -> Result<f64> {
    let (num, unit) = match s.char_indices().find(|(_, c)| c.is_ascii_alphabetic()) {
        Some((i, _)) => s.split_at(i),
        None => (s, "s"),
    };
    let v: f64 = num
        .parse()
        .with_context(|| format!("--for {s:?}: not a duration"))?;
    let scale = match unit {
        "s" => 1.0,
        "m" | "min" => 60.0,
        "h" => 3600.0,
        other => bail!("--for {s:?}: unknown unit {other:?} (s, m, h)"),
    };
    if !(v.is_finite() && v > 0.0) {
        bail!("--for {s:?}: must be positive");
    }
    Ok(v * scale)
}

fn parse(args: &[String]) -> Result<Options> {
    let mut o = Options {
        seconds: 60.0,
        targets: TARGETS.to_vec(),
        engine: "auto".into(),
        seed: 0,
        dev: false,
    };
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .with_context(|| format!("{a} needs a value"))
        };
        match a.as_str() {
            "--for" => o.seconds = parse_duration(&value()?)?,
            "--target" => {
                let name = value()?;
                o.targets = match TARGETS.iter().find(|t| **t == name) {
                    Some(t) => vec![*t],
                    None if name == "all" => TARGETS.to_vec(),
                    None => bail!(
                        "unknown fuzz target {name:?}; one of {}",
                        TARGETS.join(", ")
                    ),
                };
            }
            "--engine" => o.engine = value()?,
            "--seed" => o.seed = value()?.parse().context("--seed")?,
            "--dev" => o.dev = true,
            other => bail!("unknown option {other:?}\nusage: {USAGE}"),
        }
    }
    Ok(o)
}

/// Runs `cargo xtask fuzz`.
pub fn run(args: &[String]) -> Result<()> {
    let o = parse(args)?;
    let engine = match o.engine.as_str() {
        "auto" if crate::toolchain::has_cargo_fuzz() => "libfuzzer",
        "auto" => {
            println!(
                "fuzz: `cargo +nightly fuzz` is not available; using the seeded mutator \
                 (install a nightly toolchain and cargo-fuzz for coverage-guided runs)"
            );
            "mutator"
        }
        "libfuzzer" | "mutator" => o.engine.as_str(),
        other => bail!("unknown engine {other:?}: auto, libfuzzer or mutator"),
    };
    let per_target = o.seconds / o.targets.len() as f64;
    println!(
        "fuzz: {engine}, {} target(s), {per_target:.0} s each, seed {}",
        o.targets.len(),
        o.seed
    );
    match engine {
        "libfuzzer" => libfuzzer(&o, per_target),
        _ => mutator(&o),
    }
}

fn cargo() -> Command {
    Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()))
}

fn mutator(o: &Options) -> Result<()> {
    let mut cmd = cargo();
    cmd.current_dir(paths::root())
        .args(["run", "--quiet", "-p", "exo-fuzz", "--bin", "exo-fuzz"]);
    if !o.dev {
        cmd.arg("--release");
    }
    let target = if o.targets.len() == 1 {
        o.targets[0]
    } else {
        "all"
    };
    cmd.args(["--", "run", target, "--for"])
        .arg(format!("{}", o.seconds))
        .args(["--seed", &o.seed.to_string(), "--findings"])
        .arg(paths::target().join("fuzz/findings"));
    let status = cmd.status().context("running exo-fuzz")?;
    if !status.success() {
        bail!("fuzzing found something (see the findings above), or exo-fuzz failed ({status})");
    }
    Ok(())
}

fn libfuzzer(o: &Options, seconds: f64) -> Result<()> {
    let fuzz_dir = paths::root().join("fuzz");
    let mut failed = Vec::new();
    for target in &o.targets {
        let corpus = paths::target().join("fuzz/corpus").join(target);
        if !corpus.is_dir() {
            let status = cargo()
                .current_dir(paths::root())
                .args([
                    "run", "--quiet", "-p", "exo-fuzz", "--bin", "exo-fuzz", "--",
                ])
                .args(["seeds", target, "--out"])
                .arg(&corpus)
                .status()
                .context("writing the seed corpus")?;
            if !status.success() {
                bail!("cannot write the seed corpus of {target}");
            }
        }
        let findings = paths::target().join("fuzz/findings").join(target);
        std::fs::create_dir_all(&findings)?;
        let out = Command::new("cargo")
            .current_dir(&fuzz_dir)
            .args(["+nightly", "fuzz", "run", "--fuzz-dir", "."])
            .arg("--target-dir")
            .arg(paths::target().join("fuzz/libfuzzer"))
            .arg(target)
            .arg(&corpus)
            .arg("--")
            .arg(format!("-max_total_time={}", seconds.ceil() as u64))
            .arg(format!("-seed={}", o.seed.max(1)))
            .arg(format!("-artifact_prefix={}/", findings.display()))
            .args([
                "-rss_limit_mb=2048",
                "-max_len=1048576",
                "-print_final_stats=1",
            ])
            .env_remove("RUSTFLAGS")
            .output()
            .with_context(|| format!("running cargo +nightly fuzz run {target}"))?;
        let log = String::from_utf8_lossy(&out.stderr);
        let stat = |key: &str| {
            log.lines()
                .rev()
                .find_map(|l| l.strip_prefix(key).map(|v| v.trim().to_owned()))
                .unwrap_or_else(|| "?".into())
        };
        println!(
            "{target:<14} {} executions ({}/s), {} new inputs, peak RSS {} MB, {}",
            stat("stat::number_of_executed_units:"),
            stat("stat::average_exec_per_sec:"),
            stat("stat::new_units_added:"),
            stat("stat::peak_rss_mb:"),
            if out.status.success() {
                "no finding"
            } else {
                "FINDING"
            }
        );
        if !out.status.success() {
            let tail: Vec<&str> = log.lines().rev().take(30).collect();
            for l in tail.into_iter().rev() {
                println!("  | {l}");
            }
            failed.push(*target);
        }
    }
    if !failed.is_empty() {
        bail!(
            "libFuzzer found something in {} (inputs in target/fuzz/findings/)",
            failed.join(", ")
        );
    }
    Ok(())
}
