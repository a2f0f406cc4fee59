//! Every task as `gymnasium.vector.SyncVectorEnv` of `gymnasium.make(...)` gives it, for the
//! Python package's vector envs: sub-env `i` seeded with `seed + i` (numpy's PCG64,
//! [`crate::numpy_random`]), Gymnasium's reset (`np_random.uniform(low, high, size=...)`,
//! Acrobot's cast to float32), the `TimeLimit` of `make` (truncated on the limit's step even when
//! it also terminated, as Gymnasium; ftql's engines report such a step as terminated only), and
//! Gymnasium 1.x's two autoreset modes. Sub-envs are stepped in parallel chunks.
//!
//! - `exact`: each sub-env stepped by the scalar reference with the C library's trigonometry:
//!   bit for bit Gymnasium's states, rewards and flags;
//! - `fast`: blocks of 8 sub-envs on SIMD lanes ([`LaneEnv::step_lanes`], the shared
//!   polynomial trigonometry), the resets scalar; sub-env by sub-env where Gymnasium draws more
//!   than one number a step (Taxi's fickle passenger).
//!
//! One detail stays in Python: Acrobot's reset observation is numpy's *float32* cos and sin of
//! the float32 start state, which differ from the correctly rounded values in about 1 input in
//! 10^5 (measured over every float32 in [0, 0.1]). Each step reports which sub-envs reset
//! ([`VectorEnvs::step`]'s `reset` mask) and [`VectorEnvs::states`] their states, so the Python
//! class computes those rows with numpy itself; every other observation is the f64 observation
//! cast to f32, as Gymnasium computes it after a step.
//!
//! ```
//! use ftql::env::cartpole::CartPole;
//! use ftql::env::vector_gym::{Autoreset, Mode, VectorEnvs};
//! let mut v = VectorEnvs::new(CartPole::default(), 3, Mode::Exact, Autoreset::NextStep, 500);
//! let mut obs = vec![0f32; 3 * 4];
//! v.reset(Some(0), None, &mut obs);
//! // gymnasium.make("CartPole-v1").reset(seed=0)[0][0] == np.float32(0.013696169)
//! assert_eq!(obs[0], 0.013696169);
//! ```

use super::CosKind;
use super::discrete;
use super::spec::{Environment, LaneEnv, Vector};
use crate::numpy_random::Pcg64;
use crate::simd::Lanes;
use rayon::prelude::*;
use wide::f64x8;

/// A seed from the operating system's entropy, as numpy's `SeedSequence()` without a seed draws
/// one (128 bits).
pub fn entropy_seed() -> u128 {
    use std::collections::hash_map::RandomState;
    use std::hash::{BuildHasher, Hasher};
    let mut a = RandomState::new().build_hasher();
    a.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0),
    );
    let mut b = RandomState::new().build_hasher();
    b.write_u64(a.finish());
    (a.finish() as u128) << 64 | b.finish() as u128
}

/// How a vector env resets its sub-envs (Gymnasium 1.x `AutoresetMode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Autoreset {
    /// The step after an episode ends resets that sub-env (its action is ignored, reward 0, flags
    /// false): Gymnasium's default.
    NextStep,
    /// The ending step resets at once; the last observation goes to `final_obs`.
    SameStep,
}

/// Exact (the C library's trigonometry, sub-env by sub-env) or fast (the shared polynomial on
/// SIMD lanes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Exact,
    Fast,
}

/// What a step writes, one entry (or one observation row) per sub-env, borrowed from the
/// caller's arrays.
pub struct StepOut<'a> {
    pub obs: &'a mut [f32],
    pub rewards: &'a mut [f64],
    pub terminated: &'a mut [bool],
    pub truncated: &'a mut [bool],
    /// SameStep only: the observation before the reset, and whether the sub-env ended. Empty
    /// slices in NextStep mode (the env then writes into its own scratch).
    pub final_obs: &'a mut [f32],
    pub ended: &'a mut [bool],
}

/// Sub-envs per parallel chunk: large enough to amortise a rayon task, small enough for L1/L2.
const CHUNK: usize = 2048;

