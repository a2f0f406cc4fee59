//! What the discrete-state tasks share (Gymnasium's toy-text family: FrozenLake, CliffWalking,
//! Taxi; docs#toy-text): a known model, Gymnasium's `env.P[s][a]`, as a pure function
//! ([`DiscreteTask::outcomes`]) that both the step and the exact solver
//! ([`crate::learn::tabular::exact`]) read, so the two cannot disagree.
//!
//! A step draws exactly one uniform `u` in [0, 1), also when the move is certain, and picks the
//! outcome as Gymnasium's `categorical_sample` does: numpy's `cumsum` of the probabilities in
//! list order (a sequential sum), then the first index whose running sum is `> u` (`argmax` of the
//! comparison, 0 when none is). The reset draws one `u` the same way over the start distribution.
//! In `ftql replay` and the Python envs the draws are numpy's `PCG64.random()` after
//! `reset(seed=...)`, as in Gymnasium; in the learners they are the learner's stream
//! (docs#random-streams).
//!
//! The state the engines carry is `[s, reward, prob, terminated]`: the index, and the reward,
//! probability and terminated flag (0 or 1) of the transition that led to it. The step is pure,
//! so what Gymnasium returns beside the next state travels with it;
//! [`Environment::reward`](super::Environment::reward) and `terminated` read it. The observation is `[s]`, and the
//! tabular learners' grid is the identity: one bin per state over `[-0.5, n - 0.5]`.

pub use super::model::{
    DiscreteTask, MAX_OUTCOMES, Outcome, Outcomes, categorical, categorical_cdf,
};
use crate::simd::Lanes;

/// The components of the state the engines carry (see the module docs).
pub const STATE_NAMES: [&str; 4] = ["state", "reward", "prob", "terminated"];

/// The state the engines carry after `o`: the next index and the transition's reward,
/// probability and terminated flag.
pub fn state_after(o: &Outcome) -> [f64; 4] {
    [o.next as f64, o.reward, o.prob, o.terminated as u8 as f64]
}

/// The state the engines carry at a start `s` (no transition led to it).
pub fn start_state(s: usize) -> [f64; 4] {
    [s as f64, 0.0, 1.0, 0.0]
}

/// The smallest and largest reward of any transition of `task`.
pub fn reward_range<T: DiscreteTask + ?Sized>(task: &T, n_actions: usize) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in 0..task.states() {
        for a in 0..n_actions {
            for o in task.outcomes(s, a).as_slice() {
                lo = lo.min(o.reward);
                hi = hi.max(o.reward);
            }
        }
    }
    (lo, hi)
}

/// The settings and the step of an [`Environment`](super::Environment) impl for a
/// [`DiscreteTask`] declared with [`env_params!`](crate::env_params) with the fields
/// `max_steps: u32`, `action_noise: f64` and `obs_noise: [f64; 1]` (refused unless 0: the
/// observation is an index), and a method `check_task` for the checks across parameters.
#[macro_export]
macro_rules! discrete_env_methods {
    () => {
        type State = [f64; 4];
        type Obs = [f64; 1];

        fn validate(&self) -> Result<(), $crate::error::ConfigError> {
            $crate::env::TaskParams::check_params(self)?;
            self.check_task()?;
            $crate::env::params::check_max_steps(self.max_steps)?;
            $crate::env::params::check_action_noise(self.action_noise)?;
            if self.obs_noise[0] != 0.0 {
                return Err($crate::error::ConfigError::Invalid {
                    name: "obs-noise",
                    value: self.obs_noise[0].to_string(),
                    reason: format!(
                        "--env {} observes a state index, which takes no noise: 0 only",
                        <Self as $crate::env::Environment>::SPEC.name
                    ),
                });
            }
            Ok(())
        }
        /// The start state is drawn from the task's start distribution (no box), and nothing
        /// takes a trigonometry.
        #[inline]
        fn settings(&self) -> $crate::env::Settings<[f64; 1]> {
            $crate::env::Settings {
                max_steps: self.max_steps,
                start: $crate::env::StartBox::NONE,
                action_noise: self.action_noise,
                obs_noise: self.obs_noise,
                trig: $crate::env::CosKind::Libm,
            }
        }
        fn set_settings(&mut self, s: $crate::env::Settings<[f64; 1]>) {
            self.max_steps = s.max_steps;
            self.action_noise = s.action_noise;
            self.obs_noise = s.obs_noise;
        }
        fn reset(&self, mut unit: impl FnMut() -> f64) -> [f64; 4] {
            use $crate::env::model::DiscreteTask;
            $crate::env::discrete::start_state(self.start(unit()))
        }
        #[inline]
        fn step(&self, s: &[f64; 4], action: usize, dyn_u: Option<f64>) -> [f64; 4] {
            use $crate::env::model::DiscreteTask;
            let u = dyn_u.expect("a discrete task's step draws its u (dynamics_noisy)");
            $crate::env::discrete::state_after(&self.outcomes(s[0] as usize, action).sample(u))
        }
        #[inline]
        fn terminated(&self, s: &[f64; 4]) -> bool {
            s[3] != 0.0
        }
        fn rewards(&self) -> $crate::env::Rewards {
            $crate::env::Rewards {
                step: 0.0,
                terminal: 0.0,
            }
        }
        #[inline]
        fn reward(&self, s: &[f64; 4], _terminated: bool, _r: $crate::env::Rewards) -> f64 {
            s[1]
        }
        /// The state index modulo the observations (a hidden part of the state stays hidden).
        #[inline]
        fn observe(&self, s: &[f64; 4]) -> [f64; 1] {
            use $crate::env::model::DiscreteTask;
            [(s[0] as usize % self.observations()) as f64]
        }
        fn observation_space(&self) -> $crate::env::Space<[f64; 1]> {
            use $crate::env::model::DiscreteTask;
            $crate::env::Space::Discrete(self.observations())
        }
        fn dynamics_noisy(&self) -> bool {
            true
        }
        fn as_discrete(&self) -> Option<&dyn $crate::env::model::DiscreteTask> {
            Some(self)
        }
    };
}

