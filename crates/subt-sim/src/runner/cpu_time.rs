//! CPU time of the calling thread, to tell a step's compute time from time the thread spent
//! preempted (on a loaded machine the wall time of a 50 us step can read 4 ms: one
//! scheduler tick).

/// CPU time consumed by the calling thread so far \[s\]; NaN where the platform has no
/// per-thread clock.
pub fn thread_cpu_time_s() -> f64 {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        if rc == 0 {
            return ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9;
        }
        f64::NAN
    }
    #[cfg(not(unix))]
    {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thread_cpu_time_advances_with_work() {
        let t0 = thread_cpu_time_s();
        let mut x = 0.0f64;
        for i in 0..2_000_000 {
            x += (i as f64).sqrt();
        }
        let t1 = thread_cpu_time_s();
        assert!(x > 0.0);
        assert!(t1 > t0, "{t0} -> {t1}");
    }
}