/// What the vector env needs beyond [`LaneEnv`]: Gymnasium's `options={"low", "high"}` reset
/// box for every state component, which every environment has.
pub trait GymReset: LaneEnv {
    fn with_reset_bounds(self, low: f64, high: f64) -> Self;
}

impl<E: LaneEnv> GymReset for E {
    fn with_reset_bounds(mut self, low: f64, high: f64) -> Self {
        let mut s = self.settings();
        let n = s.start.dims();
        s.start.set_low(&vec![low; n]);
        s.start.set_high(&vec![high; n]);
        self.set_settings(s);
        self
    }
}

/// Gymnasium's reset drawn from its own generator: a toy-text task's
/// [`DiscreteTask::gym_reset`](super::model::DiscreteTask::gym_reset), else the reset fed by `rng`.
fn gym_reset<E: Environment>(env: &E, rng: &mut Pcg64) -> E::State {
    match env.as_discrete() {
        Some(d) => state_from(&discrete::start_state(d.gym_reset(rng))),
        None => env.reset(|| rng.random()),
    }
}

/// Gymnasium's step drawn from its own generator: a toy-text task's
/// [`DiscreteTask::gym_step`](super::model::DiscreteTask::gym_step), else the step with one
/// `random()` when the dynamics are noisy.
fn gym_step<E: Environment>(env: &E, s: &E::State, action: usize, rng: &mut Pcg64) -> E::State {
    match env.as_discrete() {
        Some(d) => state_from(&discrete::state_after(&d.gym_step(
            s.as_ref()[0] as usize,
            action,
            rng,
        ))),
        None => {
            let u = env.dynamics_noisy().then(|| rng.random());
            env.step(s, action, u)
        }
    }
}

/// Whether Gymnasium's step draws more than the lanes' one `u` (a hidden part of the state, Taxi's
/// fickle passenger): the sub-envs then step one by one.
fn draws_more<E: Environment>(env: &E) -> bool {
    env.as_discrete()
        .is_some_and(|d| d.observations() != d.states())
}

/// A toy-text state (`discrete`'s four values) as `S`.
fn state_from<S: Vector<f64>>(x: &[f64; 4]) -> S {
    let mut s = S::splat(0.0);
    s.as_mut().copy_from_slice(x);
    s
}

/// Sub-envs per block: the fast step's lanes (`f64x8`).
const L: usize = 8;
// A parallel chunk is whole blocks.
const _: () = assert!(CHUNK.is_multiple_of(L));

/// What a sub-env's reset or noisy step reads, and no other step.
#[derive(Clone, Copy, Debug)]
struct Cold<S> {
    /// SameStep: the state the sub-env ended in, before its reset (the toy-text tasks' final
    /// `info["prob"]` is read from it).
    last: S,
    rng: Pcg64,
}

/// Eight sub-envs. Their states are kept on lanes (sub-env `k`'s is lane `k` of each component),
/// as the fast step reads and writes them: a block steps in place, with no gather or scatter.
/// What every step touches comes first and together (Mountain Car's 21 bytes a sub-env), the
/// generators after: at 65536 sub-envs a fast step streams 1.4 MB, not the 6.3 MB of whole
/// sub-envs.
struct Block<E: LaneEnv> {
    lanes: E::LaneState<f64x8>,
    /// Steps since each sub-env's reset.
    elapsed: [u32; L],
    /// NextStep: the sub-env ended on the previous step and resets on this one.
    pending: [bool; L],
    cold: [Cold<E::State>; L],
}

impl<E: LaneEnv> Block<E> {
    fn new() -> Self {
        let zero = E::State::splat(0.0);
        Block {
            lanes: E::LaneState::<f64x8>::splat(f64x8::splat(0.0)),
            elapsed: [0; L],
            pending: [false; L],
            cold: [Cold {
                last: zero,
                rng: Pcg64::from_seed(0),
            }; L],
        }
    }

    /// Sub-env `k`'s state.
    fn state(&self, k: usize) -> E::State {
        let mut s = E::State::splat(0.0);
        for (x, v) in s.as_mut().iter_mut().zip(self.lanes.as_ref()) {
            *x = v.as_array()[k];
        }
        s
    }

