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
//! - UART0 (CMSDK APB UART, [`super::cmsdk_uart`]) carries the exo link (`exo-link`):
//!   telemetry out (sensor, torque, diagnostics frames every `telemetry=N`-th tick, events),
//!   host messages in, through interrupts below the tick's priority ([`crate::telemetry`]).
//! - `mode=pil` on the semihosting command line: processor-in-the-loop. The image announces
//!   itself (`Hello`), takes the subject profile from the host (`Profile`, echoed back
//!   re-encoded), then ticks once per sensor frame received (the receive interrupt pends the
//!   SysTick exception; the SysTick timer itself does not interrupt), answering each with its
//!   torque and diagnostics frames, until the host sends `Stop`. No watchdog in this mode: the
//!   pace is the host's, not the image's.
//! - The core clock (and so SysTick) is the AN386's 25 MHz. With `-icount shift=0` QEMU's
//!   virtual clock advances 1 ns per instruction, so one SysTick count is 40 instructions;
//!   [`calibrate`] measures that ratio at boot with a loop of known length.

use super::cmsdk_uart as uart;
use super::{
    Board, HaltReason, MotorDrivers, SensorInput, Telemetry, TickReport, TorqueOutput, Watchdog,
};
use crate::cell::{HandlerCell, TakeOnce};
use crate::telemetry::{self, Receiver, Record, Sender, SensorFrames, Transmitter};
use core::sync::atomic::{AtomicBool, AtomicU32, AtomicUsize, Ordering};
use cortex_m::peripheral::NVIC;
use cortex_m::peripheral::SYST;
use cortex_m_semihosting::{debug, hprintln, nr};
use exo_control::Config;
use exo_frames::{DiagnosticsFrame, IntoBytes, JOINTS, JointMode, SensorFrame, TorqueFrame};
use exo_link::message::{Hello, board, pacing};
use exo_link::{Decoder, Message, MessageType};
use exo_runtime::Acquired;
use exo_runtime::replay_script::{FrameCursor, Injection, InjectionCursor};

/// Bytes placed at the alignment of the frames they hold.
#[repr(C, align(8))]
struct FrameAligned<B: ?Sized>(B);

/// The replayed sensor sequence (whole frames: `build.rs` checks the length), 8-byte aligned
/// as a [`SensorFrame`] is, so that reading one (88 bytes, a multiple of 8) is a word copy:
/// `include_bytes!` alone gives byte alignment, and the unaligned copy took ≈ 380
/// instructions a tick, a tenth of the whole tick without telemetry, which a board reading its
/// sensors never pays.
static REPLAY: &[u8] = {
    static BYTES: &FrameAligned<[u8]> =
        &FrameAligned(*include_bytes!(concat!(env!("OUT_DIR"), "/replay.bin")));
    &BYTES.0
};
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
    /// Recurse until the stack overflows: the MPU guard must stop it.
    Overflow(u64),
}

/// Semihosting file of the torque frames; kept where the fault handlers can reach it.
static TORQUE_FD: AtomicUsize = AtomicUsize::new(usize::MAX);
/// Processor-in-the-loop mode (`mode=pil`).
static PIL: AtomicBool = AtomicBool::new(false);
/// Ticks run (for the end-of-run report of a processor-in-the-loop run, ended from `idle`).
static TICKS: AtomicU32 = AtomicU32::new(0);
/// Overruns counted, for the same report.
static OVERRUNS: AtomicU32 = AtomicU32::new(0);
/// The link's transmitter, owned by the UART0 transmit interrupt.
static TRANSMITTER: HandlerCell<Transmitter> = HandlerCell::new();
/// The link's receiver, owned by the UART0 receive interrupt.
static RECEIVER: HandlerCell<Receiver> = HandlerCell::new();
/// Priority of the link's interrupts: below the tick (SysTick at 0, the highest), so the tick
/// preempts them and they never delay it.
const LINK_PRIORITY: u8 = 0x80;

/// The AN386's 32 external interrupts: UART0 receive (0) and transmit (1); the rest unused.
#[unsafe(link_section = ".vector_table.interrupts")]
#[unsafe(no_mangle)]
static __INTERRUPTS: [unsafe extern "C" fn(); 32] = {
    let mut v: [unsafe extern "C" fn(); 32] = [DefaultHandler; 32];
    v[0] = UART0RX;
    v[1] = UART0TX;
    v
};

