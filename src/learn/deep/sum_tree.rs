//! The sum tree of prioritized experience replay (Schaul et al. 2016, "Prioritized Experience
//! Replay", §3.3 and Appendix B.2.1): a complete binary tree over the buffer's slots whose every
//! node holds the sum of its children, so that sampling a slot with probability proportional to
//! its priority, and updating a priority, each take O(log N). Rainbow (docs#rainbow) samples
//! through it.
//!
//! Sums are kept in f64 and always recomputed from the children (never adjusted by differences),
//! so a tree's totals depend only on its current priorities, not on the order of updates.
//!
//! ```
//! use ftql::learn::deep::sum_tree::SumTree;
//! let mut t = SumTree::new(4);
//! for (i, p) in [1.0, 2.0, 3.0, 4.0].into_iter().enumerate() {
//!     t.set(i, p);
//! }
//! assert_eq!(t.total(), 10.0);
//! // Prefix sums 1, 3, 6, 10: a draw of 0.5 falls in slot 0, 3.0 in slot 2, 9.99 in slot 3.
//! assert_eq!(t.find(0.5), 0);
//! assert_eq!(t.find(3.0), 2);
//! assert_eq!(t.find(9.99), 3);
//! assert_eq!(t.max(), 4.0);
//! ```

/// Priorities of `capacity` slots in a binary tree (leaves padded to a power of two with zeros).
#[derive(Clone, Debug)]
pub struct SumTree {
    /// `nodes[1]` is the root; the leaves are `nodes[leaves..leaves + capacity]`.
    nodes: Vec<f64>,
    leaves: usize,
    capacity: usize,
    /// The largest priority ever set (new transitions get it, docs#rainbow).
    max_seen: f64,
}

impl SumTree {
    pub fn new(capacity: usize) -> Self {
        assert!(capacity > 0, "a sum tree needs at least one slot");
        let leaves = capacity.next_power_of_two();
        SumTree {
            nodes: vec![0.0; 2 * leaves],
            leaves,
            capacity,
            max_seen: 0.0,
        }
    }

    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Set slot `i`'s priority (finite, >= 0) and recompute the sums above it.
    pub fn set(&mut self, i: usize, priority: f64) {
        assert!(i < self.capacity, "slot {i} of {}", self.capacity);
        assert!(
            priority.is_finite() && priority >= 0.0,
            "priority {priority} must be finite and >= 0"
        );
        let mut k = self.leaves + i;
        self.nodes[k] = priority;
        self.max_seen = self.max_seen.max(priority);
        while k > 1 {
            k /= 2;
            self.nodes[k] = self.nodes[2 * k] + self.nodes[2 * k + 1];
        }
    }

    pub fn get(&self, i: usize) -> f64 {
        self.nodes[self.leaves + i]
    }

    /// The sum of every priority.
    pub fn total(&self) -> f64 {
        self.nodes[1]
    }

    /// The largest priority ever set (1.0 before any, so the first transition has one).
    pub fn max(&self) -> f64 {
        if self.max_seen > 0.0 {
            self.max_seen
        } else {
            1.0
        }
    }

    /// The slot whose prefix-sum interval holds `mass` in `[0, total)`: the smallest `i` with
    /// `p_0 + ... + p_i > mass`. Slots with priority 0 are never returned while the total is
    /// positive; a `mass` at or past the total (rounding) returns the last slot with priority.
    pub fn find(&self, mass: f64) -> usize {
        let mut m = mass.max(0.0);
        let mut k = 1;
        while k < self.leaves {
            let left = self.nodes[2 * k];
            if m < left || self.nodes[2 * k + 1] == 0.0 {
                k *= 2;
            } else {
                m -= left;
                k = 2 * k + 1;
            }
        }
        let i = k - self.leaves;
        if self.nodes[k] > 0.0 || self.total() == 0.0 {
            return i.min(self.capacity - 1);
        }
        // Rounding walked into an empty leaf: the last slot with priority before it.
        (0..i).rev().find(|&j| self.get(j) > 0.0).unwrap_or(i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Stream;

    /// The smallest i with prefix sum > mass, by a plain scan.
    fn scan(p: &[f64], mass: f64) -> usize {
        let mut acc = 0.0;
        for (i, &x) in p.iter().enumerate() {
            acc += x;
            if acc > mass {
                return i;
            }
        }
        p.len() - 1
    }

    #[test]
    fn find_agrees_with_a_prefix_scan_and_totals_with_a_sum() {
        let mut s = Stream::new(3);
        for cap in [1, 2, 3, 5, 8, 13, 100] {
            let mut t = SumTree::new(cap);
            let mut p = vec![0.0; cap];
            for round in 0..200 {
                let i = s.index(cap);
                // Dyadic priorities: every prefix sum is exact, so the scan is an exact reference.
                p[i] = (s.index(9) as f64) * 0.25;
                t.set(i, p[i]);
                let total: f64 = p.iter().sum();
                assert_eq!(t.total(), total, "cap {cap} round {round}");
                if total > 0.0 {
                    for _ in 0..20 {
                        let m = (s.index(1 << 20) as f64 / (1 << 20) as f64) * total;
                        let got = t.find(m);
                        assert_eq!(got, scan(&p, m), "cap {cap} mass {m} p {p:?}");
                        assert!(p[got] > 0.0);
                    }
                }
            }
        }
    }

    #[test]
    fn sampling_frequencies_follow_the_priorities() {
        let mut t = SumTree::new(3);
        for (i, p) in [1.0, 0.0, 3.0].into_iter().enumerate() {
            t.set(i, p);
        }
        let mut s = Stream::new(1);
        let mut counts = [0usize; 3];
        let n = 40_000;
        for _ in 0..n {
            counts[t.find(s.next_f64() * t.total())] += 1;
        }
        assert_eq!(counts[1], 0, "a zero priority is never drawn");
        let share = counts[0] as f64 / n as f64;
        assert!((share - 0.25).abs() < 0.01, "{share}");
        assert_eq!(t.max(), 3.0);
        assert_eq!(SumTree::new(2).max(), 1.0);
    }
}
