//! Helpers shared by the benchmark examples.

/// Peak resident memory of this process so far (VmHWM, MB); NaN where /proc is missing.
#[allow(dead_code)] // not every example uses every helper
pub fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

/// CPU time of this thread (s), from the scheduler's accounting: on a shared machine the
/// wall time also counts the time other processes held the core. NaN where /proc is missing.
#[allow(dead_code)]
pub fn thread_cpu_s() -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .map_or(f64::NAN, |ns| ns * 1e-9)
}
