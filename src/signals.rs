//! SIGINT and SIGTERM noted instead of ending the process, for a command
//! that must clean up or report first (`launch`: stop its agents, remove
//! its scratch directory; `simulate`: stop the run and write its summary,
//! trace and reasons; then exit 130 or 143).

use std::sync::atomic::{AtomicI32, Ordering};

/// The last termination signal caught (0: none).
static CAUGHT: AtomicI32 = AtomicI32::new(0);

#[cfg(unix)]
extern "C" fn on_signal(sig: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    CAUGHT.store(sig, Ordering::SeqCst);
}

/// From now on SIGINT and SIGTERM are noted ([`caught`]), not fatal.
pub(crate) fn catch_termination() {
    #[cfg(unix)]
    {
        let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
        // SAFETY: `on_signal` only stores to an atomic, which is
        // async-signal-safe; `signal` is given a valid handler.
        unsafe {
            libc::signal(libc::SIGINT, handler);
            libc::signal(libc::SIGTERM, handler);
        }
    }
}

/// The termination signal caught since [`catch_termination`], if any.
pub(crate) fn caught() -> Option<i32> {
    match CAUGHT.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// Asks process `pid` to terminate (SIGTERM).
#[cfg(feature = "net")]
pub(crate) fn terminate(pid: u32) {
    #[cfg(unix)]
    if let Ok(pid) = libc::pid_t::try_from(pid) {
        // SAFETY: `kill` has no memory effects; a stale pid only fails.
        unsafe {
            libc::kill(pid, libc::SIGTERM);
        }
    }
}
