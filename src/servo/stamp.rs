//! [`Stamp`]: a ROS time as integer nanoseconds (tf caches, joint-state ages).

use std::fmt;
use std::time::Duration;

/// `secs` seconds as a [`Duration`], saturating instead of panicking as
/// `Duration::from_secs_f64` does: above the largest `Duration` (and `+∞`) gives
/// `Duration::MAX`; negative values and NaN give zero. Validation bounds the user's
/// values (rates, timeouts) far inside; this keeps a bypassed check from being a panic.
///
/// ```
/// use std::time::Duration;
/// use whole_body_servo::servo::saturating_duration;
/// assert_eq!(saturating_duration(0.25), Duration::from_millis(250));
/// assert_eq!(saturating_duration(1e300), Duration::MAX);
/// assert_eq!(saturating_duration(f64::NAN), Duration::ZERO);
/// ```
#[must_use]
pub fn saturating_duration(secs: f64) -> Duration {
    match Duration::try_from_secs_f64(secs) {
        Ok(d) => d,
        Err(_) if secs > 0.0 => Duration::MAX,
        Err(_) => Duration::ZERO,
    }
}

/// A ROS time stamp (seconds since the epoch of the ROS clock: wall time, or simulated
/// time under `/use_sim_time`), stored as integer nanoseconds like ROS's `sec`/`nsec`.
///
/// [`Stamp::ZERO`] in a lookup means "the latest time all transforms on the path have
/// in common", as in tf2.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Stamp {
    nanos: u64,
}

impl Stamp {
    /// Time 0: "latest" in lookups.
    pub const ZERO: Stamp = Stamp { nanos: 0 };
    /// The largest representable time.
    pub const MAX: Stamp = Stamp { nanos: u64::MAX };

    /// A stamp from integer nanoseconds.
    #[must_use]
    pub const fn from_nanos(nanos: u64) -> Stamp {
        Stamp { nanos }
    }

    /// A stamp from ROS's `sec` and `nsec` fields.
    #[must_use]
    pub const fn from_sec_nsec(sec: u32, nsec: u32) -> Stamp {
        Stamp {
            nanos: sec as u64 * 1_000_000_000 + nsec as u64,
        }
    }

    /// A stamp from seconds, rounded to the nearest nanosecond; `None` for a negative,
    /// non-finite or out-of-range value.
    #[must_use]
    pub fn from_secs_f64(secs: f64) -> Option<Stamp> {
        let nanos = (secs * 1e9).round();
        // u64::MAX as f64 rounds up to 2^64, which is out of range, hence `<`.
        (nanos.is_finite() && nanos >= 0.0 && nanos < u64::MAX as f64).then_some(Stamp {
            nanos: nanos as u64,
        })
    }

    /// Integer nanoseconds.
    #[must_use]
    pub const fn as_nanos(self) -> u64 {
        self.nanos
    }

    /// Seconds (exact to about 0.2 µs for present-day epoch times).
    #[must_use]
    pub fn as_secs_f64(self) -> f64 {
        self.nanos as f64 * 1e-9
    }

    /// Whether this is time 0 ("latest" in lookups).
    #[must_use]
    pub const fn is_zero(self) -> bool {
        self.nanos == 0
    }

    /// `self − earlier`, or `None` when `earlier` is later than `self`.
    #[must_use]
    pub fn checked_since(self, earlier: Stamp) -> Option<Duration> {
        self.nanos
            .checked_sub(earlier.nanos)
            .map(Duration::from_nanos)
    }

    /// `self + duration`, saturating at [`Stamp::MAX`].
    #[must_use]
    pub fn saturating_add(self, duration: Duration) -> Stamp {
        let add = u64::try_from(duration.as_nanos()).unwrap_or(u64::MAX);
        Stamp {
            nanos: self.nanos.saturating_add(add),
        }
    }
}

impl fmt::Display for Stamp {
    /// Seconds with nine decimals, like tf2's messages.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}.{:09}",
            self.nanos / 1_000_000_000,
            self.nanos % 1_000_000_000
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_round_trip() {
        let stamp = Stamp::from_sec_nsec(1_700_000_000, 123_456_789);
        assert_eq!(stamp.as_nanos(), 1_700_000_000_123_456_789);
        assert_eq!(stamp.to_string(), "1700000000.123456789");
        assert_eq!(
            Stamp::from_secs_f64(1.5),
            Some(Stamp::from_nanos(1_500_000_000))
        );
        assert_eq!(Stamp::from_secs_f64(-1.0), None);
        assert_eq!(Stamp::from_secs_f64(f64::NAN), None);
        assert_eq!(Stamp::from_secs_f64(1e30), None);
        assert!(Stamp::ZERO.is_zero());
    }

    #[test]
    fn differences_and_saturation() {
        let a = Stamp::from_nanos(10);
        let b = Stamp::from_nanos(25);
        assert_eq!(b.checked_since(a), Some(Duration::from_nanos(15)));
        assert_eq!(a.checked_since(b), None);
        assert_eq!(
            Stamp::MAX.saturating_add(Duration::from_secs(1)),
            Stamp::MAX
        );
    }
}
