//! The 1 kHz task: acquire, step, command, supervise.
//!
//! The task is the SysTick exception, reloaded every 1 ms of the core clock. The whole tick runs
//! in the handler; `main` only idles (`wfi`). Keeping one interrupt and no other work makes the
//! tick's timing depend on nothing but the tick itself, and lets the overrun test be exact: the
//! SysTick exception is pending again at the end of a tick exactly when the next tick was due.

use crate::board::{Board, TickReport};
use core::cell::RefCell;
use cortex_m::interrupt::Mutex;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::{SCB, SYST};
use exo_control::Controller;
use exo_runtime::{TickDriver, TickOutcome};

/// The tick rate, Hz.
pub const TICK_HZ: u32 = 1000;

/// Everything the control task owns.
#[derive(Debug)]
pub struct App<B: Board> {
    board: B,
    /// The controller, the overrun rules and the tick count (`exo_runtime`).
    driver: TickDriver,
    /// Stack high-water mark of the boot, bytes.
    boot_stack: u32,
}

/// The application, owned by the SysTick handler once `main` has put it here. Borrowed in place
/// each tick (never moved out), so the ~3 KB controller is not copied onto the handler's stack.
static APP: Mutex<RefCell<Option<App<crate::board::Active>>>> = Mutex::new(RefCell::new(None));

/// Hands the application to the control task (before [`run`] starts it).
pub fn install(board: crate::board::Active, controller: Controller) {
    cortex_m::interrupt::free(|cs| {
        *APP.borrow(cs).borrow_mut() = Some(App {
            board,
            driver: TickDriver::new(controller),
            boot_stack: 0,
        });
    });
}

/// Starts the 1 kHz task and idles; never returns. `boot_stack` is the stack the boot used
/// (reported at the end of a QEMU run).
pub fn run(mut syst: SYST, boot_stack: u32) -> ! {
    let reload = crate::board::tick_reload(<crate::board::Active as Board>::CORE_CLOCK_HZ);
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
        if self.driver.run_tick(&mut self.board) == TickOutcome::Ended {
            // The sensor source has ended (the QEMU replay): report and stop.
            let report = TickReport {
                ticks: self.driver.ticks(),
                overruns: self.driver.supervisor().total,
                boot_stack: self.boot_stack,
            };
            self.board.finish(&report)
        }
        self.board.injection_point(self.driver.ticks());
        self.board.feed_watchdog();
        self.driver.end_tick(SCB::is_pendst_pending());
    }
}
