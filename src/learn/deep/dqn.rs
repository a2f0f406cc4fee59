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
//! Rainbow's parts change these steps where they are switched on (SPEC-DEEP D5): step 2 stores
//! the n-step window of each step once it closes ([`NStepQueue`]); step 4 samples by priority and
//! sets the sampled slots' priorities from their errors ([`super::per`]), and computes C51's
//! projected target and weighted cross-entropy ([`super::c51`]) instead of the Huber loss; noisy
//! nets draw fresh noise for each gradient step (online, then target) and for each step where the
//! network acts. With a finite-time check (`ft-dqn`, `ft-rainbow`), each episode's end runs
//! Algorithm 2's check on its return and corrects the stored rewards ([`super::finite_time`]).
//!
//! Random streams (SPEC-DEEP D8): [`Stream::split`] of the seed into environment, network
//! initialisation, replay sampling, noise and evaluation streams.
//!
//! ```
//! use ftql::learn::deep::{DeepConfig, dqn};
//! let cfg = DeepConfig { total_steps: 2000, net: vec![8], eval_episodes: 0, ..DeepConfig::zoo() };
//! let (a, b) = (dqn::run(&cfg, 3), dqn::run(&cfg, 3));
//! assert_eq!(a.params, b.params); // one seed, one result
//! ```

use super::c51::{Support, cross_entropy, project_with};
use super::eval::{self, EvalResult};
use super::finite_time::EpisodeLog;
use super::nstep::{self, MAX_OBS, NStepQueue, Obs, Transition};
use super::replay::{Batch, Replay};
use super::{DeepConfig, ObsScale};
use crate::engine::EpisodeRecord;
use crate::env::Environment;
use crate::learn::ftql::FtState;
use crate::metrics::WindowMetrics;
use crate::nn::loss::{clip_grad_norm, huber_weighted};
use crate::nn::net::backward_with;
use crate::nn::noisy::{Noise, NoisyNet};
use crate::nn::{Adam, Net, NetSpec, Workspace, forward_with};
use crate::rng::{Stream, unit_to_index};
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

/// The network input for an observation (SPEC-DEEP D2): as it is, or its box mapped to [-1, 1]
/// in f32 (Mountain Car's observation space; another environment's grid box,
/// [`Environment::grid_bounds`]).
#[derive(Clone, Copy, Debug)]
pub struct ObsScaler {
    scale: ObsScale,
    dim: usize,
    lo: Obs,
    hi: Obs,
}

impl ObsScaler {
    pub fn new<E: Environment>(env: &E, scale: ObsScale) -> Self {
        let b = env.grid_bounds();
        let mut lo = [0.0; MAX_OBS];
        let mut hi = [0.0; MAX_OBS];
        for i in 0..E::OBS_NAMES.len() {
            lo[i] = b.low[i] as f32;
            hi[i] = b.high[i] as f32;
        }
        ObsScaler {
            scale,
            dim: E::OBS_NAMES.len(),
            lo,
            hi,
        }
    }

    /// Mountain Car's.
    pub fn mountaincar(scale: ObsScale) -> Self {
        Self::new(&crate::env::Params::default(), scale)
    }

    /// The input for an observation (its first `dim` components).
    pub fn apply(&self, obs: &[f32]) -> Obs {
        let mut o = nstep::obs(&obs[..self.dim]);
        if self.scale == ObsScale::Unit {
            for ((x, lo), hi) in o.iter_mut().zip(self.lo).zip(self.hi).take(self.dim) {
                *x = (*x - lo) / (hi - lo) * 2.0 - 1.0;
            }
        }
        o
    }

    pub fn dim(&self) -> usize {
        self.dim
    }
}