    fn set_state(&mut self, k: usize, s: &E::State) {
        for (v, &x) in self.lanes.as_mut().iter_mut().zip(s.as_ref()) {
            v.as_mut_array()[k] = x;
        }
    }
}

/// `num_envs` sub-envs of `E` with Gymnasium's vector semantics.
pub struct VectorEnvs<E: GymReset> {
    env: E,
    mode: Mode,
    autoreset: Autoreset,
    limit: u32,
    num_envs: usize,
    /// `num_envs` sub-envs in blocks of [`L`]; the last block's lanes past `num_envs` are unused.
    blocks: Vec<Block<E>>,
    /// Where NextStep mode's unused `final_obs`/`ended` go.
    scratch_obs: Vec<f32>,
    scratch_ended: Vec<bool>,
}

impl<E: GymReset> VectorEnvs<E> {
    /// `env`'s parameters (Gymnasium's defaults are `E::default()`); `mode` sets the trigonometry.
    pub fn new(env: E, num_envs: usize, mode: Mode, autoreset: Autoreset, limit: u32) -> Self {
        let trig = match mode {
            Mode::Exact => CosKind::Libm,
            Mode::Fast => CosKind::Poly,
        };
        VectorEnvs {
            env: super::with_trig(env, trig),
            mode,
            autoreset,
            limit,
            num_envs,
            blocks: (0..num_envs.div_ceil(L)).map(|_| Block::new()).collect(),
            scratch_obs: Vec::new(),
            scratch_ended: Vec::new(),
        }
    }

    pub fn num_envs(&self) -> usize {
        self.num_envs
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        E::SPEC.obs_names.len()
    }

    /// Every sub-env's state, row-major `num_envs x state components`.
    pub fn states(&self) -> Vec<f64> {
        (0..self.num_envs)
            .flat_map(|j| self.blocks[j / L].state(j % L).as_ref().to_vec())
            .collect()
    }

    /// SameStep: the state each sub-env ended in at its last end, row-major as
    /// [`states`](Self::states) (zeros before a sub-env's first end).
    pub fn final_states(&self) -> Vec<f64> {
        (0..self.num_envs)
            .flat_map(|j| self.blocks[j / L].cold[j % L].last.as_ref().to_vec())
            .collect()
    }

    /// `reset(seed=s, options={"low": l, "high": h})`: sub-env `i` seeded with `s + i` (each from
    /// entropy without a seed); the bounds apply to this reset only, as `SyncVectorEnv` passes
    /// options to this call and none to autoresets.
    pub fn reset(&mut self, seed: Option<u128>, bounds: Option<(f64, f64)>, obs: &mut [f32]) {
        let env = match bounds {
            Some((l, h)) => self.env.with_reset_bounds(l, h),
            None => self.env,
        };
        let d = self.obs_dim();
        for i in 0..self.num_envs {
            let (block, k) = (&mut self.blocks[i / L], i % L);
            let s = match seed {
                Some(s) => s.wrapping_add(i as u128),
                None => entropy_seed(),
            };
            block.cold[k].rng = Pcg64::from_seed(s);
            let state = gym_reset(&env, &mut block.cold[k].rng);
            block.elapsed[k] = 0;
            block.pending[k] = false;
            block.set_state(k, &state);
            write_obs(&self.env, &state, &mut obs[d * i..d * (i + 1)]);
        }
    }

    /// One step of every sub-env (`actions[i]` in `0..N_ACTIONS`, checked by the caller), in
    /// parallel chunks of sub-envs. `reset[i]` is set for the sub-envs whose observation this
    /// step is a reset's.
    pub fn step(&mut self, actions: &[i64], out: StepOut<'_>, reset: &mut [bool]) {
        let n = self.num_envs();
        let d = self.obs_dim();
        assert!(actions.len() == n && out.obs.len() == d * n && reset.len() == n);
        let (final_obs, ended) = if out.final_obs.is_empty() {
            self.scratch_obs.resize(d * n, 0.0);
            self.scratch_ended.resize(n, false);
            (&mut self.scratch_obs[..], &mut self.scratch_ended[..])
        } else {
            (out.final_obs, out.ended)
        };
        let mut rest = Outs {
            obs: out.obs,
            rewards: out.rewards,
            terminated: out.terminated,
            truncated: out.truncated,
            final_obs,
            ended,
            reset,
        };
        let mut chunks = Vec::with_capacity(n.div_ceil(CHUNK));
        while !rest.reset.is_empty() {
            let k = CHUNK.min(rest.reset.len());
            let (head, tail) = rest.split_at(k, d);
            chunks.push(head);
            rest = tail;
        }
        let stepper = Stepper {
            env: self.env,
            mode: self.mode,
            autoreset: self.autoreset,
            limit: self.limit,
        };
        self.blocks
            .par_chunks_mut(CHUNK / L)
            .zip(actions.par_chunks(CHUNK))
            .zip(chunks)
            .for_each(|((blocks, actions), mut o)| stepper.step(blocks, actions, &mut o));
    }
}

