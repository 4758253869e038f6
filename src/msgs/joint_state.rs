//! Merging `sensor_msgs/JointState` messages into the middleware-free
//! [`JointStateCache`].

use crate::msgs::sensor_msgs::JointState;
use crate::servo::Stamp;
use crate::servo::joint_state_cache::{JointStateCache, JointStateError};

impl JointStateCache {
    /// Merges a `sensor_msgs/JointState`, stamped with its `header.stamp`, or with
    /// `received` when that is zero (publishers that leave it unset).
    ///
    /// # Errors
    /// As [`Self::update`].
    pub fn update_from_msg(
        &mut self,
        message: &JointState,
        received: Stamp,
    ) -> Result<(), JointStateError> {
        let stamp = match Stamp::from_ros(message.header.stamp) {
            stamp if stamp.is_zero() => received,
            stamp => stamp,
        };
        self.update(&message.name, &message.position, &message.velocity, stamp)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_without_stamp_use_the_receive_time() {
        let at = Stamp::from_nanos;
        let mut cache = JointStateCache::new();
        let mut message = JointState {
            name: vec!["a".to_owned()],
            position: vec![0.3],
            ..JointState::default()
        };
        cache.update_from_msg(&message, at(5_000_000_000)).unwrap();
        assert_eq!(cache.get("a").unwrap().stamp, at(5_000_000_000));
        message.header.stamp = at(4_500_000_000).to_ros();
        cache.update_from_msg(&message, at(5_000_000_000)).unwrap();
        assert_eq!(cache.get("a").unwrap().stamp, at(4_500_000_000));
    }
}