/// Mountain Car's network input for an observation (SPEC-DEEP D2).
pub fn scale_obs(obs: [f32; 2], scale: ObsScale) -> [f32; 2] {
    let o = ObsScaler::mountaincar(scale).apply(&obs);
    [o[0], o[1]]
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
///
/// `params` is the online network's flat vector: the plain layout of `spec`, then, with noisy
/// nets, the sigma blocks ([`NoisyNet`]). Its first `spec.n_params` values are the mean network
/// (the network itself without noise), which acting without noise and evaluation use.
#[derive(Clone, Debug)]
pub struct Trainer {
    pub spec: NetSpec,
    pub params: Vec<f32>,
    /// The target network's parameters; change them through [`Trainer::update_target`] once
    /// training has started (a noisy target caches its noiseless layers).
    pub target: Vec<f32>,
    pub adam: Adam,
    pub gamma: f32,
    pub double: bool,
    pub max_grad_norm: f32,
    pub noisy: Option<NoisyNet>,
    /// The C51 support and its atoms.
    pub support: Option<(Support, Vec<f32>)>,
    noise: Option<(Noise, Noise)>,
    /// Whether `eff`'s (`eff_target`'s) noiseless layers still equal the means they were
    /// copied from, so that a new noise draw rewrites only the noisy layers.
    eff_fresh: bool,
    eff_target_fresh: bool,
    eff: Vec<f32>,
    eff_target: Vec<f32>,
    ws: Workspace,
    ws_target: Workspace,
    grads: Vec<f32>,
    d_eff: Vec<f32>,
    y: Vec<f32>,
    d_out: Vec<f32>,
    errors: Vec<f32>,
    pmf: Vec<f32>,
    on_pmf: Vec<f32>,
    projected: Vec<f32>,
    q: Vec<f32>,
}

/// The weights a pass runs on: this step's noisy draw `eff`, or the plain layout's part of the
/// parameter vector `full` (the means, which are the whole network without noise).
fn weights_in_use<'a>(noisy: bool, eff: &'a [f32], full: &'a [f32], n_plain: usize) -> &'a [f32] {
    if noisy { eff } else { &full[..n_plain] }
}

/// Softmax of each action's logits (C51), in place into `pmf`; PyTorch's max-subtracted form.
fn softmax_rows(logits: &[f32], atoms: usize, pmf: &mut [f32]) {
    for (row, out) in logits.chunks_exact(atoms).zip(pmf.chunks_exact_mut(atoms)) {
        let m = row.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let mut sum = 0.0f32;
        for (o, &x) in out.iter_mut().zip(row) {
            *o = (x - m).exp();
            sum += *o;
        }
        for o in out.iter_mut() {
            *o /= sum;
        }
    }
}

/// Each action's mean under its distribution: `q[a] = sum_z z pmf[a][z]`.
fn means(pmf: &[f32], z: &[f32], q: &mut [f32]) {
    for (qa, row) in q.iter_mut().zip(pmf.chunks_exact(z.len())) {
        *qa = z.iter().zip(row).map(|(z, p)| z * p).sum();
    }
}

impl Trainer {
    /// A trainer for a network of shape [`net_spec`]`(cfg)` with online parameters `params`
    /// ([`Trainer::init`] draws them); the target starts as a copy.
    pub fn new(params: Vec<f32>, cfg: &DeepConfig) -> Self {
        let spec = net_spec(cfg);
        let noisy = cfg
            .noisy
            .then(|| NoisyNet::new(spec.clone(), cfg.noisy_layers));
        let n_all = noisy.as_ref().map_or(spec.n_params, |n| n.n_params);
        assert_eq!(params.len(), n_all, "parameter count of the network");
        let batch = cfg.batch_size;
        let support = cfg.support().map(|s| (s, s.z()));
        Trainer {
            target: params.clone(),
            adam: Adam::new(n_all, cfg.lr as f32, cfg.adam_eps as f32),
            gamma: cfg.gamma as f32,
            double: cfg.double,
            max_grad_norm: cfg.max_grad_norm as f32,
            noise: noisy.as_ref().map(|n| (Noise::new(n), Noise::new(n))),
            eff_fresh: false,
            eff_target_fresh: false,
            eff: vec![0.0; if noisy.is_some() { spec.n_params } else { 0 }],
            eff_target: vec![0.0; if noisy.is_some() { spec.n_params } else { 0 }],
            d_eff: vec![0.0; if noisy.is_some() { spec.n_params } else { 0 }],
            ws: Workspace::new(&spec, batch.max(1)),
            ws_target: Workspace::new(&spec, batch.max(1)),
            grads: vec![0.0; n_all],
            y: vec![0.0; batch],
            d_out: vec![0.0; batch * spec.outputs],
            errors: vec![0.0; batch],
            pmf: vec![0.0; batch.max(1) * spec.outputs],
            on_pmf: vec![
                0.0;
                if cfg.c51 && cfg.double {
                    batch * spec.outputs
                } else {
                    0
                }
            ],
            projected: vec![0.0; if cfg.c51 { batch * spec.atoms } else { 0 }],
            q: vec![0.0; batch * spec.actions],
            support,
            noisy,
            params,
            spec,
        }
    }

    /// The initial online parameters: PyTorch's `nn.Linear` initialisation ([`Net::init`]), and
    /// with noisy nets the sigmas ([`NoisyNet::init`]).
    pub fn init(cfg: &DeepConfig, stream: &mut Stream) -> Vec<f32> {
        let spec = net_spec(cfg);
        if cfg.noisy {
            NoisyNet::new(spec, cfg.noisy_layers).init(stream, cfg.noisy_sigma0)
        } else {
            Net::init(&spec, stream).params
        }
    }

    /// The hard target update: the target becomes a copy of the online parameters.
    pub fn update_target(&mut self) {
        self.target.copy_from_slice(&self.params);
        self.eff_target_fresh = false;
    }

    /// The mean network (no noise): what evaluation runs.
    pub fn mean_net(&self) -> Net {
        Net::from_params(&self.spec, self.params[..self.spec.n_params].to_vec())
    }

    /// The TD targets of the last [`Trainer::step`] (scalar heads).
    pub fn targets(&self) -> &[f32] {
        &self.y
    }

    /// Each sample's error in the last [`Trainer::step`]: `|y - Q(s, a)|`, or C51's
    /// cross-entropy; prioritized replay sets priorities from them.
    pub fn errors(&self) -> &[f32] {
        &self.errors
    }

    /// The greedy action for one observation. With noisy nets `noise` gives a fresh draw for
    /// this step; without it (evaluation) the mean network acts.
    pub fn act(&mut self, obs: &[f32], noise: Option<&mut Stream>) -> usize {
        let spec = &self.spec;
        let p: &[f32] = match (&self.noisy, noise) {
            (Some(net), Some(stream)) => {
                let (on, _) = self.noise.as_mut().expect("noise buffers");
                on.sample(net, stream);
                if self.eff_fresh {
                    net.effective_noisy(&self.params, on, &mut self.eff);
                } else {
                    net.effective(&self.params, on, &mut self.eff);
                    self.eff_fresh = true;
                }
                &self.eff
            }
            _ => &self.params[..spec.n_params],
        };
        let out = forward_with(spec, p, &obs[..spec.input], 1, &mut self.ws);
        match &self.support {
            None => argmax(out),
            Some((_, z)) => {
                let na = spec.actions;
                softmax_rows(out, z.len(), &mut self.pmf[..spec.outputs]);
                means(&self.pmf[..spec.outputs], z, &mut self.q[..na]);
                argmax(&self.q[..na])
            }
        }
    }

    /// One gradient step on `b` (SB3 `DQN.train`'s loop body, with Rainbow's parts as switched
    /// on). With noisy nets `noise` resamples the online and then the target network's noise
    /// for this batch.
    pub fn step(&mut self, b: &Batch, noise: Option<&mut Stream>) -> StepStats {
        if let (Some(net), Some(stream)) = (&self.noisy, noise) {
            let (on, tg) = self.noise.as_mut().expect("noise buffers");
            on.sample(net, stream);
            tg.sample(net, stream);
            net.effective(&self.params, on, &mut self.eff);
            if self.eff_target_fresh {
                net.effective_noisy(&self.target, tg, &mut self.eff_target);
            } else {
                net.effective(&self.target, tg, &mut self.eff_target);
                self.eff_target_fresh = true;
            }
        }
        let n_plain = self.spec.n_params;
        let noisy = self.noisy.is_some();
        let (n, na) = (b.size, self.spec.outputs);
        let loss = match self.support.take() {
            None => self.scalar_loss(b, noisy),
            Some(sup) => {
                let l = self.c51_loss(b, noisy, &sup);
                self.support = Some(sup);
                l
            }
        };
        let spec = &self.spec;
        if let (Some(net), Some((on, _))) = (&self.noisy, &self.noise) {
            backward_with(
                spec,
                &self.eff,
                &b.obs,
                n,
                &mut self.ws,
                &self.d_out[..n * na],
                &mut self.d_eff,
            );
            net.grads(&self.d_eff, on, &mut self.grads);
        } else {
            backward_with(
                spec,
                &self.params[..n_plain],
                &b.obs,
                n,
                &mut self.ws,
                &self.d_out[..n * na],
                &mut self.grads,
            );
        }
        let grad_norm = clip_grad_norm(&mut self.grads, self.max_grad_norm);
        self.adam.step(&mut self.params, &self.grads);
        self.eff_fresh = false;
        StepStats { loss, grad_norm }
    }

    /// Scalar heads: the TD target, the (weighted) Huber loss, its gradient into `d_out`.
    fn scalar_loss(&mut self, b: &Batch, noisy: bool) -> f32 {
        let spec = &self.spec;
        let (n, na) = (b.size, spec.outputs);
        let online = weights_in_use(noisy, &self.eff, &self.params, spec.n_params);
        let target = weights_in_use(noisy, &self.eff_target, &self.target, spec.n_params);
        let q_next = forward_with(spec, target, &b.next_obs, n, &mut self.ws_target);
        if self.double {
            let q_on = forward_with(spec, online, &b.next_obs, n, &mut self.ws);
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
            // PyTorch's order: rewards + ((1 - dones) * gamma) * next_q, in f32; gamma^k for an
            // n-step window (the stored discount, gamma itself for one step).
            self.y[k] = b.rewards[k] + ((1.0 - b.dones[k]) * b.discounts[k]) * self.y[k];
        }
        let q = forward_with(spec, online, &b.obs, n, &mut self.ws);
        let chosen: Vec<f32> = (0..n).map(|k| q[k * na + b.actions[k]]).collect();
        for ((e, &y), &c) in self.errors.iter_mut().zip(&self.y[..n]).zip(&chosen) {
            *e = (y - c).abs();
        }
        let weights = b.weighted.then(|| &b.weights[..n]);
        let (loss, dl) = huber_weighted(&chosen, &self.y[..n], weights);
        self.d_out[..n * na].fill(0.0);
        for (k, &d) in dl.iter().enumerate() {
            self.d_out[k * na + b.actions[k]] = d;
        }
        loss
    }

    /// C51: the projected target distribution of the chosen next action, the cross-entropy of
    /// the online distribution of the taken action, averaged over the batch (weighted under
    /// prioritized replay), its gradient into `d_out`.
    fn c51_loss(&mut self, b: &Batch, noisy: bool, (sup, z): &(Support, Vec<f32>)) -> f32 {
        let spec = &self.spec;
        let (n, no, na, nz) = (b.size, spec.outputs, spec.actions, spec.atoms);
        let online = weights_in_use(noisy, &self.eff, &self.params, spec.n_params);
        let target = weights_in_use(noisy, &self.eff_target, &self.target, spec.n_params);
        let logits_next = forward_with(spec, target, &b.next_obs, n, &mut self.ws_target);
        softmax_rows(logits_next, nz, &mut self.pmf[..n * no]);
        if self.double {
            // The online network's distribution picks the action; the target's values it.
            let lo = forward_with(spec, online, &b.next_obs, n, &mut self.ws);
            softmax_rows(lo, nz, &mut self.on_pmf[..n * no]);
            means(&self.on_pmf[..n * no], z, &mut self.q[..n * na]);
        } else {
            let pmf = &self.pmf[..n * no];
            means(pmf, z, &mut self.q[..n * na]);
        }
        let targets = &mut self.projected[..n * nz];
        for k in 0..n {
            let a = argmax(&self.q[k * na..(k + 1) * na]);
            project_with(
                sup,
                z,
                &self.pmf[k * no + a * nz..k * no + (a + 1) * nz],
                b.rewards[k],
                b.discounts[k],
                b.dones[k] == 1.0,
                &mut targets[k * nz..(k + 1) * nz],
            );
        }
        let logits = forward_with(spec, online, &b.obs, n, &mut self.ws);
        self.d_out[..n * no].fill(0.0);
        let mut loss = 0.0f32;
        for k in 0..n {
            let at = k * no + b.actions[k] * nz;
            let ce = cross_entropy(
                &logits[at..at + nz],
                &targets[k * nz..(k + 1) * nz],
                &mut self.d_out[at..at + nz],
            );
            self.errors[k] = ce;
            // Each sample's share of the batch mean, times its importance weight.
            let w = if b.weighted { b.weights[k] } else { 1.0 };
            loss += w * ce;
            let scale = w / n as f32;
            for g in &mut self.d_out[at..at + nz] {
                *g *= scale;
            }
        }
        loss / n as f32
    }
}

/// The network shape a config trains: the environment's observation width (Mountain Car 2), the
/// hidden widths, its actions (each with `atoms` logits under C51).
pub fn net_spec(cfg: &DeepConfig) -> NetSpec {
    let atoms = if cfg.c51 { cfg.atoms as usize } else { 1 };
    NetSpec::distributional(
        cfg.env.obs_dims(),
        &cfg.net,
        cfg.env.n_actions(),
        atoms,
        cfg.dueling,
    )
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

/// The environment a deep config trains on: Mountain Car with its goal reward, the others as
/// Gymnasium registers them; the config's trigonometry.
pub trait DeepEnv: Environment {
    fn from_deep(cfg: &DeepConfig) -> Self;
}

impl DeepEnv for crate::env::Params {
    fn from_deep(cfg: &DeepConfig) -> Self {
        cfg.env_params()
    }
}

impl DeepEnv for crate::env::cartpole::CartPole {
    fn from_deep(cfg: &DeepConfig) -> Self {
        Self::default().with_trig(cfg.cos)
    }
}

impl DeepEnv for crate::env::acrobot::Acrobot {
    fn from_deep(cfg: &DeepConfig) -> Self {
        Self::default().with_trig(cfg.cos)
    }
}

/// The observation as the network takes it.
pub(crate) fn input<E: Environment>(env: &E, state: &E::State, scaler: &ObsScaler) -> Obs {
    let obs = env.observe(state);
    let mut o = [0.0f32; MAX_OBS];
    for (x, &v) in o.iter_mut().zip(obs.as_ref()) {
        *x = v as f32;
    }
    scaler.apply(&o)
}

fn train_on<E: DeepEnv>(
    cfg: &DeepConfig,
    seed: u64,
    progress: &mut dyn FnMut(u64),
) -> DeepRunOutput {
    debug_assert!(cfg.validate().is_ok());
    let start = Instant::now();
    let [mut env_s, mut init_s, mut replay_s, mut noise_s, mut eval_s] = Stream::split::<5>(seed);
    let mut tr = Trainer::new(Trainer::init(cfg, &mut init_s), cfg);
    let dim = E::OBS_NAMES.len();
    let mut replay = if cfg.per {
        Replay::prioritized_with_dim(cfg.buffer_size, dim, cfg.per_alpha, cfg.per_eps)
    } else {
        Replay::with_dim(cfg.buffer_size, dim)
    };
    let mut batch = Batch::with_dim(cfg.batch_size, dim);
    let env = E::from_deep(cfg);
    let scaler = ObsScaler::new(&env, cfg.obs_scale);
    let (step_reward, goal_reward) = env.rewards();
    let max_steps = env.max_steps();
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
        state = env.step(&state, a, None);
        steps += 1;
        t += 1;
        let terminated = env.terminated(&state);
        // SPEC §1: a step that terminates is never also reported as truncated.
        let truncated = !terminated && steps >= max_steps;
        let reward = if terminated { goal_reward } else { step_reward };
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
