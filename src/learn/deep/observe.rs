//! What a deep learner sees of its environment: the environment a config trains on
//! ([`DeepEnv`]), the observation as the network takes it ([`input`]) and its scaling
//! ([`ObsScaler`], docs#dqn). Below the training loop ([`super::dqn`]) and the greedy
//! evaluation ([`super::eval`]), which both use it.

use super::nstep::{self, MAX_OBS, Obs};
use super::{DeepConfig, ObsScale};
use crate::env::Environment;

/// The network input for an observation (docs#dqn): as it is, or its box mapped to [-1, 1]
/// in f32 (the environment's [`Profile::scale_box`](crate::learn::profile::Profile::scale_box), computed from its parameters: Mountain
/// Car's and Acrobot's observation space, CartPole's thresholds).
#[derive(Clone, Copy, Debug)]
pub struct ObsScaler {
    scale: ObsScale,
    dim: usize,
    lo: Obs,
    hi: Obs,
}

impl ObsScaler {
    pub fn new<E: crate::learn::profile::Profile>(env: &E, scale: ObsScale) -> Self {
        let (low, high) = env.scale_box();
        let mut lo = [0.0; MAX_OBS];
        let mut hi = [0.0; MAX_OBS];
        for i in 0..E::SPEC.obs_names.len() {
            lo[i] = low.as_ref()[i] as f32;
            hi[i] = high.as_ref()[i] as f32;
        }
        ObsScaler {
            scale,
            dim: E::SPEC.obs_names.len(),
            lo,
            hi,
        }
    }

    /// Mountain Car's.
    pub fn mountaincar(scale: ObsScale) -> Self {
        Self::new(&crate::env::Params::default(), scale)
    }

    /// The box that `ObsScale::Unit` maps to [-1, 1] (each input's low and high), `None`
    /// without scaling.
    pub fn unit_box(&self) -> Option<(Vec<f32>, Vec<f32>)> {
        (self.scale == ObsScale::Unit)
            .then(|| (self.lo[..self.dim].to_vec(), self.hi[..self.dim].to_vec()))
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
}

/// The state count of a toy-text task, whose network input is the one-hot vector of its state
/// index (docs#dqn; what SB3's `preprocess_obs` makes of a `Discrete` observation, so an exported
/// network takes the same input); `None` for the tasks observed as vectors. The replay buffer and
/// the n-step queue keep the index; the trainer and [`crate::learn::deep::model::Policy`] expand
/// it at the network's door.
pub fn one_hot_states(env: crate::env::EnvKind) -> Option<usize> {
    crate::with_env!(env, E => E::default().as_discrete().map(|d| d.states()))
}

/// Rows of state indices (one value each) as one-hot rows `states` wide, into `out`.
pub fn one_hot_rows(idx: &[f32], states: usize, out: &mut Vec<f32>) {
    out.clear();
    out.resize(idx.len() * states, 0.0);
    for (row, &s) in out.chunks_exact_mut(states).zip(idx) {
        row[s as usize] = 1.0;
    }
}

/// Mountain Car's network input for an observation (docs#dqn).
pub fn scale_obs(obs: [f32; 2], scale: ObsScale) -> [f32; 2] {
    let o = ObsScaler::mountaincar(scale).apply(&obs);
    [o[0], o[1]]
}

/// The environment a deep config trains on: Gymnasium's registration with the config's
/// trigonometry, and the config's goal reward where the task takes one (Mountain Car). Every
/// environment is one.
pub trait DeepEnv: Environment + crate::learn::profile::Profile {
    fn from_deep(cfg: &DeepConfig) -> Self;
}

impl<E: Environment + crate::learn::profile::Profile> DeepEnv for E {
    fn from_deep(cfg: &DeepConfig) -> Self {
        let mut e = crate::env::with_trig(E::default(), cfg.cos);
        if e.param("goal_reward").is_some() {
            e.set_param("goal_reward", cfg.goal_reward);
        }
        e
    }
}

/// The observation as the network takes it.
pub fn input<E: Environment>(env: &E, state: &E::State, scaler: &ObsScaler) -> Obs {
    input_obs(env.observe(state).as_ref(), scaler)
}

/// The network's input for an observation before its f32 cast (the evaluation's, which may be
/// noisy).
pub fn input_obs(obs: &[f64], scaler: &ObsScaler) -> Obs {
    let mut o = [0.0f32; MAX_OBS];
    for (x, &v) in o.iter_mut().zip(obs) {
        *x = v as f32;
    }
    scaler.apply(&o)
}
