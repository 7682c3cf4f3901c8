//! A wait-free latest-value slot (a triple buffer) from the bus to a real-time consumer.
//!
//! The writer (a zenoh callback) and the reader (the control loop) never wait for each other:
//! each side owns one of three cells and exchanges it with the shared "middle" cell by a single
//! atomic swap. The reader always gets the most recent complete value, never a torn one, and
//! neither side allocates after construction. `T: Copy` keeps the values plain fixed-size data
//! (e.g. `[f64; 16]` arrays), which is what a real-time loop wants.
//!
//! There is exactly one [`SlotReader`] and one [`SlotWriter`]; a writer shared by several bus
//! threads goes behind a mutex on the *bus* side, which the reader never touches.

use std::cell::UnsafeCell;
use std::sync::Arc;
use std::sync::atomic::{AtomicU8, AtomicU64, Ordering};

const INDEX_MASK: u8 = 0b011;
const FRESH: u8 = 0b100;

struct Shared<T> {
    cells: [UnsafeCell<T>; 3],
    /// Index of the middle cell, with the FRESH bit set when it holds an unread value.
    middle: AtomicU8,
    /// Number of values written so far.
    writes: AtomicU64,
}

// SAFETY: each cell is accessed by at most one side at a time: the writer owns `write_index`,
// the reader owns `read_index`, and the middle one is only touched after the swap that
// transfers its ownership (AcqRel orders the cell contents with the swap).
unsafe impl<T: Send> Sync for Shared<T> {}
unsafe impl<T: Send> Send for Shared<T> {}

/// Creates a slot holding `initial` (read back until the first write).
pub fn latest_slot<T: Copy + Send>(initial: T) -> (SlotWriter<T>, SlotReader<T>) {
    let shared = Arc::new(Shared {
        cells: [
            UnsafeCell::new(initial),
            UnsafeCell::new(initial),
            UnsafeCell::new(initial),
        ],
        middle: AtomicU8::new(1),
        writes: AtomicU64::new(0),
    });
    (
        SlotWriter {
            shared: shared.clone(),
            write_index: 0,
        },
        SlotReader {
            shared,
            read_index: 2,
            seen: 0,
        },
    )
}

/// The producing end.
pub struct SlotWriter<T> {
    shared: Arc<Shared<T>>,
    write_index: u8,
}

impl<T: Copy + Send> SlotWriter<T> {
    /// Publishes `value` as the latest one. Wait-free: one store and one atomic swap.
    pub fn write(&mut self, value: T) {
        // SAFETY: the writer exclusively owns `write_index` (see `Shared`).
        unsafe { *self.shared.cells[self.write_index as usize].get() = value };
        let prev = self
            .shared
            .middle
            .swap(self.write_index | FRESH, Ordering::AcqRel);
        self.write_index = prev & INDEX_MASK;
        self.shared.writes.fetch_add(1, Ordering::Relaxed);
    }
}

/// The consuming end (the real-time side).
pub struct SlotReader<T> {
    shared: Arc<Shared<T>>,
    read_index: u8,
    seen: u64,
}

impl<T: Copy + Send> SlotReader<T> {
    /// The latest value and whether it is new since the previous call. Wait-free.
    pub fn read(&mut self) -> (T, bool) {
        let fresh = self.shared.middle.load(Ordering::Acquire) & FRESH != 0;
        if fresh {
            let prev = self.shared.middle.swap(self.read_index, Ordering::AcqRel);
            self.read_index = prev & INDEX_MASK;
        }
        // SAFETY: the reader exclusively owns `read_index`.
        let value = unsafe { *self.shared.cells[self.read_index as usize].get() };
        (value, fresh)
    }

    /// The latest value into `out` (no copy of a large `T` on the stack twice); returns freshness.
    pub fn read_into(&mut self, out: &mut T) -> bool {
        let (v, fresh) = self.read();
        *out = v;
        fresh
    }

    /// Whether a value newer than the last `read` is waiting (does not consume it). Wait-free:
    /// one acquire load, for a reader that busy-polls instead of being woken.
    pub fn is_fresh(&self) -> bool {
        self.shared.middle.load(Ordering::Acquire) & FRESH != 0
    }

    /// How many values the writer has published in total.
    pub fn writes(&self) -> u64 {
        self.shared.writes.load(Ordering::Relaxed)
    }

    /// True when something was written since the last call of this method.
    pub fn has_new_writes(&mut self) -> bool {
        let w = self.writes();
        let new = w != self.seen;
        self.seen = w;
        new
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_latest_and_freshness() {
        let (mut w, mut r) = latest_slot(0u64);
        assert_eq!(r.read(), (0, false));
        w.write(1);
        w.write(2);
        assert!(r.is_fresh());
        assert_eq!(r.read(), (2, true));
        assert!(!r.is_fresh());
        assert_eq!(r.read(), (2, false));
        w.write(3);
        assert_eq!(r.read(), (3, true));
        assert_eq!(r.writes(), 3);
    }

    /// A concurrent writer and reader: every read is a complete value (all lanes equal) and
    /// values never go backwards.
    #[test]
    fn no_torn_or_stale_reads_under_contention() {
        const LANES: usize = 32;
        const N: u64 = 200_000;
        let (mut w, mut r) = latest_slot([0u64; LANES]);
        let writer = std::thread::spawn(move || {
            for i in 1..=N {
                w.write([i; LANES]);
            }
        });
        let mut last = 0;
        let mut reads = 0u64;
        while last < N {
            let (v, _) = r.read();
            assert!(v.iter().all(|x| *x == v[0]), "torn read {v:?}");
            assert!(v[0] >= last, "went backwards: {} after {last}", v[0]);
            last = v[0];
            reads += 1;
        }
        writer.join().unwrap();
        assert!(reads > 0);
    }
}
