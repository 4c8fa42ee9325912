//! A request to stop the long computations of this process early: Ctrl-C
//! in Python (`maglev.stability_region` of 10^8 points, a 10^4 s
//! simulation) must raise `KeyboardInterrupt` within a second, not after
//! minutes.
//!
//! The computations poll [`check`] where they loop (every integrator step,
//! every characteristic-root solve, every Newton iteration of a harmonic
//! balance or a continuation): cheap (one relaxed atomic load) and deep
//! enough that no caller has to pass a token through. A requested stop
//! unwinds the computing threads with the payload [`Interrupted`] (by
//! `resume_unwind`, so no panic message is printed), the way `salsa`
//! cancels queries; [`run`] turns that back into `Err(Interrupted)` at the
//! boundary that asked. Nothing else in the library catches it, and the
//! library's shared caches survive an unwind (their locks ignore poison).
//!
//! The request is process-wide, as Ctrl-C is: every computation running
//! when it is made stops.
//!
//! ```
//! use maglev::dynamics::interrupt;
//! let r = interrupt::run(|| {
//!     interrupt::request();
//!     interrupt::check(); // unwinds
//!     1
//! });
//! assert_eq!(r, Err(interrupt::Interrupted));
//! assert_eq!(interrupt::run(|| 2), Ok(2));
//! ```

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// A computation stopped by [`request`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("interrupted")]
pub struct Interrupted;

/// Asks every computation of the process to stop at its next [`check`].
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// Whether a stop has been requested and not yet cleared by [`run`].
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// Unwinds with [`Interrupted`] when a stop has been requested.
#[inline]
pub fn check() {
    if requested() {
        std::panic::resume_unwind(Box::new(Interrupted));
    }
}

/// Runs `f`, returning `Err(Interrupted)` when it was stopped; the request
/// is cleared when `f` ends either way. A genuine panic of `f` goes on
/// unwinding.
pub fn run<T>(f: impl FnOnce() -> T) -> Result<T, Interrupted> {
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    REQUESTED.store(false, Ordering::Relaxed);
    match r {
        Ok(v) => Ok(v),
        Err(payload) if payload.is::<Interrupted>() => Err(Interrupted),
        Err(payload) => std::panic::resume_unwind(payload),
    }
}
