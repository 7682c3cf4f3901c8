//! Real-time set-up of the calling thread: SCHED_FIFO and core pinning, where permitted.

/// What [`configure_current_thread`] achieved; `None` where it was not asked for. The caller
/// reports failures (the loop carries on with the default scheduler, unpinned).
#[derive(Debug)]
pub struct ThreadSetup {
    /// SCHED_FIFO at the requested priority.
    pub fifo: Option<std::io::Result<()>>,
    /// Pinned to the requested CPU.
    pub pinned: Option<std::io::Result<()>>,
}

/// Applies SCHED_FIFO at `priority` (if > 0) and pins the calling thread to `cpu` (if given).
pub fn configure_current_thread(priority: i32, cpu: Option<usize>) -> ThreadSetup {
    let fifo = (priority > 0).then(|| {
        let param = libc::sched_param {
            sched_priority: priority,
        };
        // SAFETY: plain syscall on the calling thread (pid 0) with a valid sched_param.
        let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
        if rc == 0 {
            Ok(())
        } else {
            Err(std::io::Error::last_os_error())
        }
    });
    let pinned = cpu.map(|cpu| {
        if cpu >= libc::CPU_SETSIZE as usize {
            return Err(std::io::Error::from(std::io::ErrorKind::InvalidInput));
        }
        // SAFETY: cpu_set_t is plain data; CPU_SET writes within it for cpu < CPU_SETSIZE.
        let rc = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
        };
        if rc == 0 {
            Ok(())
        } else {
            Err(std::io::Error::last_os_error())
        }
    });
    ThreadSetup { fifo, pinned }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_asked_nothing_done_and_a_bad_cpu_is_an_error() {
        let s = configure_current_thread(0, None);
        assert!(s.fifo.is_none() && s.pinned.is_none());
        let s = std::thread::spawn(|| configure_current_thread(0, Some(usize::MAX)))
            .join()
            .unwrap();
        assert!(matches!(s.pinned, Some(Err(_))));
    }
}