/// Values per (state, action) in a [`flat_model`] row: the running sums of the outcome
/// probabilities (one pad value after them), then per outcome its next state, reward,
/// probability and terminated flag (0 or 1), four values side by side, for up to
/// [`MAX_OUTCOMES`] outcomes. A shorter list is padded with its last running sum (never `> u`
/// where the real ones are not) and its first outcome.
pub const ROW: usize = 4 + 4 * MAX_OUTCOMES;

/// The key of the per-process caches of a task's derived data ([`flat_model`], the exact
/// solutions): its name and every parameter, by `Debug`, which prints f64s as their shortest
/// round trip, so equal keys mean equal tasks.
pub fn task_key<E: super::spec::Environment>(env: &E) -> String {
    format!("{}|{env:?}", E::SPEC.name)
}

/// `env`'s model as one flat table of [`ROW`] values per (state, action), for the lanes; built
/// once per process and parameter set (a study's tasks share it) from [`DiscreteTask::outcomes`],
/// the running sums added left to right as [`categorical`] adds them.
pub fn flat_model<E: super::spec::Environment>(env: &E) -> &'static [f64] {
    use std::collections::HashMap;
    use std::sync::{Mutex, OnceLock};
    static CACHE: OnceLock<Mutex<HashMap<String, &'static [f64]>>> = OnceLock::new();
    let key = task_key(env);
    let mut cache = CACHE
        .get_or_init(Default::default)
        .lock()
        .expect("not poisoned");
    if let Some(t) = cache.get(&key) {
        return t;
    }
    let task = env.as_discrete().expect("a toy-text task");
    let len = task.states() * E::N_ACTIONS * ROW;
    // Rows start on a 64-byte boundary, so no outcome's four values straddle a cache line.
    let mut buf = vec![0.0; len + 8];
    let off = buf.as_ptr().align_offset(64);
    let flat = &mut buf[off..off + len];
    for (i, row) in flat.chunks_exact_mut(ROW).enumerate() {
        let o = task.outcomes(i / E::N_ACTIONS, i % E::N_ACTIONS);
        let o = o.as_slice();
        let mut sum = 0.0;
        for k in 0..MAX_OUTCOMES {
            if k < o.len() {
                sum += o[k].prob;
            }
            row[k] = sum;
            let x = o[if k < o.len() { k } else { 0 }];
            row[4 + 4 * k..8 + 4 * k].copy_from_slice(&[
                x.next as f64,
                x.reward,
                x.prob,
                x.terminated as u8 as f64,
            ]);
        }
    }
    // One table per distinct parameter set for the life of the process (a run has one, two with
    // a shift), so leaking it costs a bounded few kilobytes.
    let t: &'static [f64] = &Box::leak(buf.into_boxed_slice())[off..off + len];
    cache.insert(key, t);
    t
}

