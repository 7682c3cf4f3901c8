//! Stopping a child process the clean way: SIGTERM, which every handsync service handles
//! (`cli::shutdown_signal`). One place for the `kill(2)` that launchers, the lab's stack,
//! tests and examples send.

/// Sends SIGTERM to `child`. `false` when it was already reaped or the signal could not be
/// sent.
pub fn sigterm(child: &tokio::process::Child) -> bool {
    child.id().is_some_and(sigterm_pid)
}

/// Sends SIGTERM to the child process `pid` (a `std::process::Child`'s id, for code without
/// an async runtime). `false` when the signal could not be sent.
pub fn sigterm_pid(pid: u32) -> bool {
    let Ok(pid) = libc::pid_t::try_from(pid) else {
        return false;
    };
    // SAFETY: kill(2) on a child's pid with a valid signal number.
    unsafe { libc::kill(pid, libc::SIGTERM) == 0 }
}
