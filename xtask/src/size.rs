//! `cargo xtask fw size`: flash and static RAM of the three images, against the budgets; and
//! the stack budgets, which `cargo xtask qemu` checks on its own run of the image.
//!
//! Flash and static RAM are read from the ELF. The stack is measured by running the image (stack
//! painting), and the proof's run is that very image over that very script, so the stack is
//! checked there: a second full run of the script under QEMU only to read two numbers took
//! almost six minutes of CI on a 2-core machine.

use crate::firmware::{self, Board};
use crate::{image, paths, proof_script, qemu};
use anyhow::{Result, bail};
use std::path::Path;

/// Flash budget of the STM32 image without USB (issue 12: ≤ 64 KiB), bytes.
pub const STM32_FLASH_BUDGET: u64 = 64 * 1024;
/// Flash budget of the STM32 image with the link over USB CDC, bytes.
pub const FLASH_BUDGET: u64 = 128 * 1024;
/// Flash budget of the QEMU image without its replay, bytes. Above the board's: it also holds
/// what only a test stand carries (the uploaded profile's decoder for processor-in-the-loop,
/// about 16 KB; semihosting, the fault injections), and since run-time parameter sets it
/// validates a changed profile on the image (about 22 KB, folded away at compile time while the
/// only profile was the compiled-in constant) and writes it by path (about 14 KB), as the
/// STM32 image with USB does. The mps2-an386 has 4 MiB.
pub const QEMU_FLASH_BUDGET: u64 = 160 * 1024;
/// Static RAM budget (`.data` + `.bss` + `.uninit`): strictly below 16 KiB, so this is the
/// largest allowed figure, bytes.
pub const STATIC_RAM_BUDGET: u64 = 16 * 1024 - 1;
/// Stack budget of the running image (deepest use measured by stack painting under QEMU), bytes.
pub const STACK_BUDGET: u64 = 16 * 1024;
/// Stack budget of the boot (issue 12: ≤ 4 KiB; the profile is a constant, not decoded), bytes.
pub const BOOT_STACK_BUDGET: u64 = 4 * 1024;

/// Prints figures against their budgets and remembers which are over.
#[derive(Default)]
struct Report {
    over: Vec<String>,
}

impl Report {
    fn check(&mut self, what: &str, value: u64, budget: u64) {
        let kib = |b: u64| b as f64 / 1024.0;
        let ok = value <= budget;
        println!(
            "  {what:<40} {value:>8} B {:>7.1} KiB   budget {:>6.1} KiB  {}",
            kib(value),
            kib(budget),
            if ok { "ok" } else { "OVER" }
        );
        if !ok {
            self.over.push(what.to_owned());
        }
    }

    /// An error naming every figure over its budget.
    fn finish(self) -> Result<()> {
        if !self.over.is_empty() {
            bail!("over budget: {}", self.over.join(", "));
        }
        Ok(())
    }
}

/// Builds the three images, measures flash and static RAM, prints the report; an error if a
/// budget is exceeded.
pub fn run(profile: Option<&Path>) -> Result<()> {
    let stm32 = firmware::build_board(Board::Stm32, profile)?;
    let stm32_sizes = image::sizes(&std::fs::read(&stm32.elf)?)?;
    let usb = firmware::build_board(Board::Stm32Usb, profile)?;
    let usb_sizes = image::sizes(&std::fs::read(&usb.elf)?)?;

    let out = paths::board_out(Board::Qemu.name());
    let sc = proof_script::standard();
    let files = sc.write(&out)?;
    let qemu_img = firmware::build(Board::Qemu, profile, Some(&files))?;
    let qemu_sizes = image::sizes(&std::fs::read(&qemu_img.elf)?)?;
    let replay =
        std::fs::metadata(&files.replay)?.len() + std::fs::metadata(&files.injections)?.len();

    let mut report = Report::default();
    println!("firmware size report");
    println!("stm32 (STM32F407, profile {}):", stm32.profile.display());
    report.check("flash", stm32_sizes.flash, STM32_FLASH_BUDGET);
    report.check(
        "static RAM (.data+.bss+.uninit)",
        stm32_sizes.static_ram,
        STATIC_RAM_BUDGET,
    );
    println!(
        "stm32-usb (STM32F407 with USB CDC telemetry, profile {}):",
        usb.profile.display()
    );
    report.check("flash", usb_sizes.flash, FLASH_BUDGET);
    println!(
        "  {:<40} {:>8} B (the USB stack, the link and its queues)",
        "USB telemetry adds to flash",
        usb_sizes.flash.saturating_sub(stm32_sizes.flash)
    );
    report.check(
        "static RAM (.data+.bss+.uninit)",
        usb_sizes.static_ram,
        STATIC_RAM_BUDGET,
    );
    println!("qemu (mps2-an386, profile {}):", qemu_img.profile.display());
    report.check(
        &format!("flash without the {replay} B replay"),
        qemu_sizes.flash.saturating_sub(replay),
        QEMU_FLASH_BUDGET,
    );
    println!(
        "  {:<40} {:>8} B",
        "flash with the replay", qemu_sizes.flash
    );
    report.check(
        "static RAM (.data+.bss+.uninit)",
        qemu_sizes.static_ram,
        STATIC_RAM_BUDGET,
    );
    println!("  (the stack is measured and checked by `cargo xtask qemu`, on the proof's run)");
    report.finish()
}

/// Checks the stack high-water marks of a run of the QEMU image (stack painting) against the
/// budgets; an error if one is exceeded.
pub fn check_stack(run: &qemu::QemuRun) -> Result<()> {
    let mut report = Report::default();
    println!("stack of the QEMU image (painted, this run):");
    report.check(
        "max stack running",
        u64::from(run.stack_bytes),
        STACK_BUDGET,
    );
    report.check(
        "max stack at boot",
        u64::from(run.boot_stack_bytes),
        BOOT_STACK_BUDGET,
    );
    report.finish()
}
