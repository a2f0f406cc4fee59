//! What each task means to the learners and the reports, kept apart from its dynamics
//! ([`Environment`]): what a success is (docs#success), the tabular learners' default grid
//! (docs#tabular-learners), the interval a return lies in (C51's support, docs#rainbow), the box
//! the deep learners scale observations to (docs#dqn), the deep learners' tuned settings, the
//! robustness suite (docs#perturbations) and the words the reports use.
//!
//! One [`Profile`] impl per task, in this file: a task's folder in `env/` holds its physics, this
//! file what the learners make of it, so that `env/` needs nothing from the learners.
//!
//! ```
//! use ftql::env::{EnvKind, cartpole::CartPole};
//! use ftql::learn::profile::Profile;
//! let env = CartPole::default();
//! assert!(env.success(500.0, false, 500) && !env.success(499.0, true, 499));
//! assert_eq!(EnvKind::CartPole.success_phrase(), "balanced the pole for 500 steps");
//! ```

use crate::env::acrobot::Acrobot;
use crate::env::cartpole::CartPole;
use crate::env::cliffwalking::{CliffWalking, CliffWalkingSlippery};
use crate::env::frozenlake::{FrozenLake, FrozenLake8x8};
use crate::env::model::DiscreteTask;
use crate::env::mountaincar::Params as MountainCar;
use crate::env::taxi::Taxi;
use crate::env::{EnvKind, Environment, discounted_horizon, space_bounds};
use crate::grid::{Bounds, Discretiser, Grid};

/// One perturbation of the robustness suite (docs#perturbations): the final policy evaluated,
/// without retraining, in the environment after `changes`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Perturbation {
    /// Column-name part (`eval_success_<name>`).
    pub name: &'static str,
    /// The `runs.csv` column of its success rate, `eval_success_<name>`.
    pub column: &'static str,
    /// How a summary line names it.
    pub label: &'static str,
    /// What changes, as `--shift` spells it.
    pub changes: &'static str,
}

/// A [`Perturbation`] from its name, label and changes; its column is `eval_success_<name>`.
macro_rules! perturbation {
    ($name:literal, $label:literal, $changes:literal) => {
        Perturbation {
            name: $name,
            column: concat!("eval_success_", $name),
            label: $label,
            changes: $changes,
        }
    };
}

impl Perturbation {
    /// The first perturbation of every environment's suite: the executed action replaced by a
    /// uniform one with probability 0.1.
    pub const ACTION_NOISE: Perturbation =
        perturbation!("action_noise", "action noise 0.1", "action_noise=0.1");
}

/// What the learners and reports take from a task (see the module docs).
pub trait Profile: Environment {
    /// What a successful episode is (docs#success), for reports.
    const SUCCESS_RULE: &'static str;
    /// What a first success is called in figure titles.
    const SUCCESS_PHRASE: &'static str;
    /// What reports call a step.
    const STEP_WORD: &'static str = "env steps";
    /// The robustness suite (docs#perturbations), in column order.
    const PERTURBATIONS: [Perturbation; 4];
    /// The deep learners' tuned settings on this task (rl-baselines3-zoo's), as study-file keys
    /// over the zoo's Mountain Car DQN (docs#deep-learners-on-cartpole-and-acrobot).
    const DEEP_PRESET: &'static str;
    /// docs#success: whether an episode with return `ret` that ended after `steps` steps (by
    /// termination when `terminated`) is a success.
    fn success(&self, ret: f64, terminated: bool, steps: u32) -> bool;
    /// The box of a uniform grid by default (docs#tabular-learners).
    fn grid_bounds(&self) -> Bounds;
    /// The grid of the tabular learners by default (docs#tabular-learners).
    fn default_grid(&self) -> Grid;
    /// The interval every discounted return lies in under `gamma` (C51's default support,
    /// docs#rainbow), with `goal_reward` the terminating step's reward where the task takes one.
    fn value_range(&self, gamma: f64, goal_reward: f64) -> (f64, f64);
    /// The box the deep learners' `obs_scale = "unit"` maps to [-1, 1] (docs#dqn): the
    /// observation space where it is finite, a documented reach where it is not.
    fn scale_box(&self) -> (Self::Obs, Self::Obs) {
        space_bounds(self.observation_space())
    }
}

