//! Log time: simulated seconds as MCAP nanoseconds and Foxglove timestamps.
//! Every timestamp the log writes goes through here.

use foxglove::messages::Timestamp;

/// Simulated seconds to MCAP nanoseconds.
pub fn nanos(t: f64) -> u64 {
    (t * 1e9).round().max(0.0) as u64
}

/// Simulated seconds as a Foxglove timestamp (the same instant as [`nanos`]).
pub(crate) fn timestamp(t: f64) -> Timestamp {
    let ns = nanos(t);
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_and_nanos_name_the_same_instant() {
        assert_eq!(nanos(49.995000000000005), 49_995_000_000);
        assert_eq!(nanos(-1.0), 0);
        let ts = timestamp(3.25);
        assert_eq!((ts.sec(), ts.nsec()), (3, 250_000_000));
    }
}
