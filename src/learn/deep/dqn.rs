//! The DQN family (Mnih et al. 2015; Double: van Hasselt et al. 2016; Dueling: Wang et al. 2016),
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
//! Random streams (SPEC-DEEP D8): [`Stream::split`] of the seed into environment, network
//! initialisation, replay sampling, noise (unused here) and evaluation streams.
//!
//! ```
//! use ftql::learn::deep::{DeepConfig, dqn};
//! let cfg = DeepConfig { total_steps: 2000, net: vec![8], eval_episodes: 0, ..DeepConfig::zoo() };
//! let (a, b) = (dqn::run(&cfg, 3), dqn::run(&cfg, 3));
//! assert_eq!(a.params, b.params); // one seed, one result
//! ```

use super::eval::{self, EvalResult};
use super::replay::{Batch, Replay};
use super::{DeepConfig, ObsScale};
use crate::engine::EpisodeRecord;
use crate::env::{Action, MountainCar};
use crate::metrics::{WindowMetrics, is_success};
use crate::nn::loss::{clip_grad_norm, huber};
use crate::nn::{Adam, Net, NetSpec, Workspace, forward_with};
use crate::rng::Stream;
use std::time::Instant;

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

/// The network input for an observation (SPEC-DEEP D2).
pub fn scale_obs(obs: [f32; 2], scale: ObsScale) -> [f32; 2] {
    match scale {
        ObsScale::None => obs,
        ObsScale::Unit => {
            let (lo, hi) = ([-1.2f32, -0.07], [0.6f32, 0.07]);
            std::array::from_fn(|i| (obs[i] - lo[i]) / (hi[i] - lo[i]) * 2.0 - 1.0)
        }
    }
}

/// Argmax with ties to the lowest index (PyTorch's and numpy's argmax).
#[inline]
pub fn argmax(q: &[f32]) -> usize {
    let mut best = 0;
    for (i, &v) in q.iter().enumerate().skip(1) {
        if v > q[best] {
            best = i;
        }
    }
    best
}

/// What one gradient step reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepStats {
    pub loss: f32,
    pub grad_norm: f32,
}

/// The networks, the optimiser and the scratch space of one learner: everything a gradient step
/// touches, and nothing of the environment loop.
#[derive(Clone, Debug)]
pub struct Trainer {
    pub online: Net,
    pub target: Vec<f32>,
    pub adam: Adam,
    pub gamma: f32,
    pub double: bool,
    pub max_grad_norm: f32,
    ws: Workspace,
    ws_target: Workspace,
    grads: Vec<f32>,
    y: Vec<f32>,
    d_out: Vec<f32>,
}

impl Trainer {
    pub fn new(online: Net, cfg: &DeepConfig) -> Self {
        let spec = online.spec.clone();
        let batch = cfg.batch_size;
        Trainer {
            target: online.params.clone(),
            adam: Adam::new(spec.n_params, cfg.lr as f32, cfg.adam_eps as f32),
            gamma: cfg.gamma as f32,
            double: cfg.double,
            max_grad_norm: cfg.max_grad_norm as f32,
            ws: Workspace::new(&spec, batch),
            ws_target: Workspace::new(&spec, batch),
            grads: vec![0.0; spec.n_params],
            y: vec![0.0; batch],
            d_out: vec![0.0; batch * spec.outputs],
            online,
        }
    }

    /// The TD targets of the last [`Trainer::step`].
    pub fn targets(&self) -> &[f32] {
        &self.y
    }

    /// One gradient step on `b` (SB3 `DQN.train`'s loop body).
    pub fn step(&mut self, b: &Batch) -> StepStats {
        let spec = &self.online.spec;
        let (n, na) = (b.size, spec.outputs);
        let q_next = forward_with(spec, &self.target, &b.next_obs, n, &mut self.ws_target);
        if self.double {
            let q_on = self.online.forward(&b.next_obs, n, &mut self.ws);
            for k in 0..n {
                let a = argmax(&q_on[k * na..(k + 1) * na]);
                self.y[k] = q_next[k * na + a];
            }
        } else {
            for k in 0..n {
                let row = &q_next[k * na..(k + 1) * na];
                self.y[k] = row[argmax(row)];
            }
        }
        for k in 0..n {
            // PyTorch's order: rewards + ((1 - dones) * gamma) * next_q, in f32.
            self.y[k] = b.rewards[k] + ((1.0 - b.dones[k]) * self.gamma) * self.y[k];
        }
        let q = self.online.forward(&b.obs, n, &mut self.ws);
        let chosen: Vec<f32> = (0..n).map(|k| q[k * na + b.actions[k]]).collect();
        let (loss, dl) = huber(&chosen, &self.y[..n]);
        self.d_out[..n * na].fill(0.0);
        for (k, &d) in dl.iter().enumerate() {
            self.d_out[k * na + b.actions[k]] = d;
        }
        self.online.backward(
            &b.obs,
            n,
            &mut self.ws,
            &self.d_out[..n * na],
            &mut self.grads,
        );
        let grad_norm = clip_grad_norm(&mut self.grads, self.max_grad_norm);
        self.adam.step(&mut self.online.params, &self.grads);
        StepStats { loss, grad_norm }
    }
}