/// What stepping a chunk of sub-envs reads of the vector env.
#[derive(Clone, Copy)]
struct Stepper<E> {
    env: E,
    mode: Mode,
    autoreset: Autoreset,
    limit: u32,
}

impl<E: GymReset> Stepper<E> {
    /// One step of the sub-envs of `blocks` (their `actions`, outputs `o`): in fast mode a full
    /// block with no reset pending on SIMD lanes, every other sub-env (all of them in exact
    /// mode) one by one.
    fn step(&self, blocks: &mut [Block<E>], actions: &[i64], o: &mut Outs<'_>) {
        let n = actions.len();
        let lanes = self.mode == Mode::Fast && !draws_more(&self.env);
        let lane = self.env.lane_params::<f64x8>();
        for (b, block) in blocks.iter_mut().enumerate() {
            let i = b * L;
            let valid = L.min(n - i);
            if lanes && valid == L && !block.pending.iter().any(|&p| p) {
                self.step_block(&lane, block, i, &actions[i..i + L], o);
            } else {
                for (k, &a) in actions[i..i + valid].iter().enumerate() {
                    self.step_one(block, k, i + k, a, o);
                }
            }
        }
    }

    /// A full block on lanes: sub-envs `i..i + 8` of the chunk.
    fn step_block(
        &self,
        lane: &E::LaneParams<f64x8>,
        block: &mut Block<E>,
        i: usize,
        actions: &[i64],
        o: &mut Outs<'_>,
    ) {
        let d = E::SPEC.obs_names.len();
        let rewards = self.env.rewards();
        let a: [f64; L] = std::array::from_fn(|k| actions[k] as f64);
        // Gymnasium's dynamics draws (Acrobot's torque noise, the toy-text tasks' outcome), one
        // per sub-env from its own generator.
        let dyn_u = self.env.dynamics_noisy().then(|| {
            let u: [f64; L] = std::array::from_fn(|k| block.cold[k].rng.random());
            (f64x8::from(u), f64x8::mask_from_bits(0xff))
        });
        let term = E::step_lanes(lane, &mut block.lanes, f64x8::from(a), dyn_u);
        let r = E::reward_lanes(
            &block.lanes,
            term,
            f64x8::splat(rewards.terminal),
            f64x8::splat(rewards.step),
        );
        let term = term.bitmask();
        let ob = E::observe_lanes(lane, &block.lanes);
        for (c, v) in ob.as_ref().iter().enumerate() {
            for (k, &x) in v.as_array().iter().enumerate() {
                o.obs[d * (i + k) + c] = x as f32;
            }
        }
        let r = r.as_array();
        let mut done = term;
        for (k, elapsed) in block.elapsed.iter_mut().enumerate() {
            let j = i + k;
            *elapsed += 1;
            let truncated = *elapsed >= self.limit;
            done |= u32::from(truncated) << k;
            o.terminated[j] = term >> k & 1 == 1;
            o.truncated[j] = truncated;
            o.rewards[j] = r[k];
            o.reset[j] = false;
        }
        // No lane ended (most steps): nothing pending, nothing to reset.
        if done == 0 {
            if self.autoreset == Autoreset::SameStep {
                o.ended[i..i + L].fill(false);
            }
        } else {
            for k in 0..L {
                self.end(block, k, i + k, done >> k & 1 == 1, o);
            }
        }
    }

