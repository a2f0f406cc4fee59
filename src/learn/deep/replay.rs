//! The replay buffer (SB3's `ReplayBuffer` with `handle_timeout_termination`): a circular buffer of
//! `(obs, action, reward, next_obs, done, discount)`, struct of arrays, f32 as SB3 stores them.
//! `done` is `terminated` (no bootstrap); a step truncated by the time limit is stored with
//! `done = false`, so its target bootstraps from the stored next observation. `discount` is the
//! bootstrap factor `gamma^k` of the stored window (`gamma` for one-step transitions, docs#rainbow
//! for n-step ones, [`super::nstep`]).
//!
//! Sampling is uniform with replacement over the filled part (SB3: `randint(0, upper, size)`), one
//! draw of the replay stream per index ([`Stream::index`]), or, with prioritized replay
//! ([`Replay::prioritized`]), proportional to priority ([`super::per`]).
//!
//! ```
//! use ftql::learn::deep::nstep::{NStep, obs};
//! use ftql::learn::deep::replay::{Batch, Replay};
//! use ftql::rng::Stream;
//! let step = |x: f32, done: bool| NStep {
//!     obs: obs(&[x, 0.0]), action: 1, reward: -1.0, next_obs: obs(&[x + 0.1, 0.0]), done, discount: 0.98, steps: 1,
//! };
//! let mut r = Replay::new(2);
//! r.push(&step(0.0, false));
//! r.push(&step(0.1, false));
//! r.push(&step(0.2, true)); // overwrites the oldest
//! assert_eq!(r.len(), 2);
//! let mut b = Batch::new(4);
//! r.sample(&mut Stream::new(1), &mut b);
//! assert!(b.obs.chunks(2).all(|o| o[0] == 0.1 || o[0] == 0.2));
//! ```

use super::nstep::{MAX_OBS, NStep, obs};
use super::per::Prioritized;
use crate::rng::Stream;

#[derive(Clone, Debug)]
pub struct Replay {
    cap: usize,
    /// Observation width (the environment's).
    dim: usize,
    pos: usize,
    full: bool,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    actions: Vec<u8>,
    rewards: Vec<f32>,
    dones: Vec<f32>,
    discounts: Vec<f32>,
    per: Option<Prioritized>,
}

/// A sampled batch, contiguous for the network.
#[derive(Clone, Debug)]
pub struct Batch {
    pub size: usize,
    /// Observation width.
    pub dim: usize,
    pub obs: Vec<f32>,
    pub next_obs: Vec<f32>,
    pub actions: Vec<usize>,
    pub rewards: Vec<f32>,
    pub dones: Vec<f32>,
    pub discounts: Vec<f32>,
    /// Importance weights (prioritized replay; all 1 otherwise, and unused).
    pub weights: Vec<f32>,
    /// Whether `weights` apply (the batch came from prioritized replay).
    pub weighted: bool,
    /// Buffer slots the batch came from.
    pub slots: Vec<usize>,
}

impl Batch {
    /// A batch of Mountain Car's 2-wide observations.
    pub fn new(size: usize) -> Self {
        Self::with_dim(size, 2)
    }

    /// A batch of `dim`-wide observations.
    pub fn with_dim(size: usize, dim: usize) -> Self {
        Batch {
            size,
            dim,
            obs: vec![0.0; dim * size],
            next_obs: vec![0.0; dim * size],
            actions: vec![0; size],
            rewards: vec![0.0; size],
            dones: vec![0.0; size],
            discounts: vec![0.0; size],
            weights: vec![1.0; size],
            weighted: false,
            slots: vec![0; size],
        }
    }

    /// This batch with each observation, a toy-text task's state index, as its one-hot row
    /// `states` wide (the network's input, [`super::observe::one_hot_states`]), into `out`.
    pub fn one_hot_into(&self, states: usize, out: &mut Batch) {
        assert_eq!(self.dim, 1, "one-hot rows come from state indices");
        let n = self.size;
        super::observe::one_hot_rows(&self.obs[..n], states, &mut out.obs);
        super::observe::one_hot_rows(&self.next_obs[..n], states, &mut out.next_obs);
        out.size = n;
        out.dim = states;
        out.actions.clone_from(&self.actions);
        out.rewards.clone_from(&self.rewards);
        out.dones.clone_from(&self.dones);
        out.discounts.clone_from(&self.discounts);
        out.weights.clone_from(&self.weights);
        out.weighted = self.weighted;
        out.slots.clone_from(&self.slots);
    }
}

impl Replay {
    /// A buffer of Mountain Car's 2-wide observations.
    pub fn new(cap: usize) -> Self {
        Self::with_dim(cap, 2)
    }

    /// A buffer of `dim`-wide observations (at most [`MAX_OBS`]).
    pub fn with_dim(cap: usize, dim: usize) -> Self {
        assert!(cap > 0 && (1..=MAX_OBS).contains(&dim));
        Replay {
            cap,
            dim,
            pos: 0,
            full: false,
            obs: vec![0.0; dim * cap],
            next_obs: vec![0.0; dim * cap],
            actions: vec![0; cap],
            rewards: vec![0.0; cap],
            dones: vec![0.0; cap],
            discounts: vec![0.0; cap],
            per: None,
        }
    }

    /// A buffer with prioritized replay (`alpha`, `eps` as [`Prioritized`]), 2-wide
    /// observations.
    pub fn prioritized(cap: usize, alpha: f64, eps: f64) -> Self {
        Self::prioritized_with_dim(cap, 2, alpha, eps)
    }

