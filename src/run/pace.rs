//! `--realtime FACTOR`: holds the run to FACTOR × wall-clock time. It only
//! sleeps between ticks, so it never changes what is computed or logged.

use std::time::{Duration, Instant};

pub(crate) struct Pacer {
    /// Simulated seconds per wall second; 0 (or less) = as fast as possible.
    factor: f64,
    start: Instant,
}

impl Pacer {
    /// Starts the clock now.
    pub(crate) fn new(factor: f64) -> Pacer {
        Pacer {
            factor,
            start: Instant::now(),
        }
    }

    /// Sleeps until simulated time `t` is due in wall time, or until `stop`
    /// says the run is to stop (polled every 50 ms at most, so a signal is
    /// acted on at once even at a slow factor). A run slower than real time
    /// never sleeps (and does not try to catch up by skipping).
    pub(crate) fn wait_until(&self, t: f64, stop: &dyn Fn() -> bool) {
        if self.factor.is_nan() || self.factor <= 0.0 {
            return;
        }
        // Capped so a tiny factor cannot overflow a Duration.
        let due = Duration::from_secs_f64((t / self.factor).clamp(0.0, 1e9));
        while let Some(ahead) = due.checked_sub(self.start.elapsed()) {
            if ahead.is_zero() || stop() {
                return;
            }
            std::thread::sleep(ahead.min(Duration::from_millis(50)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_paced_run_takes_its_simulated_time_over_the_factor() {
        let p = Pacer::new(2.0);
        p.wait_until(0.2, &|| false);
        let took = p.start.elapsed().as_secs_f64();
        assert!((0.1..0.3).contains(&took), "{took}");
        let fast = Pacer::new(0.0);
        fast.wait_until(1000.0, &|| false);
        assert!(fast.start.elapsed() < Duration::from_millis(50));
    }

    #[test]
    fn a_stop_ends_the_wait() {
        let p = Pacer::new(1e-6);
        p.wait_until(1.0, &|| true);
        assert!(p.start.elapsed() < Duration::from_secs(1));
    }
}
