//! Word-aligned copy and clear for the compiler's `__aeabi_memcpy4/8` and `__aeabi_memclr4/8`.
//!
//! The controller moves a few whole frames every tick (the 296-byte diagnostics frame is built
//! and then stored, the sensor and torque frames pass through the tick driver). compiler-builtins'
//! portable versions copy one word per loop turn (≈ 1 instruction per byte: 281 instructions
//! for the diagnostics frame alone, measured under QEMU); these move 16 bytes per `ldm`/`stm`
//! pair, about a quarter of the instructions. Only the word-aligned entry points are replaced
//! (the caller guarantees 4- or 8-byte alignment of both pointers); the unaligned
//! `__aeabi_memcpy`/`memcpy` stay compiler-builtins'. A copy is a copy: host and firmware still
//! compute bit-identical frames (the QEMU proof checks every one).
//!
//! AAPCS: arguments in r0–r2, r0–r3 and r12 may be clobbered, r4/r5 are saved.

core::arch::global_asm!(
    ".section .text.exo_mem, \"ax\"",
    ".syntax unified",
    ".thumb",
    // void __aeabi_memcpy4/8(void *dest /* r0 */, const void *src /* r1 */, size_t n /* r2 */)
    ".global __aeabi_memcpy4",
    ".global __aeabi_memcpy8",
    ".type __aeabi_memcpy4,%function",
    ".type __aeabi_memcpy8,%function",
    ".thumb_func",
    "__aeabi_memcpy4:",
    ".thumb_func",
    "__aeabi_memcpy8:",
    "push {{r4, r5}}",
    "subs r2, r2, #16",
    "bcc 2f",
    "1:",
    "ldmia r1!, {{r3, r4, r5, r12}}",
    "stmia r0!, {{r3, r4, r5, r12}}",
    "subs r2, r2, #16",
    "bcs 1b",
    "2:",
    "pop {{r4, r5}}",
    "adds r2, r2, #12", // n % 16 - 4
    "bcc 4f",
    "3:",
    "ldr r3, [r1], #4",
    "str r3, [r0], #4",
    "subs r2, r2, #4",
    "bcs 3b",
    "4:",
    "adds r2, r2, #4", // n % 4
    "beq 6f",
    "5:",
    "ldrb r3, [r1], #1",
    "strb r3, [r0], #1",
    "subs r2, r2, #1",
    "bne 5b",
    "6:",
    "bx lr",
    ".size __aeabi_memcpy4, . - __aeabi_memcpy4",
    // void __aeabi_memclr4/8(void *dest /* r0 */, size_t n /* r1 */)
    ".global __aeabi_memclr4",
    ".global __aeabi_memclr8",
    ".type __aeabi_memclr4,%function",
    ".type __aeabi_memclr8,%function",
    ".thumb_func",
    "__aeabi_memclr4:",
    ".thumb_func",
    "__aeabi_memclr8:",
    "movs r2, #0",
    "movs r3, #0",
    "subs r1, r1, #8",
    "bcc 2f",
    "1:",
    "strd r2, r3, [r0], #8",
    "subs r1, r1, #8",
    "bcs 1b",
    "2:",
    "adds r1, r1, #8", // n % 8
    "beq 4f",
    "3:",
    "strb r2, [r0], #1",
    "subs r1, r1, #1",
    "bne 3b",
    "4:",
    "bx lr",
    ".size __aeabi_memclr4, . - __aeabi_memclr4",
);
