//! The CMSDK APB UART of the AN386 (ARM DDI 0479, §4.3): UART0 at `0x4000_4000`, its receive
//! interrupt on IRQ 0 and transmit interrupt on IRQ 1. One byte of buffer each way; QEMU
//! connects it to the chardev of `-serial` and does not model the baud rate.

const BASE: usize = 0x4000_4000;
const DATA: usize = BASE;
const STATE: usize = BASE + 0x04;
const CTRL: usize = BASE + 0x08;
const INTSTATUS: usize = BASE + 0x0C;
const BAUDDIV: usize = BASE + 0x10;

const STATE_TXFULL: u32 = 1 << 0;
const STATE_RXFULL: u32 = 1 << 1;
const CTRL_TX_EN: u32 = 1 << 0;
const CTRL_RX_EN: u32 = 1 << 1;
const CTRL_TX_INTEN: u32 = 1 << 2;
const CTRL_RX_INTEN: u32 = 1 << 3;
const INT_TX: u32 = 1 << 0;
const INT_RX: u32 = 1 << 1;

/// The UART's two interrupt lines.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u16)]
pub enum Irq {
    /// Receive: a byte is waiting.
    Rx = 0,
    /// Transmit: the buffer emptied.
    Tx = 1,
}

// SAFETY: 0 and 1 are UART0's receive and transmit interrupts of the AN386 (QEMU's mps2.c),
// both below the machine's 32 external interrupts.
unsafe impl cortex_m::interrupt::InterruptNumber for Irq {
    fn number(self) -> u16 {
        self as u16
    }
}

fn read(addr: usize) -> u32 {
    // SAFETY: one of UART0's registers in the AN386 memory map, owned by this driver.
    unsafe { core::ptr::read_volatile(addr as *const u32) }
}

fn write(addr: usize, value: u32) {
    // SAFETY: as in `read`; a volatile store to a device register.
    unsafe { core::ptr::write_volatile(addr as *mut u32, value) }
}

/// Enables receive and transmit at 25 MHz / 16 (the fastest divider the UART allows), with
/// interrupts off (the polled boot handshake comes first).
pub fn init() {
    write(BAUDDIV, 16);
    write(CTRL, CTRL_TX_EN | CTRL_RX_EN);
}

/// Turns both interrupts on (after the boot handshake).
pub fn enable_interrupts() {
    write(
        CTRL,
        CTRL_TX_EN | CTRL_RX_EN | CTRL_TX_INTEN | CTRL_RX_INTEN,
    );
}

/// Writes a byte, waiting for room (boot and halt paths only).
pub fn write_blocking(byte: u8) {
    while read(STATE) & STATE_TXFULL != 0 {}
    write(DATA, u32::from(byte));
}

/// Writes a byte if there is room.
pub fn try_write(byte: u8) -> bool {
    if read(STATE) & STATE_TXFULL != 0 {
        return false;
    }
    write(DATA, u32::from(byte));
    true
}

/// True if the transmit buffer is full.
pub fn tx_full() -> bool {
    read(STATE) & STATE_TXFULL != 0
}

/// A received byte, if one is waiting.
pub fn try_read() -> Option<u8> {
    (read(STATE) & STATE_RXFULL != 0).then(|| read(DATA) as u8)
}

/// Clears the transmit interrupt.
pub fn clear_tx() {
    write(INTSTATUS, INT_TX);
}

/// Clears the receive interrupt.
pub fn clear_rx() {
    write(INTSTATUS, INT_RX);
}

/// CMSDK APB timer 0 (`0x4000_0000`), used only as QEMU's doorbell, see [`init_doorbell`].
mod timer0 {
    pub const CTRL: usize = 0x4000_0000;
    pub const VALUE: usize = 0x4000_0004;
    pub const RELOAD: usize = 0x4000_0008;
}

/// Timer 0 period: 10 µs of the 25 MHz clock (measured best: 31 µs a received byte, against
/// 70 µs at 1 µs and 38 µs at 100 µs).
const DOORBELL_COUNTS: u32 = 250;

/// Starts timer 0 free-running with its interrupt off. QEMU's model of this UART does not tell
/// its character device when the guest has taken a byte, and under `-icount` the emulated CPU
/// runs until the next timer deadline before QEMU's main loop looks at the socket again: with
/// no timer armed that is a byte every ~0.7 ms. A timer that expires every 10 µs of virtual
/// time gives the main loop that chance 100 000 times per virtual second. Nothing reads the
/// timer and it raises no interrupt, so it costs the image nothing.
pub fn init_doorbell() {
    write(timer0::RELOAD, DOORBELL_COUNTS);
    write(timer0::VALUE, DOORBELL_COUNTS);
    write(timer0::CTRL, 1);
}
