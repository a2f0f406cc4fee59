//! What a deep learner sees of its environment: the environment a config trains on
//! ([`DeepEnv`]), the observation as the network takes it ([`input`]) and its scaling
//! ([`ObsScaler`], docs#dqn). Below the training loop ([`super::dqn`]) and the greedy
//! evaluation ([`super::eval`]), which both use it.

use super::nstep::{self, MAX_OBS, Obs};
use super::{DeepConfig, ObsScale};
use crate::env::Environment;

/// The network input for an observation (docs#dqn): as it is, or its box mapped to [-1, 1]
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

/// Mountain Car's network input for an observation (docs#dqn).
pub fn scale_obs(obs: [f32; 2], scale: ObsScale) -> [f32; 2] {
    let o = ObsScaler::mountaincar(scale).apply(&obs);
    [o[0], o[1]]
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
