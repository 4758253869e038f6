//! [`Stamp`] ⇄ `rosrust::Time` (the stamp type itself is middleware-free, in
//! [`crate::servo`]).

use crate::servo::Stamp;

impl Stamp {
    /// A ROS time (`rosrust::Time`, `sec`/`nsec`) as a stamp.
    #[must_use]
    pub fn from_ros(time: rosrust::Time) -> Stamp {
        Stamp::from_sec_nsec(time.sec, time.nsec)
    }

    /// This stamp as a ROS time (saturating at the largest ROS time, year 2106).
    #[must_use]
    pub fn to_ros(self) -> rosrust::Time {
        let nsec = (self.as_nanos() % 1_000_000_000) as u32;
        match u32::try_from(self.as_nanos() / 1_000_000_000) {
            Ok(sec) => rosrust::Time { sec, nsec },
            Err(_) => rosrust::Time {
                sec: u32::MAX,
                nsec: 999_999_999,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ros_times_round_trip() {
        let stamp = Stamp::from_sec_nsec(1_700_000_000, 123_456_789);
        let ros = stamp.to_ros();
        assert_eq!((ros.sec, ros.nsec), (1_700_000_000, 123_456_789));
        assert_eq!(Stamp::from_ros(ros), stamp);
        assert_eq!(Stamp::MAX.to_ros().sec, u32::MAX);
    }
}
