//! QEMU board: `qemu-system-arm -machine mps2-an386 -cpu cortex-m4` (Cortex-M4F, FPU on).
//!
//! - Sensors replay the script of raw [`SensorFrame`] bytes embedded at build time
//!   (`EXO_REPLAY`), one frame per tick, planted `seq` anomalies included, with the injections
//!   of `EXO_INJECTIONS` acted out; the run ends with the script.
//! - Actuators write each [`TorqueFrame`] (48 bytes) to `torques.bin` in QEMU's working
//!   directory through semihosting; the [`DiagnosticsFrame`] of each tick goes to
//!   `diagnostics.bin` and the cost of `step` (SysTick counts, little-endian `u32`) to
//!   `cost.bin`. At boot the image writes its configuration, re-encoded with postcard, to
//!   `config.bin`, so the host can check the image runs the very same `Config`.
//! - The watchdog is the AN386's CMSDK APB watchdog at `0x4000_8000`: its first expiry raises
//!   NMI (handled in `main.rs`: zero torque, report, exit with failure), a second one resets.
//! - The core clock (and so SysTick) is the AN386's 25 MHz. With `-icount shift=0` QEMU's
//!   virtual clock advances 1 ns per instruction, so one SysTick count is 40 instructions;
//!   [`calibrate`] measures that ratio at boot with a loop of known length.

use super::{
    Board, HaltReason, MotorDrivers, SensorInput, StepTimer, Telemetry, TickReport, TorqueOutput,
    Watchdog,
};
use core::sync::atomic::{AtomicUsize, Ordering};
use cortex_m::peripheral::SYST;
use cortex_m_semihosting::{debug, hprintln, nr};
use exo_control::Config;
use exo_frames::{DiagnosticsFrame, IntoBytes, JOINTS, JointMode, TorqueFrame};
use exo_runtime::Acquired;
use exo_runtime::replay_script::{FrameCursor, Injection, InjectionCursor};

/// The replayed sensor sequence (whole frames: `build.rs` checks the length).
static REPLAY: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/replay.bin"));
/// The faults to inject, in `exo_runtime::replay_script`'s format (`build.rs` checks it).
static INJECTIONS: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/injections.bin"));

/// Loops burnt at an overrun event: 1.5 M instructions, 1.5 ms at `-icount shift=0`.
const OVERRUN_BURN_LOOPS: u32 = 750_000;

/// A fault provoked on purpose, chosen on QEMU's command line
/// (`-semihosting-config …,arg=fault=hang@N`, `hardfault@N` or `panic@N`), to prove the
/// watchdog and the fault and panic handlers under QEMU with the very image of the main proof.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TestFault {
    /// Spin with the tick never ending: the watchdog must fire.
    Hang(u64),
    /// Execute a permanently undefined instruction: HardFault.
    HardFault(u64),
    /// Panic.
    Panic(u64),
}

/// Semihosting file of the torque frames; kept where the fault handlers can reach it.
static TORQUE_FD: AtomicUsize = AtomicUsize::new(usize::MAX);

/// CMSDK APB watchdog registers (ARM DDI 0479, §4.5).
mod wdog {
    pub const BASE: usize = 0x4000_8000;
    pub const LOAD: usize = BASE;
    pub const CONTROL: usize = BASE + 0x008;
    pub const INTCLR: usize = BASE + 0x00C;
    pub const LOCK: usize = BASE + 0xC00;
    pub const UNLOCK_KEY: u32 = 0x1ACC_E551;
    /// INTEN | RESEN: interrupt on the first expiry, reset on the second.
    pub const INTEN_RESEN: u32 = 0b11;
}

/// Watchdog period: 5 ticks of the 25 MHz watchdog clock.
const WATCHDOG_COUNTS: u32 = 25_000_000 / 1000 * 5;

/// The QEMU mps2-an386 board.
#[derive(Debug)]
pub struct QemuBoard {
    /// The replay.
    frames: FrameCursor<'static>,
    /// The injections.
    injections: InjectionCursor<'static>,
    /// The fault to provoke, if any.
    test_fault: Option<TestFault>,
    diagnostics_fd: Option<usize>,
    cost_fd: Option<usize>,
}

/// Opens (creating or truncating) a host file for binary writing; `name` ends in a NUL.
fn open_write(name: &[u8]) -> Option<usize> {
    // SAFETY: semihosting OPEN reads `name.len() - 1` bytes at `name`, a live NUL-terminated
    // slice; QEMU's semihosting implements the call.
    let fd = unsafe {
        cortex_m_semihosting::syscall!(
            OPEN,
            name.as_ptr(),
            nr::open::W_TRUNC_BINARY,
            name.len() - 1
        )
    };
    (fd as isize >= 0).then_some(fd)
}