impl Profile for MountainCar {
    const SUCCESS_RULE: &'static str = "the car reached the top: a return above -200";
    const SUCCESS_PHRASE: &'static str = "reached the top";
    /// Mountain Car's reports have always counted car-steps.
    const STEP_WORD: &'static str = "car-steps";
    /// docs#perturbations: the paper's robustness claims made measurable.
    const PERTURBATIONS: [Perturbation; 4] = [
        Perturbation::ACTION_NOISE,
        perturbation!(
            "velocity_noise",
            "velocity noise 0.001",
            "velocity_noise=0.001"
        ),
        perturbation!("force", "force 0.0008", "force=0.0008"),
        perturbation!("gravity", "gravity 0.0028", "gravity=0.0028"),
    ];
    /// The zoo's tuned MountainCar-v0 DQN is the deep learners' base: nothing to change.
    const DEEP_PRESET: &'static str = "";

    /// docs#metrics, the paper's rule: a return above -200. Under the default reward and time
    /// limit this is docs#success's "terminated before the time limit" (a car that reaches the
    /// top on the 200th step returns -200 and does not count, as in every committed result).
    fn success(&self, ret: f64, _terminated: bool, _steps: u32) -> bool {
        crate::metrics::is_success(ret)
    }

    fn grid_bounds(&self) -> Bounds {
        Discretiser::mountaincar_bounds()
    }

    fn default_grid(&self) -> Grid {
        Grid::Tutorial
    }

    /// A step's reward is -1 (the goal step's `goal_reward`), so a value lies in
    /// `[-1/(1 - gamma), 0]`, raised to `goal_reward` when it is positive; with `gamma = 1`,
    /// `[-200, 0]`, the time limit's worst return (truncated steps bootstrap, so values beyond it
    /// are possible and clipped).
    fn value_range(&self, gamma: f64, goal_reward: f64) -> (f64, f64) {
        let v_min = -discounted_horizon(gamma, 200.0);
        (v_min.min(goal_reward.min(0.0)), goal_reward.max(0.0))
    }
}

impl Profile for CartPole {
    const SUCCESS_RULE: &'static str = "the pole stayed up for the 500 steps of the time limit";
    const SUCCESS_PHRASE: &'static str = "balanced the pole for 500 steps";
    /// docs#perturbations: the same kinds of change as Mountain Car's, in CartPole's parameters.
    const PERTURBATIONS: [Perturbation; 4] = [
        Perturbation::ACTION_NOISE,
        perturbation!("force_mag", "force_mag 8", "force_mag=8"),
        perturbation!("gravity", "gravity 10.976", "gravity=10.976"),
        perturbation!("wide_start", "start ±0.1", "start_low=-0.1,start_high=0.1"),
    ];
    /// rl-baselines3-zoo 2.9.2's `hyperparams/dqn.yml`, `CartPole-v1`.
    const DEEP_PRESET: &'static str = "
        total_steps = 50_000
        lr = 2.3e-3
        batch_size = 64
        buffer_size = 100_000
        learning_starts = 1000
        gamma = 0.99
        target_update_interval = 10
        train_freq = 256
        gradient_steps = 128
        exploration_fraction = 0.16
        final_eps = 0.04
        net = [256, 256]
    ";

    /// docs#success: the pole stayed up for the whole time limit.
    fn success(&self, _ret: f64, terminated: bool, steps: u32) -> bool {
        !terminated && steps >= self.max_steps
    }

    /// docs#tabular-learners's default box (fixed: the committed grids' box, whatever the
    /// thresholds).
    fn grid_bounds(&self) -> Bounds {
        Bounds::new(&[-2.4, -3.0, -0.2095, -3.5], &[2.4, 3.0, 0.2095, 3.5]).expect("valid bounds")
    }

    fn default_grid(&self) -> Grid {
        Grid::uniform(&[6, 6, 12, 12]).expect("valid grid")
    }

    /// +1 on every step: `[0, 1/(1 - gamma)]`, the time limit's 500 at `gamma = 1`.
    fn value_range(&self, gamma: f64, _goal_reward: f64) -> (f64, f64) {
        (0.0, discounted_horizon(gamma, 500.0))
    }

    /// The thresholds, and for the unbounded velocities the reach of the default grid (3 and 3.5).
    fn scale_box(&self) -> ([f64; 4], [f64; 4]) {
        let high = [self.x_threshold, 3.0, self.theta_threshold_radians, 3.5];
        (high.map(|h| -h), high)
    }
}

