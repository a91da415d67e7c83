//! Stack high-water mark from stack painting.
//!
//! cortex-m-rt's `paint-stack` feature fills the whole stack region (`_stack_end` up to
//! `_stack_start`) with [`cortex_m_rt::STACK_PAINT_VALUE`] before `main`. The deepest stack use
//! since boot is where the first overwritten word is, scanning up from the bottom.

/// Bytes of stack used at the deepest point since boot.
#[cfg_attr(not(feature = "board-qemu"), allow(dead_code))]
pub fn high_water_mark() -> u32 {
    unsafe extern "C" {
        static _stack_end: u32;
        static _stack_start: u32;
    }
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
