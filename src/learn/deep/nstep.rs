//! n-step returns (Sutton 1988; Rainbow, Hessel et al. 2018, §2 "Multi-step learning"), as
//! docs#rainbow reads them: the transition stored for step `t` carries
//! `R = r_t + gamma r_{t+1} + ... + gamma^(k-1) r_{t+k-1}`, the observation `k` steps on, and the
//! bootstrap discount `gamma^k`, where `k = n` unless the episode ends first:
//!
//! * a **termination** at step `t+j` cuts the window at `k = j + 1` and there is no bootstrap;
//! * a **truncation** (time limit) at step `t+j` cuts it at `k = j + 1` and bootstraps from the
//!   truncated state, as SB3 treats a timeout (the state is not terminal).
//!
//! Sums and powers of `gamma` are taken in f64 in step order, then stored as f32 (the replay
//! buffer's type).
//!
//! ```
//! use ftql::learn::deep::nstep::{NStepQueue, Transition, obs};
//! let t = |r: f32, next: f32, terminated: bool| Transition {
//!     obs: obs(&[0.0, 0.0]), action: 2, reward: r, next_obs: obs(&[next, 0.0]), terminated, truncated: false,
//! };
//! let mut q = NStepQueue::new(3, 0.5);
//! assert!(q.push(t(1.0, 1.0, false)).is_empty());
//! assert!(q.push(t(2.0, 2.0, false)).is_empty());
//! let out = q.push(t(4.0, 3.0, false));          // the window of the first step is full
//! assert_eq!(out.len(), 1);
//! assert_eq!(out[0].reward, 1.0 + 0.5 * 2.0 + 0.25 * 4.0);
//! assert_eq!((out[0].next_obs[0], out[0].discount, out[0].done), (3.0, 0.125, false));
//! let end = q.push(t(8.0, 4.0, true));           // a termination flushes the rest, unbootstrapped
//! assert_eq!(end.len(), 3);
//! assert_eq!(end[0].reward, 2.0 + 0.5 * 4.0 + 0.25 * 8.0);
//! assert_eq!(end[2].reward, 8.0);
//! assert!(end.iter().all(|x| x.done && x.next_obs[0] == 4.0));
//! ```

use std::collections::VecDeque;

/// The widest observation a deep learner takes (Acrobot's 6).
pub const MAX_OBS: usize = 6;

/// An observation as the learner stores it: the environment's components first, zeros after
/// (the replay buffer keeps only the environment's width).
pub type Obs = [f32; MAX_OBS];

/// `v` padded with zeros to an [`Obs`].
pub fn obs(v: &[f32]) -> Obs {
    let mut o = [0.0; MAX_OBS];
    o[..v.len()].copy_from_slice(v);
    o
}

/// One environment step as the learner sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    pub obs: Obs,
    pub action: usize,
    pub reward: f32,
    pub next_obs: Obs,
    pub terminated: bool,
    pub truncated: bool,
}

/// What the replay buffer stores for a step: the n-step reward, the observation `k` steps on,
/// whether the target bootstraps (`done` = no), and the bootstrap discount `gamma^k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NStep {
    pub obs: Obs,
    pub action: usize,
    pub reward: f32,
    pub next_obs: Obs,
    pub done: bool,
    pub discount: f32,
    /// Steps the window covers (`1..=n`).
    pub steps: usize,
}

/// One environment's last `n` steps, turned into n-step transitions as their windows close.
#[derive(Clone, Debug)]
pub struct NStepQueue {
    n: usize,
    gamma: f64,
    q: VecDeque<Transition>,
}

impl NStepQueue {
    pub fn new(n: usize, gamma: f64) -> Self {
        assert!(n >= 1, "n-step needs n >= 1");
        NStepQueue {
            n,
            gamma,
            q: VecDeque::with_capacity(n),
        }
    }

    /// Add a step; returns the transitions whose windows it closed, oldest first: one when the
    /// queue is full, every queued one when the episode ended.
    pub fn push(&mut self, t: Transition) -> Vec<NStep> {
        self.q.push_back(t);
        if t.terminated || t.truncated {
            let out = (0..self.q.len()).map(|s| self.window(s)).collect();
            self.q.clear();
            return out;
        }
        if self.q.len() == self.n {
            let out = vec![self.window(0)];
            self.q.pop_front();
            return out;
        }
        Vec::new()
    }

    /// The n-step transition of the queued step `start`.
    fn window(&self, start: usize) -> NStep {
        let first = self.q[start];
        let mut reward = 0.0f64;
        let mut discount = 1.0f64;
        let mut last = first;
        let mut steps = 0;
        for t in self.q.iter().skip(start).take(self.n) {
            reward += discount * t.reward as f64;
            discount *= self.gamma;
            last = *t;
            steps += 1;
            if t.terminated || t.truncated {
                break;
            }
        }
        NStep {
            obs: first.obs,
            action: first.action,
            reward: reward as f32,
            next_obs: last.next_obs,
            done: last.terminated,
            discount: discount as f32,
            steps,
        }
    }

    /// Steps waiting for their windows to close.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(r: f32, next: f32, terminated: bool, truncated: bool) -> Transition {
        Transition {
            obs: obs(&[next - 1.0, 0.0]),
            action: 1,
            reward: r,
            next_obs: obs(&[next, 0.0]),
            terminated,
            truncated,
        }
    }

    #[test]
    fn a_truncation_cuts_the_window_and_still_bootstraps() {
        let mut q = NStepQueue::new(3, 0.9);
        q.push(step(-1.0, 1.0, false, false));
        let out = q.push(step(-1.0, 2.0, false, true));
        assert_eq!(out.len(), 2);
        assert_eq!(out[0].reward, (-1.0 - 0.9f64) as f32);
        assert_eq!((out[0].steps, out[0].done), (2, false));
        assert_eq!(out[0].discount, (0.9f64 * 0.9) as f32);
        assert_eq!(
            out[0].next_obs[0], 2.0,
            "bootstraps from the truncated state"
        );
        assert_eq!(
            (out[1].steps, out[1].discount, out[1].reward),
            (1, 0.9, -1.0)
        );
        assert!(q.is_empty());
    }

    #[test]
    fn one_step_is_the_plain_transition() {
        let mut q = NStepQueue::new(1, 0.98);
        let out = q.push(step(-1.0, 5.0, false, false));
        assert_eq!(out.len(), 1);
        assert_eq!(
            (out[0].reward, out[0].discount, out[0].done),
            (-1.0, 0.98, false)
        );
        let out = q.push(step(-1.0, 6.0, true, false));
        assert_eq!((out[0].done, out[0].next_obs[0]), (true, 6.0));
    }

    #[test]
    fn every_step_is_stored_once_in_order() {
        let mut q = NStepQueue::new(4, 0.9);
        let mut stored = Vec::new();
        for i in 0..23 {
            let end = i == 9 || i == 22;
            stored.extend(q.push(step(i as f32, i as f32 + 1.0, end, false)));
        }
        let starts: Vec<f32> = stored.iter().map(|s| s.obs[0]).collect();
        assert_eq!(starts, (0..23).map(|i| i as f32).collect::<Vec<_>>());
        // Windows never cross the episode end after step 9.
        assert!(stored[..10].iter().all(|s| s.next_obs[0] <= 10.0));
        assert_eq!(stored[6].steps, 4);
        assert_eq!(stored[7].steps, 3);
    }
}
