//! Proportional prioritized experience replay (Schaul et al. 2016, "Prioritized Experience
//! Replay", §3.3 and Algorithm 1), as docs#rainbow reads it:
//!
//! * a slot's priority is `p = (|delta| + eps)^alpha`, `delta` the sample's TD error (for C51 its
//!   cross-entropy loss), set after every gradient step that sampled it (in batch order: a slot
//!   drawn twice keeps the later value);
//! * a new transition gets the largest priority set so far (1 before any);
//! * a batch of `k` is drawn by stratified sampling (Appendix B.2.1): the total mass is cut into `k`
//!   equal segments and one uniform draw of the replay stream falls in each, located by the
//!   [`SumTree`];
//! * importance weights `w_i = (N P(i))^-beta`, `P(i) = p_i / sum p`, `N` the filled size, are
//!   divided by the largest weight **of the batch** (as Dopamine and most implementations do;
//!   Schaul's Algorithm 1 writes `max_i w_i` without saying over what), so they are at most 1.
//!
//! Weights are computed in f64 and stored as f32.
//!
//! ```
//! use ftql::learn::deep::per::Prioritized;
//! use ftql::rng::Stream;
//! let mut p = Prioritized::new(4, 0.5, 1e-6);
//! for slot in 0..4 {
//!     p.add(slot); // each gets the largest priority so far: 1
//! }
//! p.update(0, 3.0); // (3 + 1e-6)^0.5
//! let (mut slots, mut w) = (vec![0; 4], vec![0.0; 4]);
//! p.sample(&mut Stream::new(1), 4, 1.0, &mut slots, &mut w);
//! assert_eq!(w.iter().cloned().fold(0.0, f32::max), 1.0); // normalised by the batch maximum
//! ```

use super::sum_tree::SumTree;
use crate::rng::Stream;

/// Priorities of a replay buffer's slots.
#[derive(Clone, Debug)]
pub struct Prioritized {
    tree: SumTree,
    pub alpha: f64,
    pub eps: f64,
}

impl Prioritized {
    pub fn new(capacity: usize, alpha: f64, eps: f64) -> Self {
        Prioritized {
            tree: SumTree::new(capacity),
            alpha,
            eps,
        }
    }

    /// A new (or rewritten) transition in `slot`: the largest priority so far.
    pub fn add(&mut self, slot: usize) {
        let m = self.tree.max();
        self.tree.set(slot, m);
    }

    /// After a gradient step: `(|error| + eps)^alpha`.
    pub fn update(&mut self, slot: usize, error: f64) {
        self.tree
            .set(slot, (error.abs() + self.eps).powf(self.alpha));
    }

    pub fn priority(&self, slot: usize) -> f64 {
        self.tree.get(slot)
    }

    /// Fills `slots` and `weights` (the same length, the batch) from the first `filled` slots.
    pub fn sample(
        &self,
        stream: &mut Stream,
        filled: usize,
        beta: f64,
        slots: &mut [usize],
        weights: &mut [f32],
    ) {
        let k = slots.len();
        let total = self.tree.total();
        assert!(
            filled > 0 && total > 0.0,
            "sampling an empty prioritized buffer"
        );
        let segment = total / k as f64;
        let mut w = vec![0.0f64; k];
        let mut w_max = 0.0f64;
        for j in 0..k {
            let mass = (j as f64 + stream.next_f64()) * segment;
            let i = self.tree.find(mass).min(filled - 1);
            slots[j] = i;
            let p = self.tree.get(i) / total;
            w[j] = (filled as f64 * p).powf(-beta);
            w_max = w_max.max(w[j]);
        }
        for (dst, &x) in weights.iter_mut().zip(&w) {
            *dst = (x / w_max) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn priorities_weights_and_sampling_by_hand() {
        let mut p = Prioritized::new(3, 0.5, 1e-6);
        p.add(0);
        assert_eq!(p.priority(0), 1.0);
        p.update(0, -8.0); // |delta| is used
        let want = (8.0f64 + 1e-6).sqrt();
        assert_eq!(p.priority(0), want);
        p.add(1); // the largest so far
        assert_eq!(p.priority(1), want);
        p.update(1, 0.0);
        p.add(2);
        assert_eq!(p.priority(2), want);
        // Priorities want, 1e-3, want: slot 1 is almost never drawn; with beta = 1 the weights are
        // (N P)^-1 over the batch maximum, so equal priorities give equal weights.
        let (mut slots, mut w) = (vec![0; 1000], vec![0.0; 1000]);
        p.sample(&mut Stream::new(3), 3, 1.0, &mut slots, &mut w);
        let ones = slots.iter().filter(|&&s| s == 1).count();
        assert!(ones <= 2, "{ones}");
        for (s, w) in slots.iter().zip(&w) {
            if *s != 1 {
                assert_eq!(*w, 1.0);
            }
        }
        // Stratified: with equal priorities, k = N draws hit every slot once, in order.
        let mut q = Prioritized::new(4, 0.5, 1e-6);
        (0..4).for_each(|s| q.add(s));
        let (mut slots, mut w) = (vec![0; 4], vec![0.0; 4]);
        q.sample(&mut Stream::new(9), 4, 0.4, &mut slots, &mut w);
        assert_eq!(slots, vec![0, 1, 2, 3]);
        assert!(w.iter().all(|&x| x == 1.0));
    }

    #[test]
    fn weights_follow_the_formula() {
        // Priorities 1 and 3 (alpha 1): P = 1/4, 3/4; N = 2; beta 0.5:
        // w = (2/4)^-0.5 = 1.414.., (6/4)^-0.5 = 0.816..; normalised by the batch's max.
        let mut p = Prioritized::new(2, 1.0, 0.5);
        p.add(0);
        p.add(1);
        p.update(0, 0.5);
        p.update(1, 2.5);
        let (mut slots, mut w) = (vec![0; 2], vec![0.0; 2]);
        p.sample(&mut Stream::new(1), 2, 0.5, &mut slots, &mut w);
        // Segments [0, 2) and [2, 4): the first holds slot 0 up to mass 1, the second slot 1.
        assert_eq!(slots[1], 1);
        let w1 = (1.5f64.powf(-0.5) / 0.5f64.powf(-0.5)) as f32;
        if slots[0] == 0 {
            assert_eq!(w, vec![1.0, w1]);
        } else {
            assert_eq!(w, vec![1.0, 1.0]);
        }
    }
}
