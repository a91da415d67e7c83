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
    write(CTRL, CTRL_TX_EN | CTRL_RX_EN | CTRL_TX_INTEN | CTRL_RX_INTEN);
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
