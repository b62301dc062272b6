//! Ctrl-C (SIGINT) during `hpdc run`.
//!
//! What it is for: the first Ctrl-C asks the run to stop at its next
//! exchange with the world (`cli::record`'s observer sees the request), so
//! the environment is closed and its child reaped by its owner and the
//! checkpoint of the last finished episode is what is on disk; a second
//! Ctrl-C ends the process at once (exit 130) for a run that is not
//! exchanging with its world.
//!
//! What it must never do: do anything in the signal handler but set a flag
//! (or `_exit` on the second signal): both are async-signal-safe.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Once;

static REQUESTED: AtomicBool = AtomicBool::new(false);
static INSTALL: Once = Once::new();

extern "C" fn on_sigint(_: libc::c_int) {
    if REQUESTED.swap(true, Ordering::SeqCst) {
        // SAFETY: `_exit` is async-signal-safe and takes no pointers.
        unsafe { libc::_exit(130) }
    }
}

/// Catch SIGINT from now on (once per process).
pub fn install() {
    INSTALL.call_once(|| {
        let handler: extern "C" fn(libc::c_int) = on_sigint;
        // SAFETY: the handler only touches an atomic and calls `_exit`;
        // `signal` is given a valid function pointer of the right type.
        unsafe {
            libc::signal(libc::SIGINT, handler as libc::sighandler_t);
        }
    });
}

/// Whether Ctrl-C was pressed.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}
