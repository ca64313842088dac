//! Work arrays kept between solves on each thread.
//!
//! A modal solve of a 19-body driveline takes ~30 µs; the `malloc` and `free` of its few work
//! arrays above glibc's per-thread cache (1 KiB) were about a thirtieth of that (measured:
//! keeping five of them, `damped_19` 30.0 → 29.0 µs), and a tolerance study makes thousands
//! of such solves in a row on each thread. A kept vector lives in a thread-local
//! `Cell<Vec<T>>`: [`take`] hands it out (empty if there is none, or if it is in use further up
//! the stack), [`keep`] gives it back unless it is larger than [`KEPT_BYTES`], so a large
//! model's arrays are freed as before. A taken vector holds what its last user left: the taker
//! clears it, or writes every entry it reads before reading it (and a test then fills the kept
//! vector with NaN between two solves to show it).
//!
//! ```
//! use std::cell::Cell;
//! thread_local! {
//!     static WORK: Cell<Vec<f64>> = const { Cell::new(Vec::new()) };
//! }
//! let mut work = linalg::scratch::take(&WORK);
//! work.clear();
//! work.resize(100, 0.0);
//! linalg::scratch::keep(&WORK, work);
//! assert!(linalg::scratch::take(&WORK).capacity() >= 100);
//! ```

use std::cell::Cell;
use std::thread::LocalKey;

/// The largest work vector kept per thread and kind (numerical choice: the arrays of models up
/// to a few dozen bodies, which solve in microseconds; a 1000-body solve's megabytes are not
/// held).
pub const KEPT_BYTES: usize = 64 * 1024;

/// The vector kept in `key` on this thread, or an empty one (the caller sizes it).
pub fn take<T: 'static>(key: &'static LocalKey<Cell<Vec<T>>>) -> Vec<T> {
    key.take()
}

/// Keeps `work` in `key` for the next [`take`] on this thread, unless its capacity is over
/// [`KEPT_BYTES`].
pub fn keep<T: 'static>(key: &'static LocalKey<Cell<Vec<T>>>, work: Vec<T>) {
    if work.capacity() * std::mem::size_of::<T>() <= KEPT_BYTES {
        key.set(work);
    }
}

thread_local! {
    /// The `f64` work array of this crate's forest solves (the Householder copy, the counts'
    /// sweeps; one at a time).
    pub(crate) static WORK: Cell<Vec<f64>> = const { Cell::new(Vec::new()) };
    /// The inverse iteration's, apart: the largest, which it need not clear, so that it keeps
    /// its length from one solve to the next instead of growing again from the others' (8 KB
    /// of zeros on every 19-body solve).
    pub(crate) static VECTORS_WORK: Cell<Vec<f64>> = const { Cell::new(Vec::new()) };
}

#[cfg(test)]
mod tests {
    use super::*;

    thread_local! {
        static TEST: Cell<Vec<f64>> = const { Cell::new(Vec::new()) };
    }

    #[test]
    fn a_small_vector_is_kept_and_a_large_one_freed() {
        let mut small = take(&TEST);
        small.resize(16, 1.0);
        let pointer = small.as_ptr();
        keep(&TEST, small);
        let again = take(&TEST);
        assert_eq!(again.as_ptr(), pointer, "the kept allocation comes back");
        // Nested use gets an empty vector, not the one in use.
        assert_eq!(take(&TEST).capacity(), 0);
        drop(again);
        let large = vec![0.0; KEPT_BYTES / std::mem::size_of::<f64>() + 1];
        keep(&TEST, large);
        assert_eq!(take(&TEST).capacity(), 0, "a vector over KEPT_BYTES is not kept");
    }
}