    /// [`Replay::prioritized`] of `dim`-wide observations.
    pub fn prioritized_with_dim(cap: usize, dim: usize, alpha: f64, eps: f64) -> Self {
        Replay {
            per: Some(Prioritized::new(cap, alpha, eps)),
            ..Replay::with_dim(cap, dim)
        }
    }

    pub fn capacity(&self) -> usize {
        self.cap
    }

    pub fn len(&self) -> usize {
        if self.full { self.cap } else { self.pos }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Stores one transition in the next slot (overwriting the oldest when full); returns the slot.
    pub fn push(&mut self, t: &NStep) -> usize {
        let i = self.pos;
        self.write(i, t);
        self.pos += 1;
        if self.pos == self.cap {
            self.pos = 0;
            self.full = true;
        }
        i
    }

    /// Overwrites slot `i` (a transition whose reward changed, docs#finite-time-deep-learners); with prioritized
    /// replay it gets the largest priority, as a new one does.
    pub fn write(&mut self, i: usize, t: &NStep) {
        let d = self.dim;
        self.obs[d * i..d * i + d].copy_from_slice(&t.obs[..d]);
        self.next_obs[d * i..d * i + d].copy_from_slice(&t.next_obs[..d]);
        self.actions[i] = t.action as u8;
        self.rewards[i] = t.reward;
        self.dones[i] = if t.done { 1.0 } else { 0.0 };
        self.discounts[i] = t.discount;
        if let Some(p) = &mut self.per {
            p.add(i);
        }
    }

    /// What slot `i` holds (`steps` is not stored and reads 0).
    pub fn slot(&self, i: usize) -> NStep {
        NStep {
            obs: obs(&self.obs[self.dim * i..self.dim * (i + 1)]),
            action: self.actions[i] as usize,
            reward: self.rewards[i],
            next_obs: obs(&self.next_obs[self.dim * i..self.dim * (i + 1)]),
            done: self.dones[i] == 1.0,
            discount: self.discounts[i],
            steps: 0,
        }
    }

    /// The reward stored in slot `i`.
    pub fn reward(&self, i: usize) -> f32 {
        self.rewards[i]
    }

    /// Fills `b` with `b.size` transitions: uniform with replacement, or by priority with
    /// importance exponent `beta` (ignored without prioritized replay).
    pub fn sample_with(&self, stream: &mut Stream, b: &mut Batch, beta: f64) {
        let n = self.len();
        assert!(n > 0, "sampling an empty replay buffer");
        match &self.per {
            Some(p) => {
                p.sample(stream, n, beta, &mut b.slots, &mut b.weights);
                b.weighted = true;
            }
            None => {
                for k in 0..b.size {
                    b.slots[k] = stream.index(n);
                }
                b.weighted = false;
            }
        }
        for k in 0..b.size {
            let i = b.slots[k];
            let d = self.dim;
            b.obs[d * k..d * k + d].copy_from_slice(&self.obs[d * i..d * i + d]);
            b.next_obs[d * k..d * k + d].copy_from_slice(&self.next_obs[d * i..d * i + d]);
            b.actions[k] = self.actions[i] as usize;
            b.rewards[k] = self.rewards[i];
            b.dones[k] = self.dones[i];
            b.discounts[k] = self.discounts[i];
        }
    }

    /// Uniform sampling ([`Replay::sample_with`] without priorities).
    pub fn sample(&self, stream: &mut Stream, b: &mut Batch) {
        self.sample_with(stream, b, 1.0)
    }

    /// New priorities from the errors of the batch's samples, in batch order (no-op without
    /// prioritized replay).
    pub fn update_priorities(&mut self, slots: &[usize], errors: &[f32]) {
        if let Some(p) = &mut self.per {
            for (&s, &e) in slots.iter().zip(errors) {
                p.update(s, e as f64);
            }
        }
    }

    pub fn priorities(&self) -> Option<&Prioritized> {
        self.per.as_ref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circular_overwrite_and_uniform_sampling() {
        let mut r = Replay::new(3);
        for i in 0..5 {
            r.push(&NStep {
                obs: obs(&[i as f32, 0.0]),
                action: i % 3,
                reward: -(i as f32),
                next_obs: obs(&[i as f32 + 0.5, 0.0]),
                done: i == 4,
                discount: 0.5 + i as f32,
                steps: 1,
            });
        }
        // Slots hold transitions 3, 4, 2 (0 and 1 were overwritten).
        assert_eq!(r.len(), 3);
        let mut b = Batch::new(3000);
        r.sample(&mut Stream::new(5), &mut b);
        let mut counts = [0usize; 5];
        for k in 0..b.size {
            let i = b.obs[2 * k] as usize;
            counts[i] += 1;
            assert_eq!(b.rewards[k], -(i as f32));
            assert_eq!(b.next_obs[2 * k], i as f32 + 0.5);
            assert_eq!(b.actions[k], i % 3);
            assert_eq!(b.dones[k], if i == 4 { 1.0 } else { 0.0 });
            assert_eq!(b.discounts[k], 0.5 + i as f32);
        }
        assert_eq!(counts[0] + counts[1], 0);
        for c in &counts[2..] {
            assert!((900..1100).contains(c), "{counts:?}");
        }
        // The draws are the replay stream's indices, one per sample.
        let mut s = Stream::new(5);
        assert!(b.slots.iter().all(|&slot| slot == s.index(3)));
        assert!(!b.weighted);
    }
}
