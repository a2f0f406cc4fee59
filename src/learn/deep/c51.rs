//! C51, the distributional value of Bellemare, Dabney and Munos (2017), "A Distributional
//! Perspective on Reinforcement Learning", Algorithm 1: a categorical distribution over `atoms`
//! fixed returns `z_i = v_min + i (v_max - v_min) / (atoms - 1)` per action, `Q` its mean, and a
//! target distribution projected back onto the support. The arithmetic follows CleanRL's
//! `c51.py` operation by operation, in f32, and is tested against PyTorch
//! (`tests/data/torch_c51.json`, from `scripts/torch_c51_fixtures.py`).
//!
//! ```
//! use ftql::learn::deep::c51::{Support, project};
//! let s = Support::new(-10.0, 10.0, 5); // atoms -10, -5, 0, 5, 10
//! // All mass on 0; reward -2.5, no discounting past a terminal: the target is the point -2.5,
//! // split evenly between the atoms -5 and 0.
//! let mut out = [0.0; 5];
//! project(&s, &[0.0, 0.0, 1.0, 0.0, 0.0], -2.5, 0.99, true, &mut out);
//! assert_eq!(out, [0.0, 0.5, 0.5, 0.0, 0.0]);
//! ```

/// The fixed support of the distribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Support {
    pub v_min: f32,
    pub v_max: f32,
    pub atoms: usize,
}

impl Support {
    pub fn new(v_min: f32, v_max: f32, atoms: usize) -> Self {
        assert!(
            atoms >= 2 && v_min < v_max,
            "a support needs 2 atoms and v_min < v_max"
        );
        Support {
            v_min,
            v_max,
            atoms,
        }
    }

    /// `(v_max - v_min) / (atoms - 1)`.
    pub fn delta(&self) -> f32 {
        (self.v_max - self.v_min) / (self.atoms - 1) as f32
    }

    /// The atoms as `torch.linspace(v_min, v_max, atoms)` computes them in f32: from the start
    /// for the first half, from the end for the second.
    pub fn z(&self) -> Vec<f32> {
        let n = self.atoms;
        let step = (self.v_max - self.v_min) / (n - 1) as f32;
        let half = n / 2;
        (0..n)
            .map(|i| {
                if i < half {
                    self.v_min + step * i as f32
                } else {
                    self.v_max - step * (n - 1 - i) as f32
                }
            })
            .collect()
    }
}

/// Project the target distribution of one transition onto the support (Algorithm 1, lines 4–9):
/// each atom `z_j` of the next state's distribution `next_pmf` moves to
/// `clip(r + discount z_j, v_min, v_max)` (`r` alone when `done`), and its mass is split between
/// the two neighbouring atoms in proportion to the distance. `discount` is `gamma^n`.
pub fn project(
    s: &Support,
    next_pmf: &[f32],
    reward: f32,
    discount: f32,
    done: bool,
    out: &mut [f32],
) {
    project_with(s, &s.z(), next_pmf, reward, discount, done, out)
}

/// [`project`] with the atoms `z` (`s.z()`) computed once by the caller.
pub fn project_with(
    s: &Support,
    z: &[f32],
    next_pmf: &[f32],
    reward: f32,
    discount: f32,
    done: bool,
    out: &mut [f32],
) {
    assert_eq!(next_pmf.len(), s.atoms);
    assert_eq!(out.len(), s.atoms);
    out.fill(0.0);
    let delta = s.delta();
    let not_done = if done { 0.0f32 } else { 1.0 };
    let top = (s.atoms - 1) as f32;
    for j in 0..s.atoms {
        // CleanRL: next_atoms = rewards + gamma * atoms * (1 - dones)
        let tz = (reward + discount * z[j] * not_done).clamp(s.v_min, s.v_max);
        let b = (tz - s.v_min) / delta;
        let l = b.floor().clamp(0.0, top);
        let u = b.ceil().clamp(0.0, top);
        let same = if l == u { 1.0 } else { 0.0 };
        out[l as usize] += (u + same - b) * next_pmf[j];
        out[u as usize] += (b - l) * next_pmf[j];
    }
}

/// The cross-entropy `-sum_i target_i log softmax(logits)_i` of one action's distribution, and
/// its gradient with respect to the logits, `softmax(logits) - target` (the target sums to 1).
/// The log-softmax subtracts the maximum first, as PyTorch's does.
pub fn cross_entropy(logits: &[f32], target: &[f32], grad: &mut [f32]) -> f32 {
    let m = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let sum: f32 = logits.iter().map(|&x| (x - m).exp()).sum();
    let log_sum = sum.ln();
    let mut loss = 0.0f32;
    for i in 0..logits.len() {
        let log_p = logits[i] - m - log_sum;
        loss -= target[i] * log_p;
        grad[i] = log_p.exp() - target[i];
    }
    loss
}

/// The mean of a distribution on the support: C51's `Q`.
pub fn mean(s: &Support, pmf: &[f32]) -> f32 {
    s.z().iter().zip(pmf).map(|(z, p)| z * p).sum()
}

/// The C51 support that covers every discounted return of `env` under `gamma`: the
/// environment's [`Profile::value_range`](crate::learn::profile::Profile::value_range) (CartPole
/// `[0, 1/(1 - gamma)]`, Acrobot `[-1/(1 - gamma), 0]`, Mountain Car [`default_support`]).
pub fn default_support_for(env: crate::env::EnvKind, gamma: f64, goal_reward: f64) -> (f64, f64) {
    use crate::learn::profile::Profile;
    crate::with_env!(env, E => E::default().value_range(gamma, goal_reward))
}

/// The C51 support that covers every discounted return of Mountain Car under `gamma`: a step's
/// reward is -1 (the goal step's `goal_reward`), so a value lies in `[-1/(1 - gamma), 0]` (raised
/// to `goal_reward` when it is positive); with `gamma = 1`, `[-200, 0]`, the time limit's worst
/// return (truncated steps bootstrap, so values beyond it are possible and clipped). This is also
/// the support of the `rainbow` preset: `[-50, 0]` at its gamma 0.98.
pub fn default_support(gamma: f64, goal_reward: f64) -> (f64, f64) {
    default_support_for(crate::env::EnvKind::MountainCar, gamma, goal_reward)
}
