//! CartPole-v1 and Acrobot-v1 as `gymnasium.vector.SyncVectorEnv` of `gymnasium.make(...)` gives
//! them, for the Python package's vector envs (Mountain Car's is [`super::gym::VectorCars`]):
//! sub-env `i` seeded with `seed + i` (numpy's PCG64, [`crate::numpy_random`]), Gymnasium's reset
//! (`np_random.uniform(low, high, size=4)`, Acrobot's cast to float32), the `TimeLimit` of `make`
//! (truncated on the limit's step even when it also terminated, as Gymnasium), and Gymnasium 1.x's
//! two autoreset modes.
//!
//! - `exact`: each sub-env stepped by the scalar reference with the C library's trigonometry:
//!   bit for bit Gymnasium's states, rewards and flags;
//! - `fast`: blocks of 8 sub-envs on SIMD lanes ([`LaneEnv::step_lanes`], the shared
//!   polynomial trigonometry), the resets scalar; sub-env by sub-env where Gymnasium draws more
//!   than one number a step ([`Environment::gym_draws_more`]: Taxi's fickle passenger).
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
//! use ftql::env::gym::{Autoreset, Mode};
//! use ftql::env::vector_gym::VectorEnvs;
//! let mut v = VectorEnvs::new(CartPole::default(), 3, Mode::Exact, Autoreset::NextStep, 500);
//! let mut obs = vec![0f32; 3 * 4];
//! v.reset(Some(0), None, &mut obs);
//! // gymnasium.make("CartPole-v1").reset(seed=0)[0][0] == np.float32(0.013696169)
//! assert_eq!(obs[0], 0.013696169);
//! ```

use super::CosKind;
use super::gym::{Autoreset, Mode, StepOut, entropy_seed};
use super::spec::{Environment, LaneEnv, Vector};
use crate::numpy_random::Pcg64;
use crate::simd::Lanes;
use wide::f64x8;

/// What the vector env needs beyond [`LaneEnv`]: Gymnasium's `options={"low", "high"}` reset
/// box for every state component, which every environment has.
pub trait GymReset: LaneEnv {
    fn with_reset_bounds(self, low: f64, high: f64) -> Self;
}

impl<E: LaneEnv> GymReset for E {
    fn with_reset_bounds(mut self, low: f64, high: f64) -> Self {
        let n = self.start_dims();
        self.set_start_low(&vec![low; n]);
        self.set_start_high(&vec![high; n]);
        self
    }
}

/// `num_envs` sub-envs of `E` with Gymnasium's vector semantics.
pub struct VectorEnvs<E: GymReset> {
    env: E,
    mode: Mode,
    autoreset: Autoreset,
    limit: u32,
    state: Vec<E::State>,
    elapsed: Vec<u32>,
    /// NextStep: the sub-env ended on the previous step and resets on this one.
    pending: Vec<bool>,
    /// SameStep: the state a sub-env ended in, before its reset (the toy-text tasks' final
    /// `info["prob"]` is read from it).
    finals: Vec<E::State>,
    rng: Vec<Pcg64>,
}

impl<E: GymReset> VectorEnvs<E> {
    /// `env`'s parameters (Gymnasium's defaults are `E::default()`); `mode` sets the trigonometry.
    pub fn new(env: E, num_envs: usize, mode: Mode, autoreset: Autoreset, limit: u32) -> Self {
        let trig = match mode {
            Mode::Exact => CosKind::Libm,
            Mode::Fast => CosKind::Poly,
        };
        VectorEnvs {
            env: env.with_trig(trig),
            mode,
            autoreset,
            limit,
            state: vec![E::State::splat(0.0); num_envs],
            elapsed: vec![0; num_envs],
            pending: vec![false; num_envs],
            finals: vec![E::State::splat(0.0); num_envs],
            rng: (0..num_envs).map(|_| Pcg64::from_seed(0)).collect(),
        }
    }

    pub fn num_envs(&self) -> usize {
        self.state.len()
    }

    /// Observation width.
    pub fn obs_dim(&self) -> usize {
        E::OBS_NAMES.len()
    }

    /// Every sub-env's state, row-major `num_envs x state components`.
    pub fn states(&self) -> Vec<f64> {
        self.state
            .iter()
            .flat_map(|s| s.as_ref().to_vec())
            .collect()
    }

    /// SameStep: the state each sub-env ended in at its last end, row-major as
    /// [`states`](Self::states) (zeros before a sub-env's first end).
    pub fn final_states(&self) -> Vec<f64> {
        self.finals
            .iter()
            .flat_map(|s| s.as_ref().to_vec())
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
        for i in 0..self.num_envs() {
            let s = match seed {
                Some(s) => s.wrapping_add(i as u128),
                None => entropy_seed(),
            };
            self.rng[i] = Pcg64::from_seed(s);
            self.state[i] = env.gym_reset_state(&mut self.rng[i]);
            self.elapsed[i] = 0;
            self.pending[i] = false;
            write_obs(&self.env, &self.state[i], &mut obs[d * i..d * (i + 1)]);
        }
    }

