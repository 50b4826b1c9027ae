//! Sample timing shared by the sensors: a rate schedule and a fixed-capacity delay line for
//! latency (allocated once; pushing and polling never allocate), and the limits on a sensor's
//! rate and latency (the delay line holds `latency * rate` samples).

use subt_core::validate::ConfigError;

/// Longest latency a sensor may have, s (the delay line holds `latency * rate` samples).
pub(crate) const MAX_LATENCY_S: f64 = 10.0;

/// Highest sample rate a sensor may have, Hz.
pub(crate) const MAX_RATE_HZ: f64 = 1e5;

/// Checks `0 <= latency <= MAX_LATENCY_S`.
pub(crate) fn check_latency(field: &str, value: f64) -> Result<(), ConfigError> {
    if (0.0..=MAX_LATENCY_S).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::bad(
            field,
            format!("must be in [0, {MAX_LATENCY_S}] s, got {value}"),
        ))
    }
}

/// Checks `0 < rate <= MAX_RATE_HZ` (100 kHz).
pub(crate) fn check_rate(field: &str, value: f64) -> Result<(), ConfigError> {
    if value > 0.0 && value <= MAX_RATE_HZ {
        Ok(())
    } else {
        Err(ConfigError::bad(
            field,
            format!("must be in (0, 100000] Hz, got {value}"),
        ))
    }
}

/// When the next sample is due, at a fixed rate.
#[derive(Debug, Clone)]
pub(crate) struct Schedule {
    period_s: f64,
    next_s: f64,
}

impl Schedule {
    /// A schedule at `rate_hz` whose first sample is due at time 0.
    pub(crate) fn new(rate_hz: f64) -> Self {
        Schedule {
            period_s: 1.0 / rate_hz,
            next_s: 0.0,
        }
    }

    /// Whether a sample is due at `time_s`; if so the next one is scheduled one period later
    /// (or one period after `time_s` if the caller fell behind by more than a period).
    pub(crate) fn take_due(&mut self, time_s: f64) -> bool {
        if !time_s.is_finite() || time_s + 1e-9 < self.next_s {
            return false;
        }
        self.next_s += self.period_s;
        if self.next_s <= time_s {
            self.next_s = time_s + self.period_s;
        }
        true
    }
}

/// Samples waiting out their latency, oldest first, in preallocated slots.
#[derive(Debug, Clone)]
pub(crate) struct DelayLine<T> {
    slots: Vec<(f64, T)>,
    latency_s: f64,
    /// Index of the oldest pending sample.
    head: usize,
    /// Pending samples.
    len: usize,
    /// Samples overwritten before they were polled.
    overflows: u64,
}

impl<T: Clone> DelayLine<T> {
    /// Room for the samples of `latency_s` at `rate_hz` plus two; `template` fills the slots.
    pub(crate) fn new(latency_s: f64, rate_hz: f64, template: T) -> Self {
        let capacity = (latency_s * rate_hz).ceil() as usize + 2;
        DelayLine {
            slots: vec![(f64::NEG_INFINITY, template); capacity],
            latency_s,
            head: 0,
            len: 0,
            overflows: 0,
        }
    }

    /// The slot for a new sample stamped `stamp_s` (the oldest pending one is dropped if the
    /// line is full); fill it through the returned reference.
    pub(crate) fn push_slot(&mut self, stamp_s: f64) -> &mut T {
        let capacity = self.slots.len();
        if self.len == capacity {
            self.head = (self.head + 1) % capacity;
            self.len -= 1;
            self.overflows += 1;
        }
        let index = (self.head + self.len) % capacity;
        self.len += 1;
        let slot = &mut self.slots[index];
        slot.0 = stamp_s;
        &mut slot.1
    }

    /// The oldest sample whose latency has passed at `time_s`, with its stamp (the time it was
    /// measured), or `None`. Its slot is free from now on (the caller may take its buffers).
    pub(crate) fn poll(&mut self, time_s: f64) -> Option<(f64, &mut T)> {
        if self.len == 0 {
            return None;
        }
        let stamp = self.slots[self.head].0;
        if stamp + self.latency_s > time_s + 1e-9 {
            return None;
        }
        let index = self.head;
        self.head = (self.head + 1) % self.slots.len();
        self.len -= 1;
        Some((stamp, &mut self.slots[index].1))
    }

    /// How many samples were dropped because nobody polled them in time.
    pub(crate) fn overflows(&self) -> u64 {
        self.overflows
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_keeps_its_rate() {
        let mut s = Schedule::new(10.0);
        let due: Vec<usize> = (0..100).filter(|k| s.take_due(*k as f64 * 0.01)).collect();
        assert_eq!(due, vec![0, 10, 20, 30, 40, 50, 60, 70, 80, 90]);
    }

    #[test]
    fn delay_line_delays_and_keeps_order() {
        let mut d = DelayLine::new(0.05, 100.0, 0u32);
        for k in 0..10u32 {
            let t = k as f64 * 0.01;
            *d.push_slot(t) = k;
            let ready = d.poll(t).map(|(_, v)| *v);
            if k >= 5 {
                assert_eq!(ready, Some(k - 5));
            } else {
                assert_eq!(ready, None);
            }
        }
        assert_eq!(d.overflows(), 0);
    }
}
