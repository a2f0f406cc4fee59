//! The replay buffer (SB3's `ReplayBuffer` with `handle_timeout_termination`): a circular buffer of
//! `(obs, action, reward, next_obs, terminated)`, struct of arrays, f32 as SB3 stores them. A step
//! truncated by the time limit is stored with `terminated = false`, so its target bootstraps from
//! the stored next observation (the last of the episode, not the next episode's first).
//!
//! Sampling is uniform with replacement over the filled part (SB3: `randint(0, upper, size)`), one
//! draw of the replay stream per index ([`Stream::index`]).
//!
//! ```
//! use ftql::learn::deep::replay::{Batch, Replay};
//! use ftql::rng::Stream;
//! let mut r = Replay::new(2);
//! r.push([0.0, 0.0], 1, -1.0, [0.1, 0.0], false);
//! r.push([0.1, 0.0], 2, -1.0, [0.2, 0.0], false);
//! r.push([0.2, 0.0], 0, -1.0, [0.3, 0.0], true); // overwrites the oldest
//! assert_eq!(r.len(), 2);
//! let mut b = Batch::new(4);
//! r.sample(&mut Stream::new(1), &mut b);
//! assert!(b.obs.chunks(2).all(|o| o[0] == 0.1 || o[0] == 0.2));
//! ```

use crate::rng::Stream;

#[derive(Clone, Debug)]
pub struct Replay {
    cap: usize,
    pos: usize,
    full: bool,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    actions: Vec<u8>,
    rewards: Vec<f32>,
    dones: Vec<f32>,
}

/// A sampled batch, contiguous for the network.
#[derive(Clone, Debug)]
pub struct Batch {
    pub size: usize,
    pub obs: Vec<f32>,
    pub next_obs: Vec<f32>,
    pub actions: Vec<usize>,
    pub rewards: Vec<f32>,
    pub dones: Vec<f32>,
    /// Buffer slots the batch came from.
    pub slots: Vec<usize>,
}

impl Batch {
    pub fn new(size: usize) -> Self {
        Batch {
            size,
            obs: vec![0.0; 2 * size],
            next_obs: vec![0.0; 2 * size],
            actions: vec![0; size],
            rewards: vec![0.0; size],
            dones: vec![0.0; size],
            slots: vec![0; size],
        }
    }
}

impl Replay {
    pub fn new(cap: usize) -> Self {
        assert!(cap > 0);
        Replay {
            cap,
            pos: 0,
            full: false,
            obs: vec![0.0; 2 * cap],
            next_obs: vec![0.0; 2 * cap],
            actions: vec![0; cap],
            rewards: vec![0.0; cap],
            dones: vec![0.0; cap],
        }
    }

    pub fn len(&self) -> usize {
        if self.full { self.cap } else { self.pos }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Stores one transition in the next slot (overwriting the oldest when full); returns the slot.
    pub fn push(
        &mut self,
        obs: [f32; 2],
        action: usize,
        reward: f32,
        next_obs: [f32; 2],
        terminated: bool,
    ) -> usize {
        let i = self.pos;
        self.obs[2 * i..2 * i + 2].copy_from_slice(&obs);
        self.next_obs[2 * i..2 * i + 2].copy_from_slice(&next_obs);
        self.actions[i] = action as u8;
        self.rewards[i] = reward;
        self.dones[i] = if terminated { 1.0 } else { 0.0 };
        self.pos += 1;
        if self.pos == self.cap {
            self.pos = 0;
            self.full = true;
        }
        i
    }

    /// Fills `b` with `b.size` transitions drawn uniformly with replacement.
    pub fn sample(&self, stream: &mut Stream, b: &mut Batch) {
        let n = self.len();
        assert!(n > 0, "sampling an empty replay buffer");
        for k in 0..b.size {
            let i = stream.index(n);
            b.slots[k] = i;
            b.obs[2 * k..2 * k + 2].copy_from_slice(&self.obs[2 * i..2 * i + 2]);
            b.next_obs[2 * k..2 * k + 2].copy_from_slice(&self.next_obs[2 * i..2 * i + 2]);
            b.actions[k] = self.actions[i] as usize;
            b.rewards[k] = self.rewards[i];
            b.dones[k] = self.dones[i];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circular_overwrite_and_uniform_sampling() {
        let mut r = Replay::new(3);
        for i in 0..5 {
            r.push(
                [i as f32, 0.0],
                i % 3,
                -(i as f32),
                [i as f32 + 0.5, 0.0],
                i == 4,
            );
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
        }
        assert_eq!(counts[0] + counts[1], 0);
        for c in &counts[2..] {
            assert!((900..1100).contains(c), "{counts:?}");
        }
        // The draws are the replay stream's indices, one per sample.
        let mut s = Stream::new(5);
        assert!(b.slots.iter().all(|&slot| slot == s.index(3)));
    }
}
