//! Real-time setup of the loop thread: SCHED_FIFO and core pinning, where permitted.

/// Applies SCHED_FIFO at `priority` (if > 0) and pins the calling thread to `cpu` (if given).
/// Failures are warnings: the loop carries on with the default scheduler.
pub fn configure_current_thread(priority: i32, cpu: Option<usize>) {
    if priority > 0 {
        let param = libc::sched_param {
            sched_priority: priority,
        };
        // SAFETY: plain syscall on the calling thread (pid 0) with a valid sched_param.
        let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
        if rc == 0 {
            tracing::info!(priority, "loop thread runs SCHED_FIFO");
        } else {
            let err = std::io::Error::last_os_error();
            tracing::warn!(
                priority,
                "SCHED_FIFO not permitted ({err}); the loop runs with the default scheduler \
                 (grant CAP_SYS_NICE or an rtprio limit for real-time priority)"
            );
        }
    }
    if let Some(cpu) = cpu {
        // SAFETY: cpu_set_t is plain data; CPU_SET writes within it for cpu < CPU_SETSIZE.
        let rc = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            if cpu >= libc::CPU_SETSIZE as usize {
                -1
            } else {
                libc::CPU_SET(cpu, &mut set);
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
            }
        };
        if rc == 0 {
            tracing::info!(cpu, "loop thread pinned");
        } else {
            let err = std::io::Error::last_os_error();
            tracing::warn!(
                cpu,
                "could not pin the loop thread ({err}); it runs unpinned"
            );
        }
    }
}