/// The lanes' copy of a toy-text task: the task per lane (a shift reaches lanes one by one),
/// each lane's [`flat_model`], and the observations when fewer than the states (the observation
/// is then the index modulo them; 0 otherwise).
#[derive(Clone, Copy, Debug)]
pub struct LaneModel<T: Copy> {
    pub envs: [T; 16],
    pub flat: [&'static [f64]; 16],
    pub wrap: f64,
}

/// `task`'s [`LaneModel::wrap`].
pub fn wrap_of<T: DiscreteTask + ?Sized>(task: &T) -> f64 {
    if task.observations() < task.states() {
        task.observations() as f64
    } else {
        0.0
    }
}

/// One step of N lanes through a [`flat_model`] row each: the draw `u` against the running sums
/// (the first `> u`, else the first outcome: [`categorical`]'s rule), then the picked outcome's
/// four values. Returns the terminated mask.
///
/// Vectorised throughout: each lane's running sums, then its picked outcome, come in as one
/// load per lane ([`Lanes::gather4`]), and the pick is three comparisons and selects, with no
/// branch (a slippery step's outcome is random, so a branch on it would be mispredicted a
/// third of the time or more). Reading the values lane by lane as scalars, as before, cost a
/// stalled store-to-load round trip per vector (results/toy-text/vector-step.md).
#[inline(always)]
pub fn step_flat<V: Lanes>(flat: &[f64], actions: usize, s: &mut [V; 4], action: V, u: V) -> V {
    let start = (s[0] * V::splat(actions as f64) + action) * V::splat(ROW as f64);
    let [c0, c1, c2, _] = V::gather4(flat, start);
    let (zero, one, two) = (V::splat(0.0), V::splat(1.0), V::splat(2.0));
    let k = V::select(
        c0.gt(u),
        zero,
        V::select(c1.gt(u), one, V::select(c2.gt(u), two, zero)),
    );
    *s = V::gather4(flat, start + V::splat(4.0) * (k + one));
    s[3].eq(one)
}

/// The step of lanes whose tasks differ (during a shift): lane by lane through the scalar step,
/// the oracle of both. Out of line, so the common path stays small.
#[cold]
#[inline(never)]
pub fn step_mixed<T: super::spec::Environment<State = [f64; 4]>, V: Lanes>(
    envs: &[T; 16],
    s: &mut [V; 4],
    action: V,
    u: V,
) -> V {
    let mut term = 0u32;
    for (l, env) in envs.iter().enumerate().take(V::N) {
        let st = [s[0].lane(l), s[1].lane(l), s[2].lane(l), s[3].lane(l)];
        let n = env.step(&st, action.lane(l) as usize, Some(u.lane(l)));
        for (v, x) in s.iter_mut().zip(n) {
            v.lanes_mut()[l] = x;
        }
        term |= (env.terminated(&n) as u32) << l;
    }
    V::mask_from_bits(term)
}

/// `impl LaneEnv` for a discrete task with `$actions` actions: the lanes step through the task's
/// [`flat_model`] ([`step_flat`]); lanes whose tasks differ (during a shift) step one by one
/// through the scalar step, the oracle of both.
#[macro_export]
macro_rules! discrete_lane_env {
    ($T:ty, $actions:literal) => {
        impl $crate::env::LaneEnv for $T {
            type LaneState<V: $crate::simd::Lanes> = [V; 4];
            type LaneObs<V: $crate::simd::Lanes> = [V; 1];
            type Row<V: $crate::simd::Lanes> = [V; $actions];
            type LaneParams<V: $crate::simd::Lanes> = $crate::env::discrete::LaneModel<$T>;

            fn lane_params<V: $crate::simd::Lanes>(&self) -> $crate::env::discrete::LaneModel<$T> {
                $crate::env::discrete::LaneModel {
                    envs: [*self; 16],
                    flat: [$crate::env::discrete::flat_model(self); 16],
                    wrap: $crate::env::discrete::wrap_of(self),
                }
            }

            fn set_lane<V: $crate::simd::Lanes>(
                &self,
                p: &mut $crate::env::discrete::LaneModel<$T>,
                i: usize,
            ) {
                p.envs[i] = *self;
                p.flat[i] = $crate::env::discrete::flat_model(self);
            }

            // Inlined into the engines' loops: a call returns the state through memory, which
            // (as 256-bit halves read back as one 512-bit vector) stalls.
            #[inline(always)]
            fn step_lanes<V: $crate::simd::Lanes>(
                p: &$crate::env::discrete::LaneModel<$T>,
                s: &mut [V; 4],
                action: V,
                dyn_u: Option<(V, V)>,
            ) -> V {
                let (u, _) = dyn_u.expect("a discrete task's step draws its u (dynamics_noisy)");
                let one = p.flat[0];
                if p.flat[..V::N].iter().all(|f| std::ptr::eq(*f, one)) {
                    return $crate::env::discrete::step_flat(one, $actions, s, action, u);
                }
                $crate::env::discrete::step_mixed(&p.envs, s, action, u)
            }

            #[inline(always)]
            fn reset_lanes<V: $crate::simd::Lanes>(&self, mut draw: impl FnMut() -> V) -> [V; 4] {
                use $crate::env::model::DiscreteTask;
                // The scalar reset's [start, 0, 1, 0], the starts built in registers (lanes
                // stored one by one and loaded as a vector would stall).
                let mut us = [0.0; 16];
                draw().store(&mut us);
                [
                    V::from_fn(|l| self.start(us[l]) as f64),
                    V::splat(0.0),
                    V::splat(1.0),
                    V::splat(0.0),
                ]
            }

            #[inline(always)]
            fn observe_lanes<V: $crate::simd::Lanes>(
                p: &$crate::env::discrete::LaneModel<$T>,
                s: &[V; 4],
            ) -> [V; 1] {
                if p.wrap == 0.0 {
                    return [s[0]];
                }
                // Integers below 2^52: the quotient's floor is exact.
                let w = V::splat(p.wrap);
                [s[0] - (s[0] / w).floor() * w]
            }

            #[inline(always)]
            fn reward_lanes<V: $crate::simd::Lanes>(s: &[V; 4], _term: V, _goal: V, _step: V) -> V {
                s[1]
            }
        }
    };
}

/// One row of a Gymnasium trajectory: what `reset` or `step` returned.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GymStep {
    /// The action taken (`None` for the reset).
    pub action: Option<usize>,
    pub state: usize,
    pub reward: f64,
    pub terminated: bool,
    /// `TimeLimit`'s flag: the step count reached the limit (it is set on a terminating last
    /// step too, as Gymnasium's wrapper sets it).
    pub truncated: bool,
    /// `info["prob"]`.
    pub prob: f64,
}

