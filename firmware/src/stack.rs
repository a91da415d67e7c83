//! Stack high-water mark from stack painting.
//!
//! cortex-m-rt's `paint-stack` feature fills the whole stack region (`_stack_end` up to
//! `_stack_start`) with [`cortex_m_rt::STACK_PAINT_VALUE`] before `main`. The deepest stack use
//! since boot is where the first overwritten word is, scanning up from the bottom.

unsafe extern "C" {
    static _stack_end: u32;
    static _stack_start: u32;
}

/// Bytes of stack below the current stack pointer left untouched by the repaint: the
/// repainting code's own frame and the interrupt-free margin.
const REPAINT_MARGIN: usize = 256;

/// Paints the stack again from its bottom up to just below the current stack pointer, so a
/// later [`high_water_mark`] measures only what runs from here on. Interrupts must still be
/// off (nothing may be using the stack below the pointer).
pub fn repaint_below_sp() {
    let bottom = usable_bottom();
    let sp = cortex_m::register::msp::read() as usize;
    let limit = sp.saturating_sub(REPAINT_MARGIN) & !3;
    let mut addr = bottom;
    while addr < limit {
        // SAFETY: `addr` is word-aligned and between the stack's bottom and 256 bytes below the
        // live stack pointer: memory no frame uses (the boot's frames have returned and no
        // interrupt is enabled yet), so overwriting it changes nothing observable.
        unsafe { core::ptr::write_volatile(addr as *mut u32, cortex_m_rt::STACK_PAINT_VALUE) };
        addr += 4;
    }
}

/// Bytes of stack used at the deepest point since boot (or since [`repaint_below_sp`]).
#[cfg_attr(not(feature = "board-qemu"), allow(dead_code))]
pub fn high_water_mark() -> u32 {
    let bottom = usable_bottom();
    let top = (&raw const _stack_start) as usize;
    let mut addr = bottom;
    while addr < top {
        // SAFETY: `addr` is word-aligned (cortex-m-rt aligns `_stack_end` to 4) and lies in the
        // stack region between the two linker symbols, which is RAM for the whole run. A
        // volatile read, because the compiler cannot know the stack wrote there.
        let word = unsafe { core::ptr::read_volatile(addr as *const u32) };
        if word != cortex_m_rt::STACK_PAINT_VALUE {
            break;
        }
        addr += 4;
    }
    (top - addr) as u32
}

/// Size of the guard at the bottom of the stack: the MPU's smallest region.
const GUARD_BYTES: usize = 32;

/// The guard's base: the first 32-byte boundary at or above the end of the stack.
fn guard_base() -> usize {
    ((&raw const _stack_end) as usize + GUARD_BYTES - 1) & !(GUARD_BYTES - 1)
}

/// The lowest stack address a frame may use: just above the guard.
fn usable_bottom() -> usize {
    guard_base() + GUARD_BYTES
}

/// Makes a stack overflow fault: MPU region 0, no access, covers the 32 bytes at the bottom of
/// the stack (just above `.bss`), so the first push past the stack's end is a MemManage fault
/// instead of silently overwriting the controller's state. The rest of memory keeps the
/// default map (`PRIVDEFENA`). The fault handlers reset the stack pointer before anything else
/// (`main.rs`), since the stack they were entered on is the one that overflowed.
pub fn guard(mpu: &mut cortex_m::peripheral::MPU, scb: &mut cortex_m::peripheral::SCB) {
    const VALID: u32 = 1 << 4;
    const ENABLE: u32 = 1;
    /// SIZE field: 2^(SIZE + 1) bytes = 32.
    const SIZE_32: u32 = 4 << 1;
    const XN: u32 = 1 << 28;
    const PRIVDEFENA: u32 = 1 << 2;
    // SAFETY: programs region 0 over memory no frame uses yet (the guard lies below the stack
    // the boot is on, far below its pointer), then enables the MPU with the default map for
    // everything else: no access that is legal now becomes illegal except the guard's.
    unsafe {
        mpu.rnr.write(0);
        mpu.rbar.write(guard_base() as u32 | VALID);
        mpu.rasr.write(XN | SIZE_32 | ENABLE); // AP = 000: no access
        mpu.ctrl.write(PRIVDEFENA | ENABLE);
    }
    cortex_m::asm::dsb();
    cortex_m::asm::isb();
    scb.enable(cortex_m::peripheral::scb::Exception::MemoryManagement);
}