impl Profile for Acrobot {
    const SUCCESS_RULE: &'static str = "the tip swung above the bar before the time limit";
    const SUCCESS_PHRASE: &'static str = "swung up";
    /// docs#perturbations: the same kinds of change as Mountain Car's, in Acrobot's parameters.
    const PERTURBATIONS: [Perturbation; 4] = [
        Perturbation::ACTION_NOISE,
        perturbation!("torque_noise", "torque noise 0.2", "torque_noise_max=0.2"),
        perturbation!("link_mass_2", "link_mass_2 1.2", "link_mass_2=1.2"),
        perturbation!("wide_start", "start ±0.2", "start_low=-0.2,start_high=0.2"),
    ];
    /// rl-baselines3-zoo 2.9.2's `hyperparams/dqn.yml`, `Acrobot-v1`.
    const DEEP_PRESET: &'static str = "
        total_steps = 100_000
        lr = 6.3e-4
        batch_size = 128
        buffer_size = 50_000
        learning_starts = 0
        gamma = 0.99
        target_update_interval = 250
        train_freq = 4
        gradient_steps = -1
        exploration_fraction = 0.12
        final_eps = 0.1
        net = [256, 256]
    ";

    /// docs#success: the tip swung above the bar before the time limit.
    fn success(&self, _ret: f64, terminated: bool, _steps: u32) -> bool {
        terminated
    }

    /// docs#tabular-learners's default box: the observation space.
    fn grid_bounds(&self) -> Bounds {
        let (low, high) = space_bounds(self.observation_space());
        Bounds::new(&low, &high).expect("valid bounds")
    }

    fn default_grid(&self) -> Grid {
        Grid::uniform(&[6; 6]).expect("valid grid")
    }

    /// -1 on every step but the last (0): `[-1/(1 - gamma), 0]`, the time limit's -500 at
    /// `gamma = 1`.
    fn value_range(&self, gamma: f64, _goal_reward: f64) -> (f64, f64) {
        (-discounted_horizon(gamma, 500.0), 0.0)
    }
}

/// The deep learners' settings on every toy-text task (docs#toy-text): rl-baselines3-zoo tunes
/// none of them, so these are SB3's `DQN` defaults (`[64, 64]`, lr 1e-4, batch 32, train every
/// 4 steps, final epsilon 0.05, gamma 0.99) with the budget and the schedules scaled to 50,000
/// steps: learning from step 1000, the target copied every 1000, epsilon decaying over the first
/// fifth. ftql's own choice, not tuned; the network's input is the state's one-hot vector.
pub const TOY_TEXT_DEEP_PRESET: &str = "
    total_steps = 50_000
    net = [64, 64]
    lr = 1e-4
    batch_size = 32
    buffer_size = 50_000
    learning_starts = 1000
    train_freq = 4
    gradient_steps = 1
    target_update_interval = 1000
    exploration_fraction = 0.2
    final_eps = 0.05
    gamma = 0.99
";

/// The profile items every toy-text task shares: the identity grid (one bin per observation,
/// centred on the index), the value range from the model's rewards, the deep preset.
macro_rules! toy_text_profile {
    () => {
        const DEEP_PRESET: &'static str = TOY_TEXT_DEEP_PRESET;

        fn grid_bounds(&self) -> Bounds {
            Bounds::new(&[-0.5], &[self.observations() as f64 - 0.5]).expect("valid bounds")
        }

        fn default_grid(&self) -> Grid {
            Grid::uniform(&[self.observations()]).expect("valid grid")
        }

        /// Every discounted return lies between the smallest and largest reward times the
        /// discounted horizon (0 included: an episode can end at once).
        fn value_range(&self, gamma: f64, _goal_reward: f64) -> (f64, f64) {
            let (lo, hi) = crate::env::discrete::reward_range(self, Self::N_ACTIONS);
            let h = discounted_horizon(gamma, self.max_steps as f64);
            (lo.min(0.0) * h, hi.max(0.0) * h)
        }
    };
}

