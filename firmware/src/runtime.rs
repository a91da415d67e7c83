//! The 1 kHz task: acquire, step, command, supervise.
//!
//! The task is the SysTick exception, reloaded every 1 ms of the core clock. The whole tick runs
//! in the handler; `main` only idles (`wfi`). Keeping one interrupt and no other work makes the
//! tick's timing depend on nothing but the tick itself, and lets the overrun test be exact: the
//! SysTick exception is pending again at the end of a tick exactly when the next tick was due.

use crate::board::{Acquired, Board, TickReport};
use crate::overrun::OverrunSupervisor;
use core::cell::RefCell;
use cortex_m::interrupt::Mutex;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{SCB, SYST};
use exo_control::Controller;

/// The tick rate, Hz.
pub const TICK_HZ: u32 = 1000;

/// Everything the control task owns.
#[derive(Debug)]
pub struct App<B: Board> {
    board: B,
    controller: Controller,
    supervisor: OverrunSupervisor,
    /// Ticks run since start.
    ticks: u64,
    /// SysTick reload value (counts per tick minus one).
    reload: u32,
    /// Stack high-water mark of the boot, bytes.
    boot_stack: u32,
}

/// The application, owned by the SysTick handler once `main` has put it here. Borrowed in place
/// each tick (never moved out), so the ~3 KB controller is not copied onto the handler's stack.
static APP: Mutex<RefCell<Option<App<crate::board::Active>>>> = Mutex::new(RefCell::new(None));

/// Hands the application to the control task (before [`run`] starts it).
pub fn install(board: crate::board::Active, controller: Controller) {
    let reload = <crate::board::Active as Board>::CORE_CLOCK_HZ / TICK_HZ - 1;
    cortex_m::interrupt::free(|cs| {
        *APP.borrow(cs).borrow_mut() = Some(App {
            board,
            controller,
            supervisor: OverrunSupervisor::new(),
            ticks: 0,
            reload,
            boot_stack: 0,
        });
    });
}

/// Starts the 1 kHz task and idles; never returns. `boot_stack` is the stack the boot used
/// (reported at the end of a QEMU run).
pub fn run(mut syst: SYST, boot_stack: u32) -> ! {
    let reload = <crate::board::Active as Board>::CORE_CLOCK_HZ / TICK_HZ - 1;
    cortex_m::interrupt::free(|cs| {
        if let Some(app) = APP.borrow(cs).borrow_mut().as_mut() {
            app.boot_stack = boot_stack;
        }
    });
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(reload);
    syst.clear_current();
    syst.enable_interrupt();
    syst.enable_counter();
    loop {
        <crate::board::Active as Board>::idle();
        cortex_m::asm::wfi();
    }
}

/// Body of the SysTick handler: one tick. The critical section costs a `cpsid`/`cpsie` pair;
/// SysTick is the only interrupt, and NMI/HardFault are not masked by it.
pub fn run_tick() {
    cortex_m::interrupt::free(|cs| {
        if let Some(app) = APP.borrow(cs).borrow_mut().as_mut() {
            app.tick();
        }
    });
}

impl<B: Board> App<B> {
    /// One tick. Nothing here formats text: logs are the board's business, off the tick path.
    fn tick(&mut self) {
        let frame = match self.board.acquire(self.ticks) {
            Acquired::Frame(f) => Some(f),
            Acquired::Missing => None,
            Acquired::End => {
                // The sensor source has ended (the QEMU replay): report and stop.
                let report = TickReport {
                    ticks: self.ticks,
                    overruns: self.supervisor.total,
                    boot_stack: self.boot_stack,
                };
                self.board.finish(&report)
            }
        };
        let before = SYST::get_current();
        let mut torque = match &frame {
            Some(f) => self.controller.step(f),
            None => self.controller.stale_tick(),
        };
        let after = SYST::get_current();
        self.supervisor.apply(&mut torque);
        self.board.command(&torque);
        let cost = elapsed_counts(before, after, self.reload);
        self.board
            .record(&torque, self.controller.diagnostics(), cost);
        self.board.injection_point(self.ticks);
        self.board.feed_watchdog();
        self.supervisor.end_tick(SCB::is_pendst_pending());
        self.ticks = self.ticks.wrapping_add(1);
    }
}

/// SysTick counts elapsed from `before` to `after` (it counts down and wraps at `reload`).
fn elapsed_counts(before: u32, after: u32, reload: u32) -> u32 {
    if after <= before {
        before - after
    } else {
        before + (reload + 1 - after)
    }
}