/// The network shape a config trains: input 2, the hidden widths, 3 actions.
pub fn net_spec(cfg: &DeepConfig) -> NetSpec {
    NetSpec::new(2, &cfg.net, crate::learn::N_ACTIONS, cfg.dueling)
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
    debug_assert!(cfg.validate().is_ok());
    let start = Instant::now();
    let [mut env_s, mut init_s, mut replay_s, _noise_s, mut eval_s] = Stream::split::<5>(seed);
    let spec = net_spec(cfg);
    let mut tr = Trainer::new(Net::init(&spec, &mut init_s), cfg);
    let mut act_ws = Workspace::new(&spec, 1);
    let mut replay = Replay::new(cfg.buffer_size);
    let mut batch = Batch::new(cfg.batch_size);
    let mut env = MountainCar::new(cfg.env_params());

    let mut records = Vec::new();
    let mut first: Option<(u64, u64)> = None;
    let mut epsilon = 0.0; // SB3's exploration_rate before its first _on_step
    let mut t = 0u64;
    let mut gradient_steps = 0u64;
    let mut ret = 0.0f64;
    let mut obs = scale_obs(env.reset(env_s.next_f64()), cfg.obs_scale);
    let max_episodes = cfg.episodes.unwrap_or(u32::MAX);

    while t < cfg.total_steps && (records.len() as u32) < max_episodes {
        // Warm-up: random without an epsilon draw (SB3's `_sample_action`); then `u < epsilon`
        // explores (SB3's `predict`), drawing the action afresh.
        let a = if t < cfg.learning_starts || env_s.next_f64() < epsilon {
            env_s.action()
        } else {
            argmax(tr.online.forward(&obs, 1, &mut act_ws))
        };
        let out = env.step(Action::from_index(a).expect("action in 0..3"));
        t += 1;
        ret += out.reward;
        let next = scale_obs(out.observation, cfg.obs_scale);
        replay.push(obs, a, out.reward as f32, next, out.terminated);
        if out.terminated || out.truncated {
            if first.is_none() && is_success(ret) {
                first = Some((t, start.elapsed().as_nanos() as u64));
            }
            records.push(EpisodeRecord {
                episode: records.len() as u32 + 1,
                ret,
                steps: env.steps(),
                epsilon,
                ft_fired: false,
                r_ref: None,
            });
            ret = 0.0;
            obs = scale_obs(env.reset(env_s.next_f64()), cfg.obs_scale);
        } else {
            obs = next;
        }
        if t.is_multiple_of(cfg.target_update_interval) {
            tr.target.copy_from_slice(&tr.online.params);
        }
        epsilon = cfg.epsilon_at(t);
        if t.is_multiple_of(cfg.train_freq) && t > cfg.learning_starts {
            for _ in 0..cfg.gradient_steps {
                replay.sample(&mut replay_s, &mut batch);
                tr.step(&batch);
                gradient_steps += 1;
            }
        }
        if t.is_multiple_of(1000) {
            progress(t);
        }
    }
    let eval = (cfg.eval_episodes > 0).then(|| eval::greedy(cfg, &tr.online, &mut eval_s));
    let returns: Vec<f64> = records.iter().map(|r| r.ret).collect();
    DeepRunOutput {
        seed,
        metrics: WindowMetrics::from_returns(&returns, cfg.window),
        episodes: records,
        steps_to_first_success: first.map(|f| f.0),
        wall_ns_to_first_success: first.map(|f| f.1),
        total_steps: t,
        gradient_steps,
        wall_ns: start.elapsed().as_nanos() as u64,
        eval,
        params: tr.online.params,
    }
}