unsafe extern "C" {
    /// cortex-m-rt's handler of unexpected interrupts.
    fn DefaultHandler();
}

/// UART0 receive: bytes into the link's decoder; a complete sensor frame pends the tick
/// (processor-in-the-loop).
#[allow(non_snake_case)] // the vector's name
extern "C" fn UART0RX() {
    // Clear first, then drain: a byte arriving after the last read raises it again.
    uart::clear_rx();
    // SAFETY: this handler owns RECEIVER (installed before its interrupt was enabled).
    unsafe {
        RECEIVER.with(|rx| {
            while let Some(b) = uart::try_read() {
                if rx.push(b) == telemetry::Received::Sensor && PIL.load(Ordering::Relaxed) {
                    cortex_m::peripheral::SCB::set_pendst();
                }
            }
        });
    }
    // The transmitter may have replies to send.
    NVIC::pend(uart::Irq::Tx);
}

/// UART0 transmit: the next bytes of the queued records, while the UART takes them.
#[allow(non_snake_case)] // the vector's name
extern "C" fn UART0TX() {
    uart::clear_tx();
    // SAFETY: this handler owns TRANSMITTER (installed before its interrupt was enabled).
    unsafe {
        TRANSMITTER.with(|tx| {
            while !uart::tx_full() {
                match tx.next_byte() {
                    Some(b) => {
                        let _ = uart::try_write(b);
                    }
                    None => break,
                }
            }
        });
    }
}

/// Writes a message with the polled UART (boot, before the interrupts are on).
fn send_polled(msg: &Message<'_>, link_seq: u16, buf: &mut [u8]) {
    if let Ok(n) = msg.encode(link_seq, buf) {
        for b in &buf[..n] {
            uart::write_blocking(*b);
        }
    }
}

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
pub struct QemuBoard {
    /// The replay.
    replay: FrameCursor<'static>,
    /// The injections.
    injections: InjectionCursor<'static>,
    /// The fault to provoke, if any.
    test_fault: Option<TestFault>,
    diagnostics_fd: Option<usize>,
    cost_fd: Option<usize>,
    latency_fd: Option<usize>,
    /// The tick's end of the link's transmit queue.
    telemetry: Option<Sender>,
    /// Received sensor frames (processor-in-the-loop).
    frames: Option<SensorFrames>,
    /// SysTick counts from the tick's due time to its start (timer pacing).
    entry_latency: u32,
    /// This tick's sensor frame, for telemetry.
    last_sensor: Option<SensorFrame>,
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

/// Uses 256 bytes of stack per level, `depth` levels deep: a stack overflow on purpose.
#[inline(never)]
fn recurse(depth: u32) -> u32 {
    let mut frame = [0u8; 256];
    frame[0] = depth as u8;
    let frame = core::hint::black_box(frame);
    if depth == 0 {
        return u32::from(frame[0]);
    }
    recurse(depth - 1).wrapping_add(u32::from(frame[255]))
}

/// True if `word` is one of the command line's words.
fn has_word(cmdline: &[u8], word: &[u8]) -> bool {
    cmdline.split(|b| *b == b' ').any(|w| w == word)
}

/// The decimal number after `prefix` in one of the command line's words.
fn parse_number(cmdline: &[u8], prefix: &[u8]) -> Option<u64> {
    cmdline.split(|b| *b == b' ').find_map(|w| {
        let digits = w.strip_prefix(prefix)?;
        let mut n: u64 = 0;
        for d in digits {
            if !d.is_ascii_digit() {
                return None;
            }
            n = n.checked_mul(10)?.checked_add(u64::from(d - b'0'))?;
        }
        (!digits.is_empty()).then_some(n)
    })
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
            b"overflow" => Some(TestFault::Overflow(n)),
            _ => None,
        }
    })
}

impl core::fmt::Debug for QemuBoard {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("QemuBoard")
            .field("test_fault", &self.test_fault)
            .finish_non_exhaustive()
    }
}

