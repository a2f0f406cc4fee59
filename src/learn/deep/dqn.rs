//! The DQN family (Mnih et al. 2015; Double: van Hasselt et al. 2016; Dueling: Wang et al. 2016;
//! Rainbow: Hessel et al. 2018),
//! with the training loop of Stable-Baselines3's `DQN` (`off_policy_algorithm.py`, `dqn.py`),
//! step for step:
//!
//! 1. act: a uniform random action while `t < learning_starts`; then epsilon-greedy with SB3's
//!    order of draws (`u < epsilon` explores, then a fresh draw picks the action);
//! 2. step the environment, `t += 1`, store `(obs, a, r, next_obs, terminated)`; at an episode's end
//!    record it and reset (one draw of the environment stream for the start position);
//! 3. SB3's `_on_step`: a hard target copy when `t % target_update_interval == 0`, then
//!    `epsilon = linear(t / total_steps)`;
//! 4. every `train_freq` steps, once `t > learning_starts`: `gradient_steps` updates, each on
//!    `batch_size` uniform samples: `y = r + (1 - terminated) gamma Q_target(s', a*)` with
//!    `a* = argmax Q_target(s')` (plain) or `argmax Q_online(s')` (double), Huber loss on
//!    `Q_online(s, a)`, global-norm clipping, Adam.
//!
//! Rainbow's parts change these steps where they are switched on (docs#rainbow): step 2 stores
//! the n-step window of each step once it closes ([`NStepQueue`]); step 4 samples by priority and
//! sets the sampled slots' priorities from their errors ([`super::per`]), and computes C51's
//! projected target and weighted cross-entropy ([`super::c51`]) instead of the Huber loss; noisy
//! nets draw fresh noise for each gradient step (online, then target) and for each step where the
//! network acts. With a finite-time check (`ft-dqn`, `ft-rainbow`), each episode's end runs
//! Algorithm 2's check on its return and corrects the stored rewards ([`super::finite_time`]).
//!
//! Random streams (docs#deep-random-streams): [`Stream::split`] of the seed into environment, network
//! initialisation, replay sampling, noise and evaluation streams.
//!
//! ```
//! use ftql::learn::deep::{DeepConfig, dqn};
//! let cfg = DeepConfig { total_steps: 2000, net: vec![8], eval_episodes: 0, ..DeepConfig::zoo() };
//! let (a, b) = (dqn::run(&cfg, 3), dqn::run(&cfg, 3));
//! assert_eq!(a.params, b.params); // one seed, one result
//! ```

use super::DeepConfig;
use super::eval::{self, EvalResult};
use super::finite_time::EpisodeLog;
use super::nstep::{NStepQueue, Transition};
use super::replay::{Batch, Replay};
use crate::learn::EpisodeRecord;
use crate::learn::ftql::FtState;
use crate::metrics::WindowMetrics;
use crate::rng::{Stream, unit_to_index};
use std::time::Instant;

pub use super::observe::{DeepEnv, ObsScaler, input, scale_obs};
pub use super::trainer::{StepStats, Trainer, argmax, net_spec};

/// Everything one deep learner's run produced.
#[derive(Clone, Debug)]
pub struct DeepRunOutput {
    pub seed: u64,
    pub episodes: Vec<EpisodeRecord>,
    pub metrics: WindowMetrics,
    pub steps_to_first_success: Option<u64>,
    pub wall_ns_to_first_success: Option<u64>,
    pub total_steps: u64,
    pub gradient_steps: u64,
    pub wall_ns: u64,
    pub eval: Option<EvalResult>,
    /// The online network's final parameters.
    pub params: Vec<f32>,
}

impl DeepRunOutput {
    pub fn returns(&self) -> Vec<f64> {
        self.episodes.iter().map(|e| e.ret).collect()
    }
}

/// Train one learner with `seed`. The config must have been validated.
pub fn run(cfg: &DeepConfig, seed: u64) -> DeepRunOutput {
    run_with_progress(cfg, seed, &mut |_| {})
}

/// [`run`], calling `progress(steps_done)` every 1000 environment steps (for progress bars).
///
/// Denormal floats are flushed to zero for the whole run (FTZ/DAZ, restored afterwards; this
/// thread only). Adam's first moment of a parameter whose gradient stays zero (a dead ReLU unit)
/// decays into the denormal range and sticks at the smallest denormal, where every operation on it
/// costs a micro-code assist: with denormals kept, the zoo's training ran 1.4x slower (5.33 s vs
/// 3.81 s for 8000 steps). Values below 1.2e-38 become 0, which no result here can see; the
/// environment's f64 state is never near the denormal range (below 2.2e-308), so it is unchanged.
pub fn run_with_progress(
    cfg: &DeepConfig,
    seed: u64,
    progress: &mut dyn FnMut(u64),
) -> DeepRunOutput {
    // SAFETY: only the FTZ/DAZ bits of this thread's MXCSR change, for the closure's duration; no
    // code in it relies on denormal results.
    unsafe { no_denormals::no_denormals(|| train(cfg, seed, progress)) }
}

fn train(cfg: &DeepConfig, seed: u64, progress: &mut dyn FnMut(u64)) -> DeepRunOutput {
    crate::with_env!(cfg.env, E => train_on::<E>(cfg, seed, progress))
}

