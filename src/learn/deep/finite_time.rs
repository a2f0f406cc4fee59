//! Finite-time deep learners (`ft-dqn`, `ft-rainbow`; docs#finite-time-deep-learners, the paper's future work):
//! the learner plus Algorithm 2's end-of-episode check ([`FtState::end_episode`], the tabular
//! check's own code and options) on the episode return.
//!
//! When the check fires, its correction `delta = eta (R_hat - R_t)` goes into the rewards the
//! replay buffer holds, not into a table: the episode's last step gets `+delta` (`target = last`)
//! or every step `+delta / T` (`target = episode`). The episode's n-step windows are then rebuilt
//! from the changed one-step rewards by the same [`NStepQueue`] arithmetic that built them, and
//! every stored transition whose window changed is rewritten with the largest priority, so the
//! learner trains on the data it would have seen had the reward been that from the start. Steps
//! of the episode the circular buffer has already overwritten are gone and stay gone.
//!
//! ```
//! use ftql::learn::FiniteTime;
//! use ftql::learn::deep::finite_time::EpisodeLog;
//! use ftql::learn::deep::nstep::{NStepQueue, Transition};
//! use ftql::learn::deep::replay::Replay;
//! use ftql::learn::ftql::FtState;
//! let ft = FiniteTime::paper(1.0);
//! let (mut replay, mut log, mut st) = (Replay::new(100), EpisodeLog::default(), FtState::default());
//! st.r_ref = Some(-200.0);
//! let mut q = NStepQueue::new(1, 0.98);
//! for k in 0..3 {
//!     let t = Transition { obs: [0.0; 6], action: 0, reward: -1.0, next_obs: [0.0; 6],
//!                          terminated: false, truncated: k == 2 };
//!     log.step(t);
//!     for w in q.push(t) {
//!         let slot = replay.push(&w);
//!         log.stored(w, slot);
//!     }
//! }
//! // A return no better than the reference: dV = 0 is not below -k V^r, so the check fires.
//! let fired = log.end_episode(&ft, &mut st, -200.0, 1, 0.98, &mut replay);
//! assert!(fired.is_some());
//! // R_ref -200, R* 200, k 1: R_hat = -200 + 1/sqrt(2); delta = 0.2 (R_hat - R_t), on the last step.
//! let delta = 0.2 * (-200.0 + 1.0 / 2f64.sqrt() + 200.0);
//! assert_eq!(replay.reward(2), (-1.0f64 + delta) as f32);
//! assert_eq!(replay.reward(1), -1.0);
//! ```

use super::nstep::{NStep, NStepQueue, Transition};
use super::replay::Replay;
use crate::learn::ftql::{Correction, FtState};
use crate::learn::{FiniteTime, Target};

/// The current episode as the buffer holds it: its one-step transitions and, for each, the
/// n-step window stored for it and where.
#[derive(Clone, Debug, Default)]
pub struct EpisodeLog {
    steps: Vec<Transition>,
    stored: Vec<(NStep, usize, u64)>,
    /// Transitions pushed into the buffer so far (all episodes).
    pushed: u64,
}

impl EpisodeLog {
    /// A step of the episode, as it came from the environment.
    pub fn step(&mut self, t: Transition) {
        self.steps.push(t);
    }

    /// A window the learner pushed into `slot` (they come in step order).
    pub fn stored(&mut self, w: NStep, slot: usize) {
        self.stored.push((w, slot, self.pushed));
        self.pushed += 1;
    }

    /// Algorithm 2's check for the episode that just ended (every window of it is stored, since
    /// an episode's end flushes the n-step queue), its correction applied to the buffer; the log
    /// is then cleared for the next episode.
    pub fn end_episode(
        &mut self,
        ft: &FiniteTime,
        state: &mut FtState,
        ret: f64,
        n_step: usize,
        gamma: f64,
        replay: &mut Replay,
    ) -> Option<Correction> {
        let c = state.end_episode(ft, ret, self.steps.len() as u32);
        if let Some(c) = &c {
            self.apply(c, n_step, gamma, replay);
        }
        self.steps.clear();
        self.stored.clear();
        c
    }

    fn apply(&mut self, c: &Correction, n_step: usize, gamma: f64, replay: &mut Replay) {
        let last = self.steps.len().saturating_sub(1);
        for (i, t) in self.steps.iter_mut().enumerate() {
            if c.target == Target::Episode || i == last {
                t.reward = (t.reward as f64 + c.per_pair) as f32;
            }
        }
        let mut q = NStepQueue::new(n_step, gamma);
        let rebuilt: Vec<NStep> = self.steps.iter().flat_map(|&t| q.push(t)).collect();
        debug_assert_eq!(rebuilt.len(), self.stored.len());
        let oldest_kept = self.pushed.saturating_sub(replay.capacity() as u64);
        for (new, &(old, slot, at)) in rebuilt.iter().zip(&self.stored) {
            if at >= oldest_kept && *new != old {
                replay.write(slot, new);
            }
        }
    }
}