impl SensorInput for QemuBoard {
    fn acquire(&mut self, tick: u64) -> Acquired {
        if PIL.load(Ordering::Relaxed) {
            // Ticks run only when a frame arrived; a tick without one is a stale tick.
            return match self.frames.as_mut().and_then(|q| q.dequeue()) {
                Some(f) => Acquired::Frame(f),
                None => Acquired::Missing,
            };
        }
        let Some(frame) = self.replay.next_frame() else {
            return Acquired::End;
        };
        if self.injections.take(tick, Injection::Missing) {
            self.last_sensor = None;
            return Acquired::Missing;
        }
        self.last_sensor = Some(frame);
        Acquired::Frame(frame)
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
    fn record(&mut self, torque: &TorqueFrame, diagnostics: &DiagnosticsFrame, step_counts: u32) {
        if let Some(fd) = self.diagnostics_fd {
            write_all(fd, diagnostics.as_bytes());
        }
        if let Some(fd) = self.cost_fd {
            write_all(fd, &step_counts.to_le_bytes());
        }
        if let Some(fd) = self.latency_fd {
            write_all(fd, &self.entry_latency.to_le_bytes());
        }
        TICKS.fetch_add(1, Ordering::Relaxed);
        if torque.faults & exo_frames::Fault::Overrun.bit() != 0 {
            OVERRUNS.fetch_add(1, Ordering::Relaxed);
        }
        let every = telemetry::DECIMATION.load(Ordering::Relaxed);
        if let Some(tx) = self.telemetry.as_mut()
            && every > 0
            && diagnostics.tick.is_multiple_of(u64::from(every))
        {
            // A board's telemetry carries its sensor frames; under processor-in-the-loop the
            // host sent them.
            if let Some(sensor) = self
                .last_sensor
                .take()
                .filter(|_| !PIL.load(Ordering::Relaxed))
            {
                tx.send(Record::Sensor(sensor));
            }
            tx.send(Record::Torque(*torque));
            tx.send(Record::Diagnostics(*diagnostics));
            NVIC::pend(uart::Irq::Tx);
        }
    }
}

impl Board for QemuBoard {
    const CORE_CLOCK_HZ: u32 = 25_000_000;

    fn init() -> Self {
        if let Some(fd) = open_write(b"torques.bin\0") {
            TORQUE_FD.store(fd, Ordering::Relaxed);
        }
        let mut buf = [0u8; 128];
        let cmdline = command_line(&mut buf);
        let test_fault = parse_test_fault(cmdline);
        let pil = has_word(cmdline, b"mode=pil");
        if !pil {
            reg_write(wdog::LOCK, wdog::UNLOCK_KEY);
            reg_write(wdog::LOAD, WATCHDOG_COUNTS);
            reg_write(wdog::CONTROL, wdog::INTEN_RESEN);
            reg_write(wdog::LOCK, 0);
        }
        PIL.store(pil, Ordering::Relaxed);
        if let Some(n) = parse_number(cmdline, b"telemetry=") {
            telemetry::DECIMATION.store(n as u32, Ordering::Relaxed);
        }
        uart::init();
        uart::init_doorbell();
        let (telemetry, frames) = match telemetry::split() {
            Some((sender, transmitter, receiver, frames)) => {
                TRANSMITTER.install(transmitter);
                RECEIVER.install(receiver);
                (Some(sender), Some(frames))
            }
            None => (None, None),
        };
        Self {
            replay: FrameCursor::new(REPLAY),
            injections: InjectionCursor::new(INJECTIONS),
            test_fault,
            diagnostics_fd: open_write(b"diagnostics.bin\0"),
            cost_fd: open_write(b"cost.bin\0"),
            latency_fd: (!pil).then(|| open_write(b"latency.bin\0")).flatten(),
            telemetry,
            frames,
            entry_latency: 0,
            last_sensor: None,
        }
    }