macro_rules! lake_profile {
    ($T:ty) => {
        impl Profile for $T {
            const SUCCESS_RULE: &'static str = "the walker reached the goal before the time limit";
            const SUCCESS_PHRASE: &'static str = "reached the goal";
            const PERTURBATIONS: [Perturbation; 4] = [
                Perturbation::ACTION_NOISE,
                perturbation!("success_rate", "success_rate 0.5", "success_rate=0.5"),
                perturbation!("not_slippery", "not slippery", "is_slippery=false"),
                perturbation!("hole_penalty", "hole reward -1", "reward_hole=-1"),
            ];
            toy_text_profile!();

            /// docs#success: the episode ended on the goal. A terminated episode's return is
            /// `(steps - 1) * reward_frozen` plus the goal's or a hole's reward: whichever it is
            /// nearer to (the two differ unless the schedule makes them equal).
            fn success(&self, ret: f64, terminated: bool, steps: u32) -> bool {
                let before = (steps.max(1) - 1) as f64 * self.reward_frozen;
                terminated
                    && (ret - (before + self.reward_goal)).abs()
                        < (ret - (before + self.reward_hole)).abs()
            }
        }
    };
}

lake_profile!(FrozenLake);
lake_profile!(FrozenLake8x8);

macro_rules! cliff_profile {
    ($T:ty) => {
        impl Profile for $T {
            const SUCCESS_RULE: &'static str =
                "the walker reached the goal without once stepping into the cliff";
            const SUCCESS_PHRASE: &'static str = "crossed without falling";
            const PERTURBATIONS: [Perturbation; 4] = [
                Perturbation::ACTION_NOISE,
                perturbation!("action_noise_03", "action noise 0.3", "action_noise=0.3"),
                perturbation!("slippery", "slippery", "is_slippery=true"),
                perturbation!("time_limit", "time limit 100", "max_steps=100"),
            ];
            toy_text_profile!();

            /// docs#success: terminated with a return above -100 after `steps` steps, that is
            /// every step paid -1 (one fall pays -100).
            fn success(&self, ret: f64, terminated: bool, steps: u32) -> bool {
                terminated && ret == -(steps as f64)
            }
        }
    };
}

cliff_profile!(CliffWalking);
cliff_profile!(CliffWalkingSlippery);

impl Profile for Taxi {
    const SUCCESS_RULE: &'static str = "the passenger was delivered before the time limit";
    const SUCCESS_PHRASE: &'static str = "delivered the passenger";
    const PERTURBATIONS: [Perturbation; 4] = [
        Perturbation::ACTION_NOISE,
        perturbation!("rainy", "rainy", "is_rainy=true"),
        perturbation!(
            "rainy_05",
            "rainy 0.5",
            "is_rainy=true,rainy_probability=0.5"
        ),
        perturbation!("time_limit", "time limit 50", "max_steps=50"),
    ];
    toy_text_profile!();

    /// docs#success: the drop-off at the destination (the only termination).
    fn success(&self, _ret: f64, terminated: bool, _steps: u32) -> bool {
        terminated
    }
}

/// A task's profile by its registry name (the reports' and the CLI's view).
impl EnvKind {
    /// What a successful episode is (docs#success), for reports.
    pub fn success_rule(self) -> &'static str {
        crate::with_env!(self, E => E::SUCCESS_RULE)
    }

    /// What a first success is called in figure titles.
    pub fn success_phrase(self) -> &'static str {
        crate::with_env!(self, E => E::SUCCESS_PHRASE)
    }

    /// What reports call a step.
    pub fn step_word(self) -> &'static str {
        crate::with_env!(self, E => E::STEP_WORD)
    }

    /// The robustness suite (docs#perturbations), in column order.
    pub fn perturbations(self) -> &'static [Perturbation; 4] {
        crate::with_env!(self, E => &E::PERTURBATIONS)
    }

    /// The deep learners' tuned settings on this task, as study-file keys.
    pub fn deep_preset(self) -> &'static str {
        crate::with_env!(self, E => E::DEEP_PRESET)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_task_has_a_profile_and_its_columns_are_distinct() {
        for k in EnvKind::ALL {
            let cols: Vec<_> = k.perturbations().iter().map(|p| p.column).collect();
            let mut set = cols.clone();
            set.sort();
            set.dedup();
            assert_eq!(set.len(), 4, "{k}: {cols:?}");
            assert_eq!(k.perturbations()[0], Perturbation::ACTION_NOISE);
            assert!(!k.success_rule().is_empty() && !k.success_phrase().is_empty());
        }
    }

    #[test]
    fn the_default_scale_box_is_the_observation_space() {
        let a = Acrobot::default();
        assert_eq!(a.scale_box(), space_bounds(a.observation_space()));
    }
}
