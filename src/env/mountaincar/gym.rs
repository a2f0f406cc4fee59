//! Mountain Car as `gymnasium.make("MountainCar-v0")` gives it, for the Python package: the
//! environment of [`super::step_state`] with the C library's cos, Gymnasium's own seeding (numpy's
//! PCG64 from a `SeedSequence`, [`crate::numpy_random`]) and reset (`uniform(low, high)`, velocity
//! 0), and the `TimeLimit` wrapper that `make` adds at 200 steps.
//!
//! `TimeLimit` differs from docs#mountain-car on one point: on the 200th step it sets `truncated = True`
//! even when the step also terminated (ftql's engines report such a step as terminated only). This
//! module follows Gymnasium, because its users compare against Gymnasium.
//!
//! A batch of them, with Gymnasium 1.x's autoreset, is [`VectorCars`]: `exact` steps each car with
//! the C library's cos (bit for bit `SyncVectorEnv`); `fast` steps lanes of the shared polynomial
//! ([`super::batch`]), within 1e-12 of exact per step.
//!
//! ```
//! use ftql::env::gym::GymCar;
//! let mut car = GymCar::new(0.0, 200);
//! let obs = car.reset(Some(0), None);
//! // gymnasium.make("MountainCar-v0").reset(seed=0)[0] == [-0.47260767, 0.]
//! assert_eq!(obs, [-0.4726076625357092f64 as f32, 0.0]);
//! let (obs, reward, terminated, truncated) = car.step(2);
//! assert_eq!((reward, terminated, truncated), (-1.0, false, false));
//! assert!(obs[1] > 0.0);
//! ```

use super::batch::{LaneParams, step_lanes};
use super::{Action, CosKind, Params, State, step_state};
use crate::numpy_random::Pcg64;
use crate::simd::Lanes;
use wide::f64x8;

/// Gymnasium's reset range for MountainCar-v0 (`maybe_parse_reset_bounds(options, -0.6, -0.4)`).
pub const RESET_LOW: f64 = -0.6;
pub const RESET_HIGH: f64 = -0.4;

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

/// One `gymnasium.make("MountainCar-v0")`.
#[derive(Clone, Debug)]
pub struct GymCar {
    params: Params,
    state: State,
    rng: Option<Pcg64>,
    elapsed: u32,
    max_episode_steps: u32,
}

impl GymCar {
    /// `goal_velocity` as Gymnasium's constructor takes it; `max_episode_steps` as `make` applies it.
    pub fn new(goal_velocity: f64, max_episode_steps: u32) -> Self {
        GymCar {
            params: Params {
                goal_velocity,
                cos: CosKind::Libm,
                ..Params::default()
            },
            state: State {
                position: -0.5,
                velocity: 0.0,
            },
            rng: None,
            elapsed: 0,
            max_episode_steps,
        }
    }

    /// `reset(seed=..., options={"low": .., "high": ..})`: a seed re-seeds the generator; without
    /// one the generator carries on (seeded from entropy on first use), as Gymnasium's `Env.reset`.
    pub fn reset(&mut self, seed: Option<u128>, bounds: Option<(f64, f64)>) -> [f32; 2] {
        if let Some(s) = seed {
            self.rng = Some(Pcg64::from_seed(s));
        }
        let rng = self
            .rng
            .get_or_insert_with(|| Pcg64::from_seed(entropy_seed()));
        let (low, high) = bounds.unwrap_or((RESET_LOW, RESET_HIGH));
        self.state = State {
            position: rng.uniform(low, high),
            velocity: 0.0,
        };
        self.elapsed = 0;
        self.state.observation()
    }

    /// `step(action)`: `(observation, reward, terminated, truncated)` after `TimeLimit`.
    pub fn step(&mut self, action: usize) -> ([f32; 2], f64, bool, bool) {
        let a = Action::from_index(action).expect("action checked by the caller");
        self.state = step_state(&self.params, self.state, a);
        self.elapsed += 1;
        let p = &self.params;
        let terminated =
            self.state.position >= p.goal_position && self.state.velocity >= p.goal_velocity;
        let truncated = self.elapsed >= self.max_episode_steps;
        (self.state.observation(), -1.0, terminated, truncated)
    }

    pub fn state(&self) -> State {
        self.state
    }

    /// Steps taken since the last reset.
    pub fn elapsed(&self) -> u32 {
        self.elapsed
    }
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

/// Exact (C library cos, car by car) or fast (the shared polynomial on SIMD lanes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Exact,
    Fast,
}