    /// Sub-env `k` of `block`, number `j` of the chunk, one step.
    fn step_one(&self, block: &mut Block<E>, k: usize, j: usize, action: i64, o: &mut Outs<'_>) {
        let d = E::SPEC.obs_names.len();
        if self.autoreset == Autoreset::NextStep && block.pending[k] {
            // Gymnasium ignores the action: the reset replaces the step, reward 0, flags false.
            self.reset_one(block, k, j, o.obs);
            o.rewards[j] = 0.0;
            o.terminated[j] = false;
            o.truncated[j] = false;
            block.pending[k] = false;
            o.reset[j] = true;
            return;
        }
        let state = block.state(k);
        let s = gym_step(&self.env, &state, action as usize, &mut block.cold[k].rng);
        block.set_state(k, &s);
        block.elapsed[k] += 1;
        let t = self.env.terminated(&s);
        o.terminated[j] = t;
        o.truncated[j] = block.elapsed[k] >= self.limit;
        o.rewards[j] = self.env.reward(&s, t, self.env.rewards());
        write_obs(&self.env, &s, &mut o.obs[d * j..d * (j + 1)]);
        o.reset[j] = false;
        let done = t || o.truncated[j];
        self.end(block, k, j, done, o);
    }

    /// After sub-env `k`'s step (number `j` of the chunk): NextStep marks an ended sub-env for
    /// the next step; SameStep keeps its observation as the final one and resets it now.
    fn end(&self, block: &mut Block<E>, k: usize, j: usize, done: bool, o: &mut Outs<'_>) {
        let d = E::SPEC.obs_names.len();
        match self.autoreset {
            Autoreset::NextStep => block.pending[k] = done,
            Autoreset::SameStep => {
                o.ended[j] = done;
                if done {
                    o.final_obs[d * j..d * (j + 1)].copy_from_slice(&o.obs[d * j..d * (j + 1)]);
                    block.cold[k].last = block.state(k);
                    self.reset_one(block, k, j, o.obs);
                    o.reset[j] = true;
                }
            }
        }
    }

    fn reset_one(&self, block: &mut Block<E>, k: usize, j: usize, obs: &mut [f32]) {
        let d = E::SPEC.obs_names.len();
        let s = gym_reset(&self.env, &mut block.cold[k].rng);
        block.set_state(k, &s);
        block.elapsed[k] = 0;
        write_obs(&self.env, &s, &mut obs[d * j..d * (j + 1)]);
    }
}

/// [`VectorEnvs`] of any environment behind one type, for a caller that picks the task at run
/// time (the Python package's toy-text vector envs).
pub trait AnyVectorEnvs: Send + Sync {
    fn num_envs(&self) -> usize;
    fn obs_dim(&self) -> usize;
    /// State components per sub-env.
    fn state_dim(&self) -> usize;
    fn reset(&mut self, seed: Option<u128>, bounds: Option<(f64, f64)>, obs: &mut [f32]);
    fn step(&mut self, actions: &[i64], out: StepOut<'_>, reset: &mut [bool]);
    fn states(&self) -> Vec<f64>;
    fn final_states(&self) -> Vec<f64>;
}

impl<E: GymReset + Send + Sync> AnyVectorEnvs for VectorEnvs<E> {
    fn num_envs(&self) -> usize {
        VectorEnvs::num_envs(self)
    }
    fn obs_dim(&self) -> usize {
        VectorEnvs::obs_dim(self)
    }
    fn state_dim(&self) -> usize {
        E::SPEC.state_names.len()
    }
    fn reset(&mut self, seed: Option<u128>, bounds: Option<(f64, f64)>, obs: &mut [f32]) {
        VectorEnvs::reset(self, seed, bounds, obs)
    }
    fn step(&mut self, actions: &[i64], out: StepOut<'_>, reset: &mut [bool]) {
        VectorEnvs::step(self, actions, out, reset)
    }
    fn states(&self) -> Vec<f64> {
        VectorEnvs::states(self)
    }
    fn final_states(&self) -> Vec<f64> {
        VectorEnvs::final_states(self)
    }
}

/// A step's outputs, one entry (or one observation row) per sub-env.
struct Outs<'a> {
    obs: &'a mut [f32],
    rewards: &'a mut [f64],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
    final_obs: &'a mut [f32],
    ended: &'a mut [bool],
    reset: &'a mut [bool],
}

