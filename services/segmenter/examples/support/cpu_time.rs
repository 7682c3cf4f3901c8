//! CPU clocks of the segmenter's bench and examples (`clock_gettime`): immune to other
//! processes sharing the cores, unlike wall time. Included by path (`#[path]`); not an example
//! of its own (Cargo only finds `examples/*.rs` and `examples/*/main.rs`).

/// Seconds of `clock`.
fn cpu_seconds(clock: libc::clockid_t) -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid out-pointer; both clocks used here always exist on Linux.
    unsafe { libc::clock_gettime(clock, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// CPU time of the calling thread, ms.
#[allow(dead_code)] // not every includer times threads
pub fn thread_cpu_ms() -> f64 {
    cpu_seconds(libc::CLOCK_THREAD_CPUTIME_ID) * 1e3
}

/// CPU time of the whole process (all threads), s.
pub fn process_cpu_s() -> f64 {
    cpu_seconds(libc::CLOCK_PROCESS_CPUTIME_ID)
}
