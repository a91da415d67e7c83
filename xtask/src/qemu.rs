//! `cargo xtask qemu`: run the QEMU image over the replay script and compare with the host build.

use crate::firmware::{self, Board};
use crate::{compare, cost, paths, proof_script, reference};
use anyhow::{Context, Result, bail};
use exo_frames::{FromBytes, TorqueFrame};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Wall-clock limit of one QEMU run: only a guard against a QEMU that never exits (a stuck
/// image is stopped by its own watchdog in virtual time). The full script takes about a minute
/// on an idle machine, but 300 s were exceeded on a machine shared by five builds; the results
/// do not depend on the wall clock (`-icount`).
const TIMEOUT: Duration = Duration::from_secs(1200);

/// What one QEMU run reported and wrote.
#[derive(Debug)]
pub struct QemuRun {
    /// Folder holding `torques.bin`, `diagnostics.bin`, `cost.bin`, `config.bin`.
    pub dir: PathBuf,
    /// Ticks the image ran.
    pub ticks: u64,
    /// Overruns it counted.
    pub overruns: u32,
    /// Stack high-water mark of the running image (main's idle loop plus the tick), from stack
    /// painting, bytes.
    pub stack_bytes: u32,
    /// Stack high-water mark of the boot (config decoding, controller construction), bytes.
    pub boot_stack_bytes: u32,
    /// SysTick counts of the two calibration loops.
    pub calib: (u32, u32),
}

/// Finds `key=value` in a report line.
fn field(line: &str, key: &str) -> Option<u64> {
    line.split_whitespace()
        .find_map(|w| w.strip_prefix(key)?.strip_prefix('=')?.parse().ok())
}

/// Runs the ELF under `qemu-system-arm -machine mps2-an386` with deterministic instruction
/// counting (`-icount shift=0,sleep=off`: 1 ns of virtual time per instruction, and idle time
/// skipped to the next timer instead of following the host clock). `args` go to the image's
/// semihosting command line. Returns whether QEMU exited with success, and its stdout.
fn run_qemu(elf: &Path, dir: &Path, args: &[&str]) -> Result<(bool, String)> {
    if dir.exists() {
        std::fs::remove_dir_all(dir)?;
    }
    std::fs::create_dir_all(dir)?;
    let mut semihosting = String::from("enable=on,target=native,arg=exo-firmware");
    for a in args {
        semihosting.push_str(",arg=");
        semihosting.push_str(a);
    }
    let mut child = Command::new("qemu-system-arm")
        .current_dir(dir)
        .args(["-machine", "mps2-an386", "-cpu", "cortex-m4"])
        .args(["-nographic", "-monitor", "none", "-serial", "none"])
        .args(["-semihosting-config", &semihosting])
        .args(["-icount", "shift=0,sleep=off", "-no-reboot"])
        .arg("-kernel")
        .arg(elf)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .context("starting qemu-system-arm (Debian: apt-get install -y qemu-system-arm)")?;
    let mut stdout = child.stdout.take().context("QEMU's stdout")?;
    let reader = std::thread::spawn(move || {
        let mut out = String::new();
        let _ = stdout.read_to_string(&mut out);
        out
    });
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait()? {
            break s;
        }
        if started.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            bail!("QEMU did not finish within {TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = reader.join().unwrap_or_default();
    Ok((status.success(), out))
}

/// Runs the image over its embedded script to the end.
pub fn run_image(elf: &Path, dir: &Path) -> Result<QemuRun> {
    let (ok, out) = run_qemu(elf, dir, &[])?;
    print!("{out}");
    if let Some(line) = out.lines().find(|l| l.starts_with("exo-fw halt")) {
        bail!("the firmware halted under QEMU: {line}");
    }
    if !ok {
        bail!("QEMU exited with failure");
    }
    let boot = out
        .lines()
        .find(|l| l.starts_with("exo-fw boot"))
        .context("no boot report from the firmware")?;
    let done = out
        .lines()
        .find(|l| l.starts_with("exo-fw done"))
        .context("no end-of-run report from the firmware")?;
    let num =
        |line: &str, key: &str| field(line, key).with_context(|| format!("no {key} in {line:?}"));
    Ok(QemuRun {
        dir: dir.to_path_buf(),
        ticks: num(done, "ticks")?,
        overruns: num(done, "overruns")? as u32,
        stack_bytes: num(done, "stack_bytes")? as u32,
        boot_stack_bytes: num(done, "boot_stack_bytes")? as u32,
        calib: (
            num(boot, "calib_10k")? as u32,
            num(boot, "calib_20k")? as u32,
        ),
    })
}

/// Provokes `fault` (`hang`, `hardfault` or `panic`) at tick `at` and checks the image stops
/// the way it must: the frames before match the host, then a zero-torque all-safe frame is the
/// last thing commanded, the halt names `reason`, and QEMU exits with failure.
fn fault_test(
    elf: &Path,
    dir: &Path,
    fault: &str,
    at: usize,
    reason: &str,
    host: &reference::HostRun,
) -> Result<()> {
    use exo_frames::{IntoBytes, JointMode};
    let (ok, out) = run_qemu(elf, dir, &[&format!("fault={fault}@{at}")])?;
    let expect = format!("exo-fw halt reason={reason}");
    if ok || !out.lines().any(|l| l == expect) {
        bail!("fault test {fault}: expected {expect:?} and a failing exit, got:\n{out}");
    }
    let fw = read(dir, "torques.bin")?;
    let n = size_of::<TorqueFrame>();
    // Ticks 0..=at were commanded (the fault comes after the torque of tick `at`), then the
    // handler's zero frame.
    if fw.len() != (at + 2) * n {
        bail!(
            "fault test {fault}: {} torque frames written, expected {}",
            fw.len() / n,
            at + 2
        );
    }
    check(
        "torque (before the fault)",
        compare::torques(&fw[..(at + 1) * n], host.torques[..=at].as_bytes()),
    )?;
    let last = TorqueFrame::read_from_bytes(&fw[(at + 1) * n..])
        .map_err(|_| anyhow::anyhow!("frame size"))?;
    if last.torque != [0.0; 4] || last.mode != [JointMode::Safe.code(); 4] {
        bail!("fault test {fault}: the last frame is not zero torque on every joint: {last:?}");
    }
    println!("fault test {fault}@{at}: zero torque commanded, then halted ({reason})");
    Ok(())
}

fn read(dir: &Path, name: &str) -> Result<Vec<u8>> {
    std::fs::read(dir.join(name)).with_context(|| format!("reading the firmware's {name}"))
}

/// The whole proof. Exits with an error on the first difference.
pub fn prove(profile: Option<&Path>) -> Result<()> {
    let out = paths::board_out(Board::Qemu.name());
    let sc = proof_script::standard();
    let files = sc.write(&out)?;
    let built = firmware::build(Board::Qemu, profile, Some(&files))?;
    println!(
        "replay script: {} frames, {} segments, {} injected overruns; profile {}",
        sc.len(),
        sc.segments.len(),
        sc.overruns(),
        built.profile.display()
    );

    let host = reference::run(&built.profile, &sc)?;
    reference::check_expectations(&sc, &host)?;
    println!("host run exercises every segment's phases and faults");

    let run = run_image(&built.elf, &out.join("run"))?;

    let fw_config = read(&run.dir, "config.bin")?;
    if fw_config != host.config_bytes {
        std::fs::write(run.dir.join("config.host.bin"), &host.config_bytes)?;
        let at = fw_config
            .iter()
            .zip(&host.config_bytes)
            .position(|(a, b)| a != b)
            .unwrap_or(fw_config.len().min(host.config_bytes.len()));
        // Name the differing fields: decode the firmware's bytes and diff the Debug forms.
        let detail = match postcard::from_bytes::<exo_control::Config>(&fw_config) {
            Ok(fw) => {
                let (a, b) = (format!("{fw:#?}"), format!("{:#?}", host.config));
                a.lines()
                    .zip(b.lines())
                    .filter(|(x, y)| x != y)
                    .take(10)
                    .map(|(x, y)| format!("\n  firmware {}\n  host     {}", x.trim(), y.trim()))
                    .collect::<String>()
            }
            Err(e) => format!(" (the firmware's bytes do not decode on the host: {e})"),
        };
        bail!(
            "the firmware's Config differs from the host's ({} vs {} postcard bytes, first at \
             byte {at}; was the profile or exo-control changed during the build?){detail}",
            fw_config.len(),
            host.config_bytes.len()
        );
    }
    if run.ticks != sc.len() as u64 {
        bail!("the firmware ran {} ticks of {}", run.ticks, sc.len());
    }
    if run.overruns as usize != sc.overruns() {
        bail!(
            "the firmware counted {} overruns, {} were injected",
            run.overruns,
            sc.overruns()
        );
    }
    use exo_frames::IntoBytes;
    let fw_torques = read(&run.dir, "torques.bin")?;
    check(
        "torque",
        compare::torques(&fw_torques, host.torques.as_slice().as_bytes()),
    )?;
    let fw_diag = read(&run.dir, "diagnostics.bin")?;
    check(
        "diagnostics",
        compare::diagnostics(&fw_diag, host.diagnostics.as_slice().as_bytes()),
    )?;
    println!(
        "QEMU proof: {} torque and diagnostics frames bit-identical to the host build; \
         Config bit-identical; {} overruns detected as injected; stack {} bytes running, {} at boot",
        sc.len(),
        run.overruns,
        run.stack_bytes,
        run.boot_stack_bytes
    );

    let per_count = cost::instructions_per_count(run.calib.0, run.calib.1)?;
    let counts: Vec<u32> = read(&run.dir, "cost.bin")?
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let torques: Vec<TorqueFrame> = fw_torques
        .chunks_exact(size_of::<TorqueFrame>())
        .filter_map(|c| TorqueFrame::read_from_bytes(c).ok())
        .collect();
    let stats = cost::per_task(&counts, &torques, per_count);
    let mut table = cost::table(&stats, per_count);
    let latency: Vec<u32> = read(&run.dir, "latency.bin")?
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    // The tick after an injected overrun starts late by design (the burn ran into it).
    let after_overrun = |i: usize| {
        i > 0
            && sc.script.injection_at(i - 1) == Some(exo_runtime::replay_script::Injection::Overrun)
    };
    let on_time: Vec<u32> = latency
        .iter()
        .enumerate()
        .filter(|(i, _)| !after_overrun(*i))
        .map(|(_, l)| *l)
        .collect();
    table.push_str(&cost::jitter_line(&on_time, per_count));
    print!("{table}");
    std::fs::write(out.join("cost.txt"), &table)?;
    crate::size::check_stack(&run)?;
    if let Some(all) = stats.last() {
        cost::check_budget(all)?;
        println!(
            "step cost within budget: median {} <= {}, max {} <= {} instructions",
            all.median,
            cost::MEDIAN_BUDGET,
            all.max,
            cost::MAX_BUDGET
        );
    }

    // The same image, made to hang (the watchdog must stop it), to fault (the HardFault
    // handler must) and to panic (the panic handler must): each commands zero torque first.
    fault_test(
        &built.elf,
        &out.join("hang"),
        "hang",
        1000,
        "watchdog",
        &host,
    )?;
    fault_test(
        &built.elf,
        &out.join("hardfault"),
        "hardfault",
        1500,
        "hard_fault",
        &host,
    )?;
    fault_test(
        &built.elf,
        &out.join("panic"),
        "panic",
        2000,
        "panic",
        &host,
    )?;
    // A runaway recursion: the MPU guard below the stack must catch it before it overwrites
    // anything, and the handler must still command zero torque on a fresh stack.
    fault_test(
        &built.elf,
        &out.join("overflow"),
        "overflow",
        2500,
        "stack_overflow",
        &host,
    )?;
    Ok(())
}

fn check(what: &str, r: Result<Vec<compare::Difference>, String>) -> Result<()> {
    compare::require_identical(what, r, "firmware")
}
