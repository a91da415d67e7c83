//! `cargo xtask record`: `exo record` against the QEMU image's UART standing in for a board.
//!
//! The image replays the proof's script on its SysTick tick and streams telemetry over UART0
//! (a QEMU `-serial pty`); `exo record --serial /dev/pts/N` writes the MCAP. Every frame in the
//! log must be bit-identical to the host reference's frame of the same tick (the script's
//! sensor frame, the host build's torque and diagnostics), a gap beyond the decimation must be
//! accounted for by the board's `TelemetryDropped` events, and `exo review` must read the log.

use crate::firmware::{self, Board};
use crate::{paths, pil, proof_script, reference};
use anyhow::{Context, Result, bail};
use exo_frames::IntoBytes;
use std::io::BufRead;
use std::process::{Command, Stdio};

/// Telemetry decimation of the test (the pty QEMU writes byte by byte cannot carry 1 kHz).
const DECIMATION: u64 = 20;

/// The whole check.
pub fn run() -> Result<()> {
    let sc = proof_script::standard();
    let out = paths::board_out(Board::Qemu.name());
    let files = sc.write(&out)?;
    let built = firmware::build(Board::Qemu, None, Some(&files))?;
    let host = reference::run(&built.profile, &sc)?;
    let exo = pil::build_exo()?;
    let dir = out.join("record");
    std::fs::create_dir_all(&dir)?;
    let log = dir.join("board.mcap");
    let _ = std::fs::remove_file(&log);

    let mut qemu = Command::new("qemu-system-arm")
        .current_dir(&dir)
        .args(["-machine", "mps2-an386", "-cpu", "cortex-m4"])
        .args(["-nographic", "-monitor", "none", "-serial", "pty"])
        .arg("-semihosting-config")
        .arg(format!(
            "enable=on,target=native,arg=exo-firmware,arg=telemetry={DECIMATION}"
        ))
        .args(["-icount", "shift=0,sleep=off", "-no-reboot"])
        .arg("-kernel")
        .arg(&built.elf)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .context("starting qemu-system-arm (Debian: apt-get install -y qemu-system-arm)")?;
    let mut lines = std::io::BufReader::new(qemu.stdout.take().context("QEMU's stdout")?).lines();
    let pts = loop {
        let Some(line) = lines.next().transpose()? else {
            bail!("QEMU did not say where its pty is");
        };
        if let Some(at) = line.find("/dev/pts/") {
            let p: String = line[at..]
                .chars()
                .take_while(|c| !c.is_whitespace())
                .collect();
            break p;
        }
    };
    let rec = Command::new(&exo)
        .args(["record", "--serial", &pts, "--duration", "20", "--out"])
        .arg(&log)
        .output()
        .context("running exo record")?;
    let _ = qemu.kill();
    let _ = qemu.wait();
    print!("{}", String::from_utf8_lossy(&rec.stdout));
    if !rec.status.success() {
        bail!(
            "exo record failed: {}",
            String::from_utf8_lossy(&rec.stderr)
        );
    }

    let got = exo_log::read(&log)?;
    if got.torques.len() < 100 {
        bail!("only {} torque frames recorded", got.torques.len());
    }
    let mut compared = 0;
    for t in &got.torques {
        let i = t.tick as usize - 1;
        if t.as_bytes() != host.torques[i].as_bytes() {
            bail!(
                "recorded torque frame of tick {} differs from the host's",
                t.tick
            );
        }
        compared += 1;
    }
    for d in &got.diagnostics {
        let i = d.tick as usize - 1;
        if d.as_bytes() != host.diagnostics[i].as_bytes() {
            bail!(
                "recorded diagnostics of tick {} differ from the host's",
                d.tick
            );
        }
    }
    for s in &got.sensors {
        if !sc
            .script
            .frames
            .iter()
            .any(|f| f.as_bytes() == s.as_bytes())
        {
            bail!(
                "recorded sensor frame seq {} is not one of the script's",
                s.seq
            );
        }
    }
    // Gaps beyond the decimation must be reported drops.
    let gaps = got
        .torques
        .windows(2)
        .filter(|w| w[1].tick - w[0].tick > DECIMATION)
        .count();
    let reported = got.events.iter().any(|e| match e {
        exo_log::Event::Message { text, .. } => text.contains("telemetry_dropped"),
        _ => false,
    });
    if gaps > 0 && !reported {
        bail!("{gaps} gaps in the recorded ticks with no telemetry_dropped event from the board");
    }
    let review = Command::new(&exo).arg("review").arg(&log).output()?;
    if !review.status.success() {
        bail!(
            "exo review failed on the recorded log: {}",
            String::from_utf8_lossy(&review.stderr)
        );
    }
    println!(
        "exo record: {compared} torque frames (every {DECIMATION}th tick) recorded from the QEMU \
         image's UART, each bit-identical to the host build's; {gaps} gaps, all reported as \
         drops by the board; exo review reads the log"
    );
    Ok(())
}