/// Writes all of `bytes` to a semihosting file.
fn write_all(fd: usize, bytes: &[u8]) {
    // SAFETY: semihosting WRITE reads `bytes.len()` bytes at `bytes.as_ptr()`, a live slice.
    // It returns the count NOT written; QEMU writes host files whole, so one call suffices.
    unsafe {
        cortex_m_semihosting::syscall!(WRITE, fd, bytes.as_ptr(), bytes.len());
    }
}

/// Writes a 32-bit word to a memory-mapped register.
fn reg_write(addr: usize, value: u32) {
    // SAFETY: `addr` is one of the CMSDK watchdog registers of the AN386 memory map, owned by
    // this board; a volatile store has no effect on Rust-visible memory.
    unsafe { core::ptr::write_volatile(addr as *mut u32, value) }
}

/// A loop of exactly `2 * n` instructions (`subs`, `bne`).
#[inline(always)]
fn spin(n: u32) {
    // SAFETY: pure register arithmetic and a local branch; touches no memory and no stack.
    unsafe {
        core::arch::asm!("1:", "subs {0}, #1", "bne 1b", inout(reg) n => _, options(nomem, nostack));
    }
}

/// SysTick counts for `spin(n)`, with the counter free-running from the 0xFF_FFFF reload.
fn measure_spin(syst: &mut SYST, n: u32) -> u32 {
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    syst.enable_counter();
    let before = SYST::get_current();
    spin(n);
    let after = SYST::get_current();
    syst.disable_counter();
    before.wrapping_sub(after) & 0x00FF_FFFF
}

/// Measures SysTick counts for two loops whose lengths differ by exactly 20,000 instructions:
/// the difference of the counts gives instructions per count, independent of call overhead.
fn calibrate(syst: &mut SYST) -> (u32, u32) {
    syst.set_clock_source(cortex_m::peripheral::syst::SystClkSource::Core);
    (measure_spin(syst, 10_000), measure_spin(syst, 20_000))
}

/// Reads the command line QEMU passes through semihosting into `buf`; empty if none.
fn command_line(buf: &mut [u8]) -> &[u8] {
    let mut block = [buf.as_mut_ptr() as usize, buf.len()];
    // SAFETY: GET_CMDLINE writes at most `block[1]` bytes at `block[0]` (our live buffer) and
    // stores the length written in `block[1]`; `block` lives across the call.
    let r = unsafe { cortex_m_semihosting::syscall1(nr::GET_CMDLINE, block.as_mut_ptr() as usize) };
    let len = if r == 0 { block[1].min(buf.len()) } else { 0 };
    &buf[..len]
}

/// Finds `fault=hang@N`, `fault=hardfault@N` or `fault=panic@N` among the command line's words.
fn parse_test_fault(cmdline: &[u8]) -> Option<TestFault> {
    cmdline.split(|b| *b == b' ').find_map(|word| {
        let rest = word.strip_prefix(b"fault=")?;
        let at = rest.iter().position(|b| *b == b'@')?;
        let mut n: u64 = 0;
        for d in &rest[at + 1..] {
            if !d.is_ascii_digit() {
                return None;
            }
            n = n.checked_mul(10)?.checked_add(u64::from(d - b'0'))?;
        }
        match &rest[..at] {
            b"hang" => Some(TestFault::Hang(n)),
            b"hardfault" => Some(TestFault::HardFault(n)),
            b"panic" => Some(TestFault::Panic(n)),
            _ => None,
        }
    })
}

impl SensorInput for QemuBoard {
    fn acquire(&mut self, tick: u64) -> Acquired {
        let Some(frame) = self.frames.next_frame() else {
            return Acquired::End;
        };
        if self.injections.take(tick, Injection::Missing) {
            return Acquired::Missing;
        }
        Acquired::Frame(frame)
    }
}

impl StepTimer for QemuBoard {
    fn start(&mut self) -> u32 {
        SYST::get_current()
    }
    fn stop(&mut self, start: u32) -> u32 {
        super::systick_elapsed(start, super::tick_reload(Self::CORE_CLOCK_HZ))
    }
}

impl TorqueOutput for QemuBoard {
    fn command(&mut self, frame: &TorqueFrame) {
        let fd = TORQUE_FD.load(Ordering::Relaxed);
        if fd != usize::MAX {
            write_all(fd, frame.as_bytes());
        }
    }
}