/// What a step writes, one entry per sub-env (borrowed from the caller's arrays).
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

/// `num_envs` Mountain Cars with Gymnasium's vector semantics, state in flat arrays.
pub struct VectorCars {
    params: Params,
    mode: Mode,
    autoreset: Autoreset,
    max_episode_steps: u32,
    pos: Vec<f64>,
    vel: Vec<f64>,
    /// Steps since the last reset (f64, so the fast path counts in lanes).
    elapsed: Vec<f64>,
    /// NextStep: the sub-env ended on the previous step and resets on this one.
    pending: Vec<bool>,
    rng: Vec<Pcg64>,
    /// Where NextStep mode's unused `final_obs`/`ended` go.
    scratch_obs: Vec<f32>,
    scratch_ended: Vec<bool>,
}

/// Sub-envs per parallel chunk: large enough to amortise a rayon task, small enough for L1/L2.
const CHUNK: usize = 2048;

impl VectorCars {
    pub fn new(
        num_envs: usize,
        mode: Mode,
        autoreset: Autoreset,
        goal_velocity: f64,
        max_episode_steps: u32,
    ) -> Self {
        let cos = match mode {
            Mode::Exact => CosKind::Libm,
            Mode::Fast => CosKind::Poly,
        };
        VectorCars {
            params: Params {
                goal_velocity,
                cos,
                ..Params::default()
            },
            mode,
            autoreset,
            max_episode_steps,
            pos: vec![-0.5; num_envs],
            vel: vec![0.0; num_envs],
            elapsed: vec![0.0; num_envs],
            pending: vec![false; num_envs],
            rng: (0..num_envs).map(|_| Pcg64::from_seed(0)).collect(),
            scratch_obs: Vec::new(),
            scratch_ended: Vec::new(),
        }
    }

    pub fn num_envs(&self) -> usize {
        self.pos.len()
    }

    /// `reset(seed=s)`: sub-env `i` is seeded with `s + i` (`SyncVectorEnv`); without a seed each
    /// is seeded from entropy. Writes the observations.
    pub fn reset(&mut self, seed: Option<u128>, bounds: Option<(f64, f64)>, obs: &mut [f32]) {
        let (low, high) = bounds.unwrap_or((RESET_LOW, RESET_HIGH));
        for i in 0..self.num_envs() {
            let s = match seed {
                Some(s) => s.wrapping_add(i as u128),
                None => entropy_seed(),
            };
            self.rng[i] = Pcg64::from_seed(s);
            self.pos[i] = self.rng[i].uniform(low, high);
            self.vel[i] = 0.0;
            self.elapsed[i] = 0.0;
            self.pending[i] = false;
            obs[2 * i] = self.pos[i] as f32;
            obs[2 * i + 1] = 0.0;
        }
    }

    /// One step of every sub-env; `actions[i]` must be 0, 1 or 2 (checked by the caller).
    pub fn step(&mut self, actions: &[i64], out: StepOut<'_>) {
        use rayon::prelude::*;
        let n = self.num_envs();
        assert!(actions.len() == n && out.obs.len() == 2 * n && out.rewards.len() == n);
        let (final_obs, ended) = if out.final_obs.is_empty() {
            self.scratch_obs.resize(2 * n, 0.0);
            self.scratch_ended.resize(n, false);
            (&mut self.scratch_obs[..], &mut self.scratch_ended[..])
        } else {
            (out.final_obs, out.ended)
        };
        let p = self.params;
        let (mode, autoreset, limit) = (self.mode, self.autoreset, self.max_episode_steps);
        self.pos
            .par_chunks_mut(CHUNK)
            .zip(self.vel.par_chunks_mut(CHUNK))
            .zip(self.elapsed.par_chunks_mut(CHUNK))
            .zip(self.pending.par_chunks_mut(CHUNK))
            .zip(self.rng.par_chunks_mut(CHUNK))
            .zip(actions.par_chunks(CHUNK))
            .zip(out.obs.par_chunks_mut(2 * CHUNK))
            .zip(out.rewards.par_chunks_mut(CHUNK))
            .zip(out.terminated.par_chunks_mut(CHUNK))
            .zip(out.truncated.par_chunks_mut(CHUNK))
            .zip(final_obs.par_chunks_mut(2 * CHUNK))
            .zip(ended.par_chunks_mut(CHUNK))
            .for_each(
                |(
                    (
                        (
                            ((((((((pos, vel), elapsed), pending), rng), act), obs), rew), term),
                            trunc,
                        ),
                        fin,
                    ),
                    ended,
                )| {
                    let c = Chunk {
                        pos,
                        vel,
                        elapsed,
                        pending,
                        rng,
                        act,
                        obs,
                        rew,
                        term,
                        trunc,
                        fin,
                        ended,
                    };
                    c.step(&p, mode, autoreset, limit);
                },
            );
    }
}

