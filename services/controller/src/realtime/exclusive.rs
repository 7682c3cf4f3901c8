//! A try-lock that never waits: whoever finds it free runs, anyone else is told "busy" at once.
//! The hand-off-free loop shares the control loop between the bus thread that delivers joint
//! states and the watchdog thread this way; neither ever blocks on the other.

use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicBool, Ordering};

/// A value that one thread at a time may borrow mutably, without waiting.
pub struct TryExclusive<T> {
    busy: AtomicBool,
    value: UnsafeCell<T>,
}

// SAFETY: the value is only reached through `try_with`/`with_spin`, which hand out the `&mut T`
// to the single thread whose compare-exchange took `busy` from false to true (Acquire), and
// release it (Release) before another can take it.
unsafe impl<T: Send> Sync for TryExclusive<T> {}

/// Clears the busy flag when the borrow ends, also when `f` unwinds.
struct Release<'a>(&'a AtomicBool);

impl Drop for Release<'_> {
    fn drop(&mut self) {
        self.0.store(false, Ordering::Release);
    }
}

impl<T> TryExclusive<T> {
    /// Wraps `value`.
    pub fn new(value: T) -> Self {
        Self {
            busy: AtomicBool::new(false),
            value: UnsafeCell::new(value),
        }
    }

    /// Runs `f` on the value if no other thread holds it; `None` (at once) when one does.
    /// Wait-free: one compare-exchange and one store.
    pub fn try_with<R>(&self, f: impl FnOnce(&mut T) -> R) -> Option<R> {
        self.busy
            .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
            .ok()?;
        let _release = Release(&self.busy);
        // SAFETY: this thread set `busy`; see the Sync impl.
        Some(f(unsafe { &mut *self.value.get() }))
    }

    /// Runs `f` on the value, spinning (with yields) until it is free. Not for the real-time
    /// path: for start-up and shutdown (saving gains, reading final counters).
    pub fn with_spin<R>(&self, f: impl FnOnce(&mut T) -> R) -> R {
        while self
            .busy
            .compare_exchange_weak(false, true, Ordering::Acquire, Ordering::Relaxed)
            .is_err()
        {
            std::thread::yield_now();
        }
        let _release = Release(&self.busy);
        // SAFETY: this thread set `busy`; see the Sync impl.
        f(unsafe { &mut *self.value.get() })
    }

    /// The value back.
    pub fn into_inner(self) -> T {
        self.value.into_inner()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn a_second_borrow_is_refused_while_the_first_lasts() {
        let x = TryExclusive::new(1);
        let inner = x.try_with(|v| {
            *v += 1;
            x.try_with(|_| ())
        });
        assert_eq!(inner, Some(None), "busy while borrowed");
        assert_eq!(x.try_with(|v| *v), Some(2), "free again afterwards");
    }

    #[test]
    fn released_when_the_borrower_panics() {
        let x = TryExclusive::new(0);
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            x.try_with(|_| panic!("boom"));
        }));
        assert!(r.is_err());
        assert_eq!(x.try_with(|v| *v), Some(0));
    }

    #[test]
    fn concurrent_increments_are_never_lost_or_torn() {
        let x = Arc::new(TryExclusive::new(0u64));
        let threads: Vec<_> = (0..4)
            .map(|_| {
                let x = x.clone();
                std::thread::spawn(move || {
                    for _ in 0..10_000 {
                        x.with_spin(|v| *v += 1);
                    }
                })
            })
            .collect();
        for t in threads {
            t.join().unwrap();
        }
        assert_eq!(Arc::try_unwrap(x).ok().unwrap().into_inner(), 40_000);
    }
}
