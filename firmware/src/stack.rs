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
    let bottom = (&raw const _stack_end) as usize;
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
    let bottom = (&raw const _stack_end) as usize;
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
