//! [`lock`]: the one way the ROS adapters lock the state they share with rosrust's
//! callback threads.

use std::sync::{Mutex, MutexGuard, PoisonError};

/// Locks `m`, also after a panic in another holder: the adapters' shared state (joint
/// cache, tf buffer, node core, simulated world) is left consistent between statements
/// by every writer, and a node that stopped commanding because one callback panicked
/// would be worse than one that goes on.
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}