impl<'a> Outs<'a> {
    /// The outputs of the first `k` sub-envs and of the rest (`d` observation components each).
    fn split_at(self, k: usize, d: usize) -> (Outs<'a>, Outs<'a>) {
        let (obs, obs2) = self.obs.split_at_mut(d * k);
        let (rewards, rewards2) = self.rewards.split_at_mut(k);
        let (terminated, terminated2) = self.terminated.split_at_mut(k);
        let (truncated, truncated2) = self.truncated.split_at_mut(k);
        let (final_obs, final_obs2) = self.final_obs.split_at_mut(d * k);
        let (ended, ended2) = self.ended.split_at_mut(k);
        let (reset, reset2) = self.reset.split_at_mut(k);
        (
            Outs {
                obs,
                rewards,
                terminated,
                truncated,
                final_obs,
                ended,
                reset,
            },
            Outs {
                obs: obs2,
                rewards: rewards2,
                terminated: terminated2,
                truncated: truncated2,
                final_obs: final_obs2,
                ended: ended2,
                reset: reset2,
            },
        )
    }
}

/// The f64 observation cast to f32, as Gymnasium returns it after a step.
fn write_obs<E: Environment>(env: &E, s: &E::State, out: &mut [f32]) {
    for (o, x) in out.iter_mut().zip(env.observe(s).as_ref()) {
        *o = *x as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Per step: every state, then the terminated, truncated and reset flags. `lanes = false`
    /// steps the fast env's polynomial trigonometry sub-env by sub-env: the lanes' oracle.
    fn trace<E: GymReset>(
        lanes: bool,
        autoreset: Autoreset,
        n: usize,
        steps: usize,
    ) -> Vec<Vec<f64>> {
        let mut v = VectorEnvs::new(E::default(), n, Mode::Fast, autoreset, 60);
        if !lanes {
            v.mode = Mode::Exact;
        }
        let d = v.obs_dim();
        let mut obs = vec![0f32; d * n];
        v.reset(Some(5), None, &mut obs);
        let (mut rew, mut t, mut u, mut r) =
            (vec![0.0; n], vec![false; n], vec![false; n], vec![false; n]);
        let (mut fin, mut ended) = (vec![0f32; d * n], vec![false; n]);
        let mut rng = crate::rng::Stream::new(2);
        let mut out = Vec::new();
        for _ in 0..steps {
            let acts: Vec<i64> = (0..n)
                .map(|_| crate::rng::unit_to_index(rng.next_f64(), E::N_ACTIONS) as i64)
                .collect();
            let (f, e): (&mut [f32], &mut [bool]) = match autoreset {
                Autoreset::NextStep => (&mut [], &mut []),
                Autoreset::SameStep => (&mut fin, &mut ended),
            };
            v.step(
                &acts,
                StepOut {
                    obs: &mut obs,
                    rewards: &mut rew,
                    terminated: &mut t,
                    truncated: &mut u,
                    final_obs: f,
                    ended: e,
                },
                &mut r,
            );
            let mut row = v.states();
            row.extend(t.iter().chain(&u).chain(&r).map(|&b| b as u8 as f64));
            out.push(row);
        }
        out
    }

    fn lanes_equal_their_oracle<E: GymReset>() {
        // 19 sub-envs: two lane blocks and a scalar tail; a 60-step limit so both ends occur.
        for autoreset in [Autoreset::NextStep, Autoreset::SameStep] {
            let oracle = trace::<E>(false, autoreset, 19, 300);
            let lanes = trace::<E>(true, autoreset, 19, 300);
            assert_eq!(oracle, lanes);
            let resets: usize = oracle
                .iter()
                .map(|r| r[r.len() - 19..].iter().filter(|&&x| x == 1.0).count())
                .sum();
            assert!(resets > 19, "autoresets exercised: {resets}");
        }
    }

    #[test]
    fn lanes_equal_the_scalar_steps_bit_for_bit() {
        for k in crate::env::EnvKind::ALL {
            crate::with_env!(*k, E => lanes_equal_their_oracle::<E>());
        }
    }
}