/// The trajectory `gymnasium.make(id).reset(seed=seed)` and then `step(a)` for each action give,
/// through the task's model: the draws are numpy's `PCG64(SeedSequence(seed))` in Gymnasium's
/// order ([`DiscreteTask::gym_reset`], [`DiscreteTask::gym_step`]: one `random()` for the reset
/// and one per step, and Taxi's fickle passenger's as Gymnasium draws them). Stops after the step
/// that ends the episode; the error names the first action out of range or given after the end,
/// or a task that is not discrete.
pub fn gym_episode<E: super::spec::Environment>(
    env: &E,
    seed: u64,
    actions: &[usize],
) -> Result<Vec<GymStep>, String> {
    let Some(task) = env.as_discrete() else {
        return Err(format!("--env {} is not a toy-text task", E::SPEC.name));
    };
    let seen = |s: usize| s % task.observations();
    let mut rng = crate::numpy_random::Pcg64::from_seed(seed as u128);
    let mut s = task.gym_reset(&mut rng);
    let mut out = vec![GymStep {
        action: None,
        state: seen(s),
        reward: 0.0,
        terminated: false,
        truncated: false,
        prob: 1.0,
    }];
    for (i, &a) in actions.iter().enumerate() {
        if a >= E::N_ACTIONS {
            return Err(format!(
                "action #{}: unknown action '{a}': allowed actions are 0..{} for --env {}",
                i + 1,
                E::N_ACTIONS - 1,
                E::SPEC.name
            ));
        }
        let last = out[out.len() - 1];
        if last.terminated || last.truncated {
            return Err(format!(
                "{} actions given, but the episode ended at step {i}; drop the rest",
                actions.len()
            ));
        }
        let o = task.gym_step(s, a, &mut rng);
        s = o.next;
        out.push(GymStep {
            action: Some(a),
            state: seen(s),
            reward: o.reward,
            terminated: o.terminated,
            truncated: i as u32 + 1 >= env.settings().max_steps,
            prob: o.prob,
        });
    }
    Ok(out)
}
