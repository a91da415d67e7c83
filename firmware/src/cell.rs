//! A value owned by one interrupt handler, installed by `main` before that interrupt can run.
//!
//! This is how the tick and the link's handlers own their state without a critical section:
//! `main` builds the value and [`HandlerCell::install`]s it with the interrupt still disabled;
//! from then on only that one handler reaches it, through [`HandlerCell::with`]. A handler
//! never preempts itself, so the `&mut` it gets is unique. Nothing masks interrupts around the
//! tick: the link's handlers run at a lower priority and the tick preempts them.

use core::cell::UnsafeCell;
use core::mem::MaybeUninit;
use core::sync::atomic::{AtomicBool, Ordering};

/// See the module doc.
pub struct HandlerCell<T> {
    value: UnsafeCell<MaybeUninit<T>>,
    ready: AtomicBool,
}

// SAFETY: the value is written once by `install` (before its handler is enabled, with the
// `ready` flag published by a release store) and afterwards touched only by that one handler
// (the contract of `with`), so no two contexts ever access it at the same time.
unsafe impl<T: Send> Sync for HandlerCell<T> {}

impl<T> HandlerCell<T> {
    /// An empty cell.
    pub const fn new() -> Self {
        Self {
            value: UnsafeCell::new(MaybeUninit::uninit()),
            ready: AtomicBool::new(false),
        }
    }

    /// Puts the value in; false (and nothing changes) if it was already installed.
    /// Call before the owning handler's interrupt is enabled.
    pub fn install(&self, value: T) -> bool {
        if self.ready.load(Ordering::Acquire) {
            return false;
        }
        // SAFETY: not installed yet, so the owning handler cannot run `with` (it sees
        // `ready == false`); `main` is the only writer.
        unsafe { (*self.value.get()).write(value) };
        self.ready.store(true, Ordering::Release);
        true
    }

    /// Runs `f` on the value, `None` before it is installed.
    ///
    /// # Safety
    /// Only the one handler that owns this cell may call it (a handler does not preempt
    /// itself, so the borrow is unique), or `main` while that handler's interrupt is still
    /// disabled.
    pub unsafe fn with<R>(&self, f: impl FnOnce(&mut T) -> R) -> Option<R> {
        if !self.ready.load(Ordering::Acquire) {
            return None;
        }
        // SAFETY: installed (the acquire load pairs with `install`'s release store), and by
        // this function's contract only the owning handler gets here, never reentrantly.
        Some(f(unsafe { (*self.value.get()).assume_init_mut() }))
    }
}

impl<T> core::fmt::Debug for HandlerCell<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("HandlerCell")
            .field("ready", &self.ready.load(Ordering::Relaxed))
            .finish_non_exhaustive()
    }
}

/// A value in a static that one caller takes, once, as `&'static mut` (the link's queues,
/// split into their two ends at boot). Const-initialised in place: nothing large is built on
/// the stack.
#[cfg_attr(not(feature = "board-qemu"), allow(dead_code))]
pub struct TakeOnce<T> {
    value: UnsafeCell<T>,
    taken: AtomicBool,
}

// SAFETY: `take` hands out the one `&mut` exactly once (the atomic swap), so the value is
// never reachable from two places.
unsafe impl<T: Send> Sync for TakeOnce<T> {}

#[cfg_attr(not(feature = "board-qemu"), allow(dead_code))]
impl<T> TakeOnce<T> {
    /// A value not yet taken.
    pub const fn new(value: T) -> Self {
        Self {
            value: UnsafeCell::new(value),
            taken: AtomicBool::new(false),
        }
    }

    /// The value, the first time; `None` after.
    // Interior mutability handed out once, guarded by the atomic flag (cortex-m's `singleton!`
    // does the same with a `static mut`).
    #[allow(clippy::mut_from_ref)]
    pub fn take(&'static self) -> Option<&'static mut T> {
        if self.taken.swap(true, Ordering::AcqRel) {
            return None;
        }
        // SAFETY: the swap above returns false exactly once, so this is the only `&mut`.
        Some(unsafe { &mut *self.value.get() })
    }
}

impl<T> core::fmt::Debug for TakeOnce<T> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("TakeOnce").finish_non_exhaustive()
    }
}