/// One parallel chunk of sub-envs and their outputs.
struct Chunk<'a> {
    pos: &'a mut [f64],
    vel: &'a mut [f64],
    elapsed: &'a mut [f64],
    pending: &'a mut [bool],
    rng: &'a mut [Pcg64],
    act: &'a [i64],
    obs: &'a mut [f32],
    rew: &'a mut [f64],
    term: &'a mut [bool],
    trunc: &'a mut [bool],
    fin: &'a mut [f32],
    ended: &'a mut [bool],
}

impl Chunk<'_> {
    fn step(mut self, p: &Params, mode: Mode, autoreset: Autoreset, limit: u32) {
        let n = self.pos.len();
        let mut i = 0;
        if mode == Mode::Fast {
            // Whole blocks of 8 lanes: physics, flags and outputs in SIMD; the rare resets after.
            let lp = LaneParams::<f64x8>::new(p);
            let lim = f64x8::splat(limit as f64);
            while i + 8 <= n {
                let x = f64x8::load(&self.pos[i..]);
                let v = f64x8::load(&self.vel[i..]);
                let a: [f64; 8] = std::array::from_fn(|k| (self.act[i + k] - 1) as f64);
                let (x2, v2) = step_lanes(&lp, x, v, f64x8::from(a));
                let el = f64x8::load(&self.elapsed[i..]) + f64x8::splat(1.0);
                let t = x2.ge(lp.goal_position) & v2.ge(lp.goal_velocity);
                let u = el.ge(lim);
                x2.store(&mut self.pos[i..]);
                v2.store(&mut self.vel[i..]);
                el.store(&mut self.elapsed[i..]);
                let (xs, vs) = (x2.to_array(), v2.to_array());
                for k in 0..8 {
                    self.obs[2 * (i + k)] = xs[k] as f32;
                    self.obs[2 * (i + k) + 1] = vs[k] as f32;
                }
                self.rew[i..i + 8].fill(-1.0);
                let (tm, um) = (t.bitmask(), u.bitmask());
                for k in 0..8 {
                    self.term[i + k] = tm >> k & 1 == 1;
                    self.trunc[i + k] = um >> k & 1 == 1;
                }
                let was_pending = self.pending[i..i + 8].iter().any(|&b| b);
                let ended = (tm | um) != 0;
                if was_pending || ended {
                    for k in i..i + 8 {
                        self.finish(k, autoreset);
                    }
                } else if autoreset == Autoreset::SameStep {
                    self.ended[i..i + 8].fill(false);
                }
                i += 8;
            }
        }
        // The rest (every sub-env in exact mode): car by car.
        for k in i..n {
            let s = step_state(
                p,
                State {
                    position: self.pos[k],
                    velocity: self.vel[k],
                },
                Action::from_index(self.act[k] as usize).expect("checked action"),
            );
            self.pos[k] = s.position;
            self.vel[k] = s.velocity;
            self.elapsed[k] += 1.0;
            self.term[k] = s.position >= p.goal_position && s.velocity >= p.goal_velocity;
            self.trunc[k] = self.elapsed[k] >= limit as f64;
            self.rew[k] = -1.0;
            self.obs[2 * k] = s.position as f32;
            self.obs[2 * k + 1] = s.velocity as f32;
            self.finish(k, autoreset);
        }
    }

    /// After sub-env `k`'s step: a pending reset replaces it (NextStep), an ended one is reset at
    /// once (SameStep), and the flags for the next step are set.
    #[inline]
    fn finish(&mut self, k: usize, autoreset: Autoreset) {
        let done = self.term[k] || self.trunc[k];
        match autoreset {
            Autoreset::NextStep => {
                if self.pending[k] {
                    // The step was ignored: the reset replaces it.
                    self.reset_one(k);
                    self.rew[k] = 0.0;
                    self.term[k] = false;
                    self.trunc[k] = false;
                    self.pending[k] = false;
                } else {
                    self.pending[k] = done;
                }
            }
            Autoreset::SameStep => {
                self.ended[k] = done;
                if done {
                    self.fin[2 * k] = self.obs[2 * k];
                    self.fin[2 * k + 1] = self.obs[2 * k + 1];
                    self.reset_one(k);
                }
            }
        }
    }

    #[inline]
    fn reset_one(&mut self, i: usize) {
        self.pos[i] = self.rng[i].uniform(RESET_LOW, RESET_HIGH);
        self.vel[i] = 0.0;
        self.elapsed[i] = 0.0;
        self.obs[2 * i] = self.pos[i] as f32;
        self.obs[2 * i + 1] = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Per step: positions, velocities, terminated, truncated.
    type Trace = Vec<(Vec<f64>, Vec<f64>, Vec<bool>, Vec<bool>)>;

    fn run(mode: Mode, autoreset: Autoreset, n: usize, steps: usize) -> Trace {
        let mut v = VectorCars::new(n, mode, autoreset, 0.0, 200);
        let mut obs = vec![0f32; 2 * n];
        v.reset(Some(11), None, &mut obs);
        let mut out = Vec::new();
        let (mut rew, mut t, mut u) = (vec![0.0; n], vec![false; n], vec![false; n]);
        let (mut fin, mut ended) = (vec![0f32; 2 * n], vec![false; n]);
        let mut rng = crate::rng::Stream::new(4);
        for _ in 0..steps {
            // Mostly right, so the goal is reached as well as the time limit.
            let acts: Vec<i64> = (0..n)
                .map(|_| {
                    if rng.next_f64() < 0.6 {
                        2
                    } else {
                        rng.action() as i64
                    }
                })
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
            );
            out.push((v.pos.clone(), v.vel.clone(), t.clone(), u.clone()));
        }
        out
    }

    #[test]
    fn fast_stays_within_1e_12_of_exact_per_step() {
        // 37 sub-envs: four lane blocks and a scalar tail.
        for autoreset in [Autoreset::NextStep, Autoreset::SameStep] {
            let exact = run(Mode::Exact, autoreset, 37, 700);
            let fast = run(Mode::Fast, autoreset, 37, 700);
            let mut ends = 0;
            for (e, f) in exact.iter().zip(&fast) {
                assert_eq!((&e.2, &e.3), (&f.2, &f.3), "flags");
                ends += e.2.iter().chain(&e.3).filter(|&&b| b).count();
                for k in 0..37 {
                    assert!((e.0[k] - f.0[k]).abs() <= 1e-12 && (e.1[k] - f.1[k]).abs() <= 1e-12);
                }
            }
            assert!(ends > 37, "autoresets exercised: {ends}");
        }
    }

    #[test]
    fn exact_vector_equals_one_gym_car_per_sub_env() {
        // Next-step autoreset: the step after an end resets the car from its own generator.
        let n = 5;
        let mut v = VectorCars::new(n, Mode::Exact, Autoreset::NextStep, 0.0, 200);
        let mut cars: Vec<GymCar> = (0..n).map(|_| GymCar::new(0.0, 200)).collect();
        let mut obs = vec![0f32; 2 * n];
        v.reset(Some(100), None, &mut obs);
        let mut pending = vec![false; n];
        for (i, c) in cars.iter_mut().enumerate() {
            assert_eq!(
                c.reset(Some(100 + i as u128), None),
                [obs[2 * i], obs[2 * i + 1]]
            );
        }
        let (mut rew, mut t, mut u) = (vec![0.0; n], vec![false; n], vec![false; n]);
        for s in 0..1000 {
            let acts: Vec<i64> = (0..n)
                .map(|i| ((s * 7 + i * 3) % 5).min(2) as i64)
                .collect();
            v.step(
                &acts,
                StepOut {
                    obs: &mut obs,
                    rewards: &mut rew,
                    terminated: &mut t,
                    truncated: &mut u,
                    final_obs: &mut [],
                    ended: &mut [],
                },
            );
            for i in 0..n {
                let (o, r, tt, uu) = if pending[i] {
                    (cars[i].reset(None, None), 0.0, false, false)
                } else {
                    cars[i].step(acts[i] as usize)
                };
                pending[i] = tt || uu;
                assert_eq!(
                    ([obs[2 * i], obs[2 * i + 1]], rew[i], t[i], u[i]),
                    (o, r, tt, uu)
                );
            }
        }
    }
}