    fn receive_profile(&mut self) -> Option<&'static [u8]> {
        if !PIL.load(Ordering::Relaxed) {
            return None;
        }
        let mut wire = [0u8; 32];
        let hello = Hello {
            board: board::QEMU_AN386,
            pacing: pacing::FRAME,
            decimation: telemetry::DECIMATION.load(Ordering::Relaxed) as u16,
            core_clock_hz: Self::CORE_CLOCK_HZ,
        };
        send_polled(&Message::Hello(hello), 0, &mut wire);
        // Polled: the link's interrupts start with the tick. The profile is the first message;
        // anything else before it is skipped (and counted by the decoder).
        static DECODER: TakeOnce<Decoder<{ exo_link::MAX_ENCODED }>> =
            TakeOnce::new(Decoder::new());
        let decoder: &'static mut Decoder<{ exo_link::MAX_ENCODED }> = DECODER.take()?;
        loop {
            let Some(b) = uart::try_read() else {
                continue;
            };
            if decoder
                .push(b)
                .is_some_and(|f| f.msg_type == MessageType::Profile.code())
            {
                break;
            }
        }
        let decoder: &'static Decoder<{ exo_link::MAX_ENCODED }> = decoder;
        decoder.last_frame().map(|f| f.payload)
    }

    #[inline(never)] // its buffers and calibration off the frame that holds the board
    fn boot_report(&mut self, config: &Config, syst: &mut SYST) {
        // A static, not a local: the boot's stack stays small. The profile stays there: the
        // receive handler reports it on request.
        static ENCODED: TakeOnce<[u8; exo_link::MAX_PAYLOAD]> =
            TakeOnce::new([0; exo_link::MAX_PAYLOAD]);
        let Some(buf) = ENCODED.take() else {
            self.fail(HaltReason::Config)
        };
        let bytes: &'static [u8] = match postcard::to_slice(config, buf) {
            Ok(bytes) => bytes,
            Err(_) => self.fail(HaltReason::Config),
        };
        // SAFETY: the receive interrupt, RECEIVER's owner, is not enabled yet (boot).
        unsafe {
            RECEIVER.with(|rx| rx.set_profile(bytes));
        }
        if PIL.load(Ordering::Relaxed) {
            // The profile the image runs, re-encoded from its decoded copy: the host compares it
            // with what it sent, bit for bit. Encoded in the transmitter's buffer, free at boot.
            // SAFETY: the transmit interrupt, TRANSMITTER's owner, is not enabled yet (boot).
            unsafe {
                TRANSMITTER
                    .with(|tx| tx.send_polled(&Message::Profile(bytes), 1, uart::write_blocking));
            }
        } else if let Some(fd) = open_write(b"config.bin\0") {
            write_all(fd, bytes);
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

    fn frame_paced() -> bool {
        PIL.load(Ordering::Relaxed)
    }

    fn start_link() {
        let nvic_priority = |irq| {
            // SAFETY: changing a priority can break priority-based critical sections; none
            // exist for these two interrupts, which are not enabled yet.
            unsafe {
                let mut p = cortex_m::Peripherals::steal();
                p.NVIC.set_priority(irq, LINK_PRIORITY);
                NVIC::unmask(irq);
            }
        };
        nvic_priority(uart::Irq::Rx);
        nvic_priority(uart::Irq::Tx);
        uart::enable_interrupts();
        // A byte that arrived before the interrupt was on raised nothing: drain it now.
        NVIC::pend(uart::Irq::Rx);
    }

    fn params_ack(&mut self, ack: exo_link::message::ParamsAck) {
        if let Some(tx) = self.telemetry.as_mut() {
            tx.params_ack(ack);
            NVIC::pend(uart::Irq::Tx);
        }
    }

    fn tick_entry(&mut self) {
        // The tick is due when SysTick counts down to 0; it then reloads and counts on down
        // from `reload`. The counts since the zero are the tick's start latency.
        let reload = super::tick_reload(Self::CORE_CLOCK_HZ);
        self.entry_latency = match SYST::get_current() {
            0 => 0,
            now => reload + 1 - now.min(reload),
        };
    }

    fn idle() {
        if telemetry::STOP.load(Ordering::Acquire) {
            hprintln!(
                "exo-fw done ticks={} overruns={} stack_bytes={} boot_stack_bytes=0",
                TICKS.load(Ordering::Relaxed),
                OVERRUNS.load(Ordering::Relaxed),
                crate::stack::high_water_mark(),
            );
            debug::exit(debug::EXIT_SUCCESS);
        }
    }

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
            Some(TestFault::Overflow(at)) if at == tick => {
                core::hint::black_box(recurse(u32::MAX));
            }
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
