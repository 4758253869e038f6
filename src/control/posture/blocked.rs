//! The plans found blocked for the current goal (a damper row held the arm on its
//! way), which the planner does not plan again.

use super::max_abs_diff;

/// How many blocked plans are remembered (the oldest is forgotten first).
const CAPACITY: usize = 8;

/// A plan nearer than this to a blocked one (max-norm, rad or m) counts as blocked.
pub(super) const NEAR: f64 = 0.1;

/// A ring of the last [`CAPACITY`] blocked arm targets, pre-allocated: remembering
/// one allocates nothing.
#[derive(Debug, Clone)]
pub(super) struct BlockedPlans {
    plans: Vec<Vec<f64>>,
    len: usize,
    next: usize,
}

impl BlockedPlans {
    /// Room for [`CAPACITY`] targets of `dof` joints.
    pub(super) fn new(dof: usize) -> Self {
        Self {
            plans: vec![vec![0.0; dof]; CAPACITY],
            len: 0,
            next: 0,
        }
    }

    /// Remembers `target` (forgetting the oldest when full).
    pub(super) fn push(&mut self, target: &[f64]) {
        let slot = &mut self.plans[self.next];
        slot.clear();
        slot.extend_from_slice(target);
        self.next = (self.next + 1) % CAPACITY;
        self.len = (self.len + 1).min(CAPACITY);
    }

    /// Forgets every plan (the goal moved).
    pub(super) fn clear(&mut self) {
        self.len = 0;
        self.next = 0;
    }

    /// Whether `target` is within [`NEAR`] of a remembered plan.
    pub(super) fn contains(&self, target: &[f64]) -> bool {
        self.plans[..self.len]
            .iter()
            .any(|b| max_abs_diff(b, target) < NEAR)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_oldest_plan_is_forgotten_first() {
        let mut b = BlockedPlans::new(2);
        for k in 0..=CAPACITY {
            b.push(&[k as f64, 0.0]);
        }
        assert!(!b.contains(&[0.0, 0.0]), "the first was forgotten");
        for k in 1..=CAPACITY {
            assert!(b.contains(&[k as f64 + 0.5 * NEAR, 0.0]), "{k}");
        }
        assert!(!b.contains(&[1.0 + 2.0 * NEAR, 0.0]));
        b.clear();
        assert!(!b.contains(&[1.0, 0.0]));
    }
}