// One piece, longer than a screen: SB3's `learn` loop with its steps in SB3's order (the
// module docs' list), each a call; split further, the steps' shared state (replay, queue,
// streams, schedules) would travel through a dozen arguments.
fn train_on<E: DeepEnv>(
    cfg: &DeepConfig,
    seed: u64,
    progress: &mut dyn FnMut(u64),
) -> DeepRunOutput {
    debug_assert!(cfg.validate().is_ok());
    let start = Instant::now();
    let [mut env_s, mut init_s, mut replay_s, mut noise_s, mut eval_s] = Stream::split::<5>(seed);
    let mut tr = Trainer::new(Trainer::init(cfg, &mut init_s), cfg);
    let dim = E::SPEC.obs_names.len();
    let mut replay = if cfg.per {
        Replay::prioritized_with_dim(cfg.buffer_size, dim, cfg.per_alpha, cfg.per_eps)
    } else {
        Replay::with_dim(cfg.buffer_size, dim)
    };
    let mut batch = Batch::with_dim(cfg.batch_size, dim);
    let env = E::from_deep(cfg);
    let scaler = ObsScaler::new(&env, cfg.obs_scale);
    let rewards = env.rewards();
    let max_steps = env.settings().max_steps;
    let mut queue = NStepQueue::new(cfg.n_step as usize, cfg.gamma);
    let mut log = EpisodeLog::default();
    let mut ft_state = FtState::default();

    let mut records = Vec::new();
    let mut first: Option<(u64, u64)> = None;
    let mut epsilon = 0.0; // SB3's exploration_rate before its first _on_step
    let mut t = 0u64;
    let mut gradient_steps = 0u64;
    let mut ret = 0.0f64;
    let mut state = env.reset(|| env_s.next_f64());
    let mut steps = 0u32;
    let mut obs = input(&env, &state, &scaler);
    let max_episodes = cfg.episodes.unwrap_or(u32::MAX);

    while t < cfg.total_steps && (records.len() as u32) < max_episodes {
        // Warm-up: random without an epsilon draw (SB3's `_sample_action`); then `u < epsilon`
        // explores (SB3's `predict`), drawing the action afresh. Noisy nets draw their noise
        // only when the network acts.
        let a = if t < cfg.learning_starts
            || (epsilon > 0.0 || !cfg.noisy) && env_s.next_f64() < epsilon
        {
            unit_to_index(env_s.next_f64(), E::N_ACTIONS)
        } else {
            tr.act(&obs, cfg.noisy.then_some(&mut noise_s))
        };
        // The dynamics' draw (a toy-text task's outcome) comes after the action's, from the
        // environment stream; the continuous tasks' deep defaults draw none.
        let dyn_u = env.dynamics_noisy().then(|| env_s.next_f64());
        state = env.step(&state, a, dyn_u);
        steps += 1;
        t += 1;
        let terminated = env.terminated(&state);
        // docs#mountain-car: a step that terminates is never also reported as truncated.
        let truncated = !terminated && steps >= max_steps;
        let reward = env.reward(&state, terminated, rewards);
        ret += reward;
        let next = input(&env, &state, &scaler);
        let step = Transition {
            obs,
            action: a,
            reward: reward as f32,
            next_obs: next,
            terminated,
            truncated,
        };
        if cfg.ft.is_some() {
            log.step(step);
        }
        for w in queue.push(step) {
            let slot = replay.push(&w);
            if cfg.ft.is_some() {
                log.stored(w, slot);
            }
        }
        if terminated || truncated {
            let success = env.success(ret, terminated, steps);
            if first.is_none() && success {
                first = Some((t, start.elapsed().as_nanos() as u64));
            }
            let fired = cfg.ft.as_ref().map(|ft| {
                let c = log.end_episode(
                    ft,
                    &mut ft_state,
                    ret,
                    cfg.n_step as usize,
                    cfg.gamma,
                    &mut replay,
                );
                c.is_some()
            });
            records.push(EpisodeRecord {
                episode: records.len() as u32 + 1,
                ret,
                steps,
                epsilon,
                ft_fired: fired.unwrap_or(false),
                r_ref: ft_state.r_ref.filter(|_| cfg.ft.is_some()),
                success,
            });
            ret = 0.0;
            state = env.reset(|| env_s.next_f64());
            steps = 0;
            obs = input(&env, &state, &scaler);
        } else {
            obs = next;
        }
        if t.is_multiple_of(cfg.target_update_interval) {
            tr.update_target();
        }
        epsilon = cfg.epsilon_at(t);
        if t.is_multiple_of(cfg.train_freq) && t > cfg.learning_starts && !replay.is_empty() {
            let beta = cfg.beta_at(t);
            for _ in 0..cfg.gradient_steps_per_train() {
                replay.sample_with(&mut replay_s, &mut batch, beta);
                tr.step(&batch, cfg.noisy.then_some(&mut noise_s));
                replay.update_priorities(&batch.slots, tr.errors());
                gradient_steps += 1;
            }
        }
        if t.is_multiple_of(1000) {
            progress(t);
        }
    }
    let eval = (cfg.eval_episodes > 0).then(|| eval::greedy(cfg, &mut tr, &mut eval_s));
    let successes: Vec<bool> = records.iter().map(|r| r.success).collect();
    DeepRunOutput {
        seed,
        metrics: WindowMetrics::from_successes(&successes, cfg.window),
        episodes: records,
        steps_to_first_success: first.map(|f| f.0),
        wall_ns_to_first_success: first.map(|f| f.1),
        total_steps: t,
        gradient_steps,
        wall_ns: start.elapsed().as_nanos() as u64,
        eval,
        params: tr.params,
    }
}
