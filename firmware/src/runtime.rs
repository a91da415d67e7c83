//! The 1 kHz task: acquire, step, command, supervise.
//!
//! The task is the SysTick exception, reloaded every 1 ms of the core clock. The whole tick runs
//! in the handler; `main` only idles (`wfi`). Keeping one interrupt and no other work makes the
//! tick's timing depend on nothing but the tick itself, and lets the overrun test be exact: the
//! SysTick exception is pending again at the end of a tick exactly when the next tick was due.

use crate::board::{Board, TickReport};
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
}

/// Hands the application from `main` to the SysTick handler, once.
static HANDOFF: Mutex<RefCell<Option<App<crate::board::Active>>>> = Mutex::new(RefCell::new(None));

/// Starts the 1 kHz task and idles; never returns.
pub fn start(mut syst: SYST, board: crate::board::Active, controller: Controller) -> ! {
    let reload = <crate::board::Active as Board>::CORE_CLOCK_HZ / TICK_HZ - 1;
    let app = App {
        board,
        controller,
        supervisor: OverrunSupervisor::new(),
        ticks: 0,
        reload,
    };
    cortex_m::interrupt::free(|cs| HANDOFF.borrow(cs).replace(Some(app)));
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

/// Body of the SysTick handler: takes the application on the first tick, then runs one tick.
pub fn run_tick(slot: &mut Option<App<crate::board::Active>>) {
    if slot.is_none() {
        *slot = cortex_m::interrupt::free(|cs| HANDOFF.borrow(cs).take());
    }
    if let Some(app) = slot.as_mut() {
        app.tick();
    }
}

impl<B: Board> App<B> {
    /// One tick. Nothing here formats text: logs are the board's business, off the tick path.
    fn tick(&mut self) {
        let Some(frame) = self.board.acquire(self.ticks) else {
            // The sensor source has ended (the QEMU replay): report and stop.
            let report = TickReport {
                ticks: self.ticks,
                overruns: self.supervisor.total,
            };
            self.board.finish(&report)
        };
        let before = SYST::get_current();
        let mut torque = self.controller.step(&frame);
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