impl MotorDrivers for QemuBoard {
    fn emergency_zero_torque() {
        // The "motors" are the torque file: the last frame in it is a zero, all-safe frame
        // with a zero seq, which the host comparison reports as a difference.
        let frame = TorqueFrame {
            torque: [0.0; JOINTS],
            mode: [JointMode::Safe.code(); JOINTS],
            ..TorqueFrame::default()
        };
        let fd = TORQUE_FD.load(Ordering::Relaxed);
        if fd != usize::MAX {
            write_all(fd, frame.as_bytes());
        }
    }
}

impl Watchdog for QemuBoard {
    fn feed_watchdog(&mut self) {
        // Writing INTCLR clears the interrupt and reloads the counter; the registers ignore
        // writes while locked, so unlock around it (the lock guards against stray writes).
        reg_write(wdog::LOCK, wdog::UNLOCK_KEY);
        reg_write(wdog::INTCLR, 1);
        reg_write(wdog::LOCK, 0);
    }
}

impl Telemetry for QemuBoard {
    fn record(&mut self, _torque: &TorqueFrame, diagnostics: &DiagnosticsFrame, step_counts: u32) {
        if let Some(fd) = self.diagnostics_fd {
            write_all(fd, diagnostics.as_bytes());
        }
        if let Some(fd) = self.cost_fd {
            write_all(fd, &step_counts.to_le_bytes());
        }
    }
}

impl Board for QemuBoard {
    const CORE_CLOCK_HZ: u32 = 25_000_000;

    fn init() -> Self {
        if let Some(fd) = open_write(b"torques.bin\0") {
            TORQUE_FD.store(fd, Ordering::Relaxed);
        }
        reg_write(wdog::LOCK, wdog::UNLOCK_KEY);
        reg_write(wdog::LOAD, WATCHDOG_COUNTS);
        reg_write(wdog::CONTROL, wdog::INTEN_RESEN);
        reg_write(wdog::LOCK, 0);
        let mut buf = [0u8; 128];
        let test_fault = parse_test_fault(command_line(&mut buf));
        Self {
            frames: FrameCursor::new(REPLAY),
            injections: InjectionCursor::new(INJECTIONS),
            test_fault,
            diagnostics_fd: open_write(b"diagnostics.bin\0"),
            cost_fd: open_write(b"cost.bin\0"),
        }
    }

    fn boot_report(&mut self, config: &Config, syst: &mut SYST) {
        // Exactly the embedded length: a re-encoding of another length is itself a mismatch.
        let mut buf = [0u8; crate::embedded_config::CONFIG_LEN];
        match postcard::to_slice(config, &mut buf) {
            Ok(bytes) => {
                if let Some(fd) = open_write(b"config.bin\0") {
                    write_all(fd, bytes);
                }
            }
            Err(_) => self.fail(HaltReason::Config),
        }
        let (short, long) = calibrate(syst);
        hprintln!(
            "exo-fw boot board=mps2-an386 frames={} config_bytes={} calib_10k={} calib_20k={} \
             controller_bytes={} test_fault={:?}",
            FrameCursor::new(REPLAY).len(),
            crate::embedded_config::CONFIG_BYTES.len(),
            short,
            long,
            core::mem::size_of::<exo_control::Controller>(),
            self.test_fault
        );
    }

    fn idle() {}

    fn injection_point(&mut self, tick: u64) {
        if self.injections.take(tick, Injection::Overrun) {
            spin(OVERRUN_BURN_LOOPS);
        }
        match self.test_fault {
            Some(TestFault::Hang(at)) if at == tick => loop {
                // Never finish the tick and never feed the watchdog: its NMI must come.
                cortex_m::asm::nop();
            },
            Some(TestFault::HardFault(at)) if at == tick => cortex_m::asm::udf(),
            Some(TestFault::Panic(at)) if at == tick => panic!("test panic"),
            _ => {}
        }
    }

    fn finish(&mut self, report: &TickReport) -> ! {
        hprintln!(
            "exo-fw done ticks={} overruns={} stack_bytes={} boot_stack_bytes={}",
            report.ticks,
            report.overruns,
            crate::stack::high_water_mark(),
            report.boot_stack
        );
        debug::exit(debug::EXIT_SUCCESS);
        loop {
            cortex_m::asm::wfi();
        }
    }

    fn panic_report(info: &core::panic::PanicInfo) {
        // The location only: formatting the message could pull in float formatting (~20 KiB).
        if let Some(l) = info.location() {
            hprintln!("exo-fw panic at {}:{}", l.file(), l.line());
        }
    }

    fn halt(reason: HaltReason) -> ! {
        hprintln!("exo-fw halt reason={}", reason.name());
        debug::exit(debug::EXIT_FAILURE);
        loop {
            cortex_m::asm::wfi();
        }
    }
}