    /// One step of every sub-env (`actions[i]` in `0..N_ACTIONS`, checked by the caller).
    /// `reset[i]` is set for the sub-envs whose observation this step is a reset's.
    pub fn step(&mut self, actions: &[i64], out: StepOut<'_>, reset: &mut [bool]) {
        let n = self.num_envs();
        let d = self.obs_dim();
        assert!(actions.len() == n && out.obs.len() == d * n && reset.len() == n);
        let mut o = Outs {
            obs: out.obs,
            rewards: out.rewards,
            terminated: out.terminated,
            truncated: out.truncated,
            // Empty in NextStep mode, where nothing writes them.
            final_obs: out.final_obs,
            ended: out.ended,
            reset,
        };
        let mut i = 0;
        if self.mode == Mode::Fast && !self.env.gym_draws_more() {
            let lane = self.env.lane_params::<f64x8>();
            let (rewards, noisy) = (self.env.rewards(), self.env.dynamics_noisy());
            while i + 8 <= n {
                if self.pending[i..i + 8].iter().any(|&p| p) {
                    // A block with a pending reset runs sub-env by sub-env, below.
                    for (k, &a) in actions.iter().enumerate().skip(i).take(8) {
                        self.step_one(k, a, &mut o);
                    }
                    i += 8;
                    continue;
                }
                let mut s = E::LaneState::<f64x8>::splat(f64x8::splat(0.0));
                for (c, v) in s.as_mut().iter_mut().enumerate() {
                    let col: [f64; 8] = std::array::from_fn(|k| self.state[i + k].as_ref()[c]);
                    *v = f64x8::from(col);
                }
                let a: [f64; 8] = std::array::from_fn(|k| actions[i + k] as f64);
                // Gymnasium's dynamics draws (Acrobot's torque noise, the toy-text tasks'
                // outcome), one per sub-env from its own generator.
                let dyn_u = noisy.then(|| {
                    let u: [f64; 8] = std::array::from_fn(|k| self.rng[i + k].random());
                    (f64x8::from(u), f64x8::mask_from_bits(0xff))
                });
                let term = E::step_lanes(&lane, &mut s, f64x8::from(a), dyn_u);
                let r = E::reward_lanes(
                    &s,
                    term,
                    f64x8::splat(rewards.terminal),
                    f64x8::splat(rewards.step),
                );
                let term = term.bitmask();
                let ob = E::observe_lanes(&lane, &s);
                for k in 0..8 {
                    let j = i + k;
                    for (c, v) in self.state[j].as_mut().iter_mut().enumerate() {
                        *v = s.as_ref()[c].lane(k);
                    }
                    for (c, x) in ob.as_ref().iter().enumerate() {
                        o.obs[d * j + c] = x.lane(k) as f32;
                    }
                    self.elapsed[j] += 1;
                    let t = term >> k & 1 == 1;
                    o.terminated[j] = t;
                    o.truncated[j] = self.elapsed[j] >= self.limit;
                    o.rewards[j] = r.lane(k);
                    o.reset[j] = false;
                    let done = t || o.truncated[j];
                    self.end(j, done, &mut o);
                }
                i += 8;
            }
        }
        for (k, &a) in actions.iter().enumerate().skip(i) {
            self.step_one(k, a, &mut o);
        }
    }

    fn step_one(&mut self, k: usize, action: i64, o: &mut Outs<'_>) {
        let d = self.obs_dim();
        if self.autoreset == Autoreset::NextStep && self.pending[k] {
            // Gymnasium ignores the action: the reset replaces the step, reward 0, flags false.
            self.reset_one(k, o.obs);
            o.rewards[k] = 0.0;
            o.terminated[k] = false;
            o.truncated[k] = false;
            self.pending[k] = false;
            o.reset[k] = true;
            return;
        }
        let s = self
            .env
            .gym_step_state(&self.state[k], action as usize, &mut self.rng[k]);
        self.state[k] = s;
        self.elapsed[k] += 1;
        let t = self.env.terminated(&s);
        o.terminated[k] = t;
        o.truncated[k] = self.elapsed[k] >= self.limit;
        o.rewards[k] = self.env.reward(&s, t, self.env.rewards());
        write_obs(&self.env, &s, &mut o.obs[d * k..d * (k + 1)]);
        o.reset[k] = false;
        let done = t || o.truncated[k];
        self.end(k, done, o);
    }

    /// After sub-env `k`'s step: NextStep marks an ended sub-env for the next step; SameStep keeps
    /// its observation as the final one and resets it now.
    fn end(&mut self, k: usize, done: bool, o: &mut Outs<'_>) {
        let d = self.obs_dim();
        match self.autoreset {
            Autoreset::NextStep => self.pending[k] = done,
            Autoreset::SameStep => {
                o.ended[k] = done;
                if done {
                    o.final_obs[d * k..d * (k + 1)].copy_from_slice(&o.obs[d * k..d * (k + 1)]);
                    self.finals[k] = self.state[k];
                    self.reset_one(k, o.obs);
                    o.reset[k] = true;
                }
            }
        }
    }

    fn reset_one(&mut self, k: usize, obs: &mut [f32]) {
        let d = self.obs_dim();
        self.state[k] = self.env.gym_reset_state(&mut self.rng[k]);
        self.elapsed[k] = 0;
        write_obs(&self.env, &self.state[k], &mut obs[d * k..d * (k + 1)]);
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
        E::STATE_NAMES.len()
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
